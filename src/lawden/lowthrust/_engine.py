"""Thin adapters over :mod:`lawden.pmp` (local workarounds are listed in docs/design/lowthrust.md)."""

from __future__ import annotations

from lawden.pmp import Flow as _Flow

__all__ = ["Flow"]


class Flow(_Flow):
    """:class:`lawden.pmp.Flow` that tolerates models without events (smooth throttle law).

    Workaround: heyoka raises on ``reset_cooldowns()`` for an integrator without events,
    which the engine calls unconditionally (engine issue reported to the lead).
    """

    def _reset(self, ta, var, t0, z0, p, u, events):  # noqa: D401 - engine hook
        try:
            super()._reset(ta, var, t0, z0, p, u, events)
        except ValueError as exc:
            if "No events" not in str(exc):
                raise
