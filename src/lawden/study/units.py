"""Units a study's parameters may be written in, and their SI conversion.

A runner declares each of its inputs in SI (``"N"``, ``"kg"``, ``"s"``, ``"m"``,
``"m/s"``, ``"rad"``); a study parameter states the unit its values are written in
(``"kN"``, ``"t"``, ``"km"``, ``"deg"``...).  The two must measure the same
quantity: :func:`to_si_factor` returns the factor or ``None`` when they do not.
"""

from __future__ import annotations

import math

#: unit -> (factor to SI, SI unit).  Source of the definitions: BIPM SI brochure, 9th ed.
UNITS: dict[str, tuple[float, str]] = {
    "": (1.0, ""),
    "1": (1.0, ""),
    "N": (1.0, "N"),
    "kN": (1e3, "N"),
    "kg": (1.0, "kg"),
    "t": (1e3, "kg"),
    "s": (1.0, "s"),
    "min": (60.0, "s"),
    "h": (3600.0, "s"),
    "d": (86400.0, "s"),
    "day": (86400.0, "s"),
    "m": (1.0, "m"),
    "km": (1e3, "m"),
    "m/s": (1.0, "m/s"),
    "km/s": (1e3, "m/s"),
    "rad": (1.0, "rad"),
    "deg": (math.pi / 180.0, "rad"),
}


def to_si_factor(unit: str, si_unit: str) -> float | None:
    """Factor that turns a value in ``unit`` into ``si_unit``, or ``None`` if they differ in kind."""
    if unit not in UNITS:
        return None
    factor, base = UNITS[unit]
    return factor if base == si_unit else None


def units_of(si_unit: str) -> list[str]:
    """All known units that convert to ``si_unit``."""
    return [u for u, (_, base) in UNITS.items() if base == si_unit and u != "1"]


__all__ = ["UNITS", "to_si_factor", "units_of"]
