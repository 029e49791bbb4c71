"""Secular J2 effects (pure kernels, SI units).

Reference: Vallado, *Fundamentals of Astrodynamics and Applications*, 4th ed., eq. 9-41;
Cerf 2012 Part 2, eq. 5.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def raan_rate(a: ArrayLike, ecc: ArrayLike, inc: ArrayLike, mu: float, r_eq: float, j2: float):
    """Secular rate of the right ascension of the ascending node [rad/s].

    ``dRAAN/dt = -3/2 J2 n (R/a)^2 cos(i) / (1 - e^2)^2`` with ``n = sqrt(mu/a^3)``.

    Parameters
    ----------
    a : float or array_like
        Semi-major axis [m].
    ecc : float or array_like
        Eccentricity [-], ``0 <= ecc < 1``.
    inc : float or array_like
        Inclination [rad].
    mu : float
        Gravitational parameter [m^3/s^2].
    r_eq : float
        Equatorial radius [m].
    j2 : float
        Second zonal harmonic [-].

    Returns
    -------
    float or ndarray
        RAAN rate [rad/s]; positive for retrograde (``inc > 90 deg``) orbits.
    """
    a = np.asarray(a, dtype=float)
    ecc = np.asarray(ecc, dtype=float)
    inc = np.asarray(inc, dtype=float)
    n = np.sqrt(mu / a**3)
    return (-1.5 * j2 * n * (r_eq / a) ** 2 * np.cos(inc) / (1.0 - ecc**2) ** 2)[()]


def argp_rate(a: ArrayLike, ecc: ArrayLike, inc: ArrayLike, mu: float, r_eq: float, j2: float):
    """Secular rate of the argument of perigee [rad/s]: ``3/4 J2 n (R/p)^2 (5 cos^2 i - 1)`` with ``p = a(1-e^2)``."""
    a = np.asarray(a, dtype=float)
    ecc = np.asarray(ecc, dtype=float)
    inc = np.asarray(inc, dtype=float)
    n = np.sqrt(mu / a**3)
    p = a * (1.0 - ecc**2)
    return (0.75 * j2 * n * (r_eq / p) ** 2 * (5.0 * np.cos(inc) ** 2 - 1.0))[()]


def mean_anomaly_rate(a: ArrayLike, ecc: ArrayLike, inc: ArrayLike, mu: float, r_eq: float, j2: float):
    """Secular mean-anomaly rate [rad/s]: ``n (1 + 3/4 J2 (R/p)^2 sqrt(1-e^2) (3 cos^2 i - 1))``."""
    a = np.asarray(a, dtype=float)
    ecc = np.asarray(ecc, dtype=float)
    inc = np.asarray(inc, dtype=float)
    n = np.sqrt(mu / a**3)
    p = a * (1.0 - ecc**2)
    return (n * (1.0 + 0.75 * j2 * (r_eq / p) ** 2 * np.sqrt(1.0 - ecc**2) * (3.0 * np.cos(inc) ** 2 - 1.0)))[()]


__all__ = ["raan_rate", "argp_rate", "mean_anomaly_rate"]
