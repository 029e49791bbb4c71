"""Physical constants, each with its source.

Kernels never read these implicitly: they take ``mu``, ``r_eq``, ``j2`` ... as
arguments, and the problem constructors pass the values below by default.
All values are SI (m, s, kg) unless the name says otherwise.
"""

from __future__ import annotations

import math

# --- Standard gravity -------------------------------------------------------
#: Standard acceleration of gravity [m/s^2], used only to convert a specific
#: impulse in seconds into an exhaust velocity (v_e = isp * G0_STANDARD).
#: Source: CGPM 1901, 3rd General Conference on Weights and Measures.
G0_STANDARD = 9.80665

# --- Cerf (2012), Part 1: launcher upper stage ------------------------------
#: Earth gravitational parameter used throughout Part 1 [m^3/s^2].
#: Source: Cerf 2012, Part 1 §6.1 (mu = 3.986e14 m^3/s^2).
MU_EARTH_CERF = 3.986e14
#: Earth radius of Part 1 [m].  Every radius is radius + altitude; the printed
#: r0 = 6578 km is a rounding of 6378.137 + 200 km.  This value reproduces the
#: tables, e.g. the GEO case's initial apogee of 31987 km (Table 4).
R_EARTH_CERF = 6378.137e3
#: Flat-Earth gravity of Part 1 [m/s^2]: g0 = mu / r_E^2 (Cerf 2012, §3.1, §4.1).
G0_FLAT_CERF = MU_EARTH_CERF / R_EARTH_CERF**2

# --- Cerf (2012), Part 2: multiple debris collecting ------------------------
#: Earth equatorial radius R_T [m]. Source: Cerf 2012 Part 2, nomenclature (WGS 84).
R_EQ_EARTH = 6378137.0
#: Earth gravitational parameter of Part 2 [m^3/s^2]. Source: Cerf 2012 Part 2, eq. 5.
MU_EARTH = 3.986e14
#: J2 as printed in Cerf 2012 Part 2 (nomenclature and §3.1): 1.086e-3.
#: Note: the printed C_J2 = 1.318e18 does not follow from it (it follows from the
#: WGS-84 value below), and Tables 2 and 4 fit the WGS-84 value.
J2_CERF_PRINTED = 1.086e-3
#: WGS-84 / EGM96 second zonal harmonic (unnormalized). Source: NIMA TR8350.2 (2000),
#: C20 = -4.84165371736e-4 normalized, J2 = -sqrt(5) C20 = 1.08263e-3.
J2_WGS84 = 1.08263e-3

# --- Time -------------------------------------------------------------------
#: Seconds per day (SI day of 86400 s).
DAY = 86400.0
#: Seconds per hour.
HOUR = 3600.0

DEG = math.pi / 180.0
"""One degree in radians."""

__all__ = [
    "G0_STANDARD",
    "MU_EARTH_CERF",
    "R_EARTH_CERF",
    "G0_FLAT_CERF",
    "R_EQ_EARTH",
    "MU_EARTH",
    "J2_CERF_PRINTED",
    "J2_WGS84",
    "DAY",
    "HOUR",
    "DEG",
]
