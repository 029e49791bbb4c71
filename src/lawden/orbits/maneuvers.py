"""Impulsive manoeuvre costs (pure kernels, SI units, floats or numpy arrays).

References
----------
Curtis, H. D., *Orbital Mechanics for Engineering Students*, 3rd ed., 2014, §6.2-6.3, §6.12.
Cerf, M. (2012), thesis Part 2, §3.2 and eq. 7.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def vis_viva(r: ArrayLike, a: ArrayLike, mu: float) -> np.ndarray | float:
    """Orbital speed ``sqrt(mu (2/r - 1/a))`` [m/s] at radius ``r`` [m] on an orbit of semi-major axis ``a`` [m]."""
    r = np.asarray(r, dtype=float)
    a = np.asarray(a, dtype=float)
    return np.sqrt(mu * (2.0 / r - 1.0 / a))[()]


def tsiolkovsky_dv(m0: ArrayLike, mf: ArrayLike, v_e: float) -> np.ndarray | float:
    """Ideal velocity increment [m/s] ``v_e ln(m0/mf)`` (Tsiolkovsky) for masses in kg and ``v_e`` in m/s."""
    return (v_e * np.log(np.asarray(m0, dtype=float) / np.asarray(mf, dtype=float)))[()]


def tsiolkovsky_mass_ratio(dv: ArrayLike, v_e: float) -> np.ndarray | float:
    """Final-to-initial mass ratio ``exp(-dv/v_e)`` of an impulse ``dv`` [m/s]."""
    return np.exp(-np.asarray(dv, dtype=float) / v_e)[()]


def hohmann(r1: ArrayLike, r2: ArrayLike, mu: float) -> tuple:
    """Two-impulse Hohmann transfer between coplanar circular orbits.

    Parameters
    ----------
    r1, r2 : float or array_like
        Radii of the departure and arrival circular orbits [m].
    mu : float
        Gravitational parameter [m^3/s^2].

    Returns
    -------
    dv1, dv2 : float or ndarray
        Magnitudes of the departure and arrival impulses [m/s] (both >= 0).
    tof : float or ndarray
        Transfer time, half the period of the transfer ellipse [s].
    """
    r1 = np.asarray(r1, dtype=float)
    r2 = np.asarray(r2, dtype=float)
    at = 0.5 * (r1 + r2)
    v1 = np.sqrt(mu / r1)
    v2 = np.sqrt(mu / r2)
    vp = np.sqrt(mu * (2.0 / r1 - 1.0 / at))
    va = np.sqrt(mu * (2.0 / r2 - 1.0 / at))
    dv1 = np.abs(vp - v1)
    dv2 = np.abs(v2 - va)
    tof = np.pi * np.sqrt(at**3 / mu)
    return dv1[()], dv2[()], tof[()]


def combined_burn_dv(v_a: ArrayLike, v_b: ArrayLike, dinc: ArrayLike) -> np.ndarray | float:
    """Single impulse that changes speed from ``v_a`` to ``v_b`` and turns the plane by ``dinc``.

    ``dv = sqrt(v_a^2 + v_b^2 - 2 v_a v_b cos(dinc))`` (law of cosines; Cerf 2012 Part 2 eq. 7).

    Parameters
    ----------
    v_a, v_b : float or array_like
        Speeds before and after the burn [m/s].
    dinc : float or array_like
        Plane change angle [rad].
    """
    v_a = np.asarray(v_a, dtype=float)
    v_b = np.asarray(v_b, dtype=float)
    c = np.cos(np.asarray(dinc, dtype=float))
    return np.sqrt(np.maximum(v_a**2 + v_b**2 - 2.0 * v_a * v_b * c, 0.0))[()]


def plane_change_dv(v: ArrayLike, dinc: ArrayLike) -> np.ndarray | float:
    """Pure plane change at speed ``v`` [m/s] by ``dinc`` [rad]: ``2 v sin(dinc/2)``."""
    return (2.0 * np.asarray(v, dtype=float) * np.sin(0.5 * np.abs(np.asarray(dinc, dtype=float))))[()]


def plane_angle(inc1: ArrayLike, raan1: ArrayLike, inc2: ArrayLike, raan2: ArrayLike) -> np.ndarray | float:
    """Angle between two orbital planes [rad] given their inclinations and RAANs [rad].

    ``cos(theta) = cos i1 cos i2 + sin i1 sin i2 cos(raan2 - raan1)`` (spherical law of
    cosines; Vallado 2013 §6.4), evaluated as ``atan2(|w1 x w2|, w1 . w2)`` with the unit
    angular-momentum vectors ``w = (sin i sin raan, -sin i cos raan, cos i)`` so that small
    angles keep full precision.
    """
    i1, o1, i2, o2 = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (inc1, raan1, inc2, raan2)))
    w1 = np.stack([np.sin(i1) * np.sin(o1), -np.sin(i1) * np.cos(o1), np.cos(i1)], axis=-1)
    w2 = np.stack([np.sin(i2) * np.sin(o2), -np.sin(i2) * np.cos(o2), np.cos(i2)], axis=-1)
    cr = np.linalg.norm(np.cross(w1, w2), axis=-1)
    return np.arctan2(cr, np.einsum("...i,...i->...", w1, w2))[()]


__all__ = [
    "vis_viva",
    "tsiolkovsky_dv",
    "tsiolkovsky_mass_ratio",
    "hohmann",
    "combined_burn_dv",
    "plane_change_dv",
    "plane_angle",
]
