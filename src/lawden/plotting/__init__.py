"""lawden.plotting: figures at the edge (matplotlib is the optional ``[plot]`` extra).

Nothing here imports matplotlib at import time: each plotting function imports it when
called, so ``import lawden.plotting`` works without the extra.  Modules:
:mod:`lawden.plotting.ascent` (upper-stage trajectories and continuation paths),
:mod:`lawden.plotting.debris`, :mod:`lawden.plotting.study`.
"""

from __future__ import annotations

from typing import Any

_ASCENT = ("plot_trajectory", "plot_continuation")


def __getattr__(name: str) -> Any:
    if name in _ASCENT:
        from lawden.plotting import ascent

        return getattr(ascent, name)
    raise AttributeError(f"module 'lawden.plotting' has no attribute {name!r}")


__all__ = list(_ASCENT)
