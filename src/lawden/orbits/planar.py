"""Planar state maps of Cerf (2012) Part 1: polar, modified flat Earth, Cartesian 2-D, orbit.

Coordinates (Cerf 2012, §4.2.1 and §4.3.2):

polar ``(r, phi, v, gamma)``
    radius [m], polar angle [rad] measured **clockwise** from the j axis, speed [m/s] and
    flight-path angle [rad] above the local horizontal, so that ``r' = v sin(gamma)`` and
    ``phi' = v cos(gamma)/r`` (eq. 71).  The Frenet frame is
    ``e_r = sin(phi) i + cos(phi) j``, ``e_phi = cos(phi) i - sin(phi) j``.
modified flat Earth ``(d, h, v_d, v_h)``
    downrange ``d = r phi``, altitude ``h = r - r_E``, horizontal and vertical velocity
    ``v_d = v cos(gamma)``, ``v_h = v sin(gamma)`` (eq. 76 / 94).  ``G`` maps polar to
    flat, ``F = G^-1`` maps flat to polar (eq. 93); the thesis' ``Arctan(v_h/v_d)`` is
    evaluated as ``atan2(v_h, v_d)`` (identical for ``v_d > 0``).
Cartesian 2-D ``(x, y, v_x, v_y)``
    components in the inertial frame ``(O, i, j)``: at ``phi = 0`` the j axis is the
    local vertical and the i axis the downrange direction, as in the flat Earth model.

The costate map (eq. 100, 109-112) follows from invariance of the Hamiltonian under the
point transformation: ``P_polar = dG(X_polar)^T P_flat`` and ``P_flat = dF(X_flat)^T
P_polar``.  The mass and its costate are unchanged and are not part of these maps.

All functions broadcast over arrays; Jacobians have shape ``(..., 4, 4)`` with rows the
outputs and columns the inputs, in the orders listed above.

References
----------
Cerf, M. (2012). Optimisation de trajectoires spatiales ... (thesis), Part 1, §4.2-4.7,
eq. 71, 76-78, 93-94, 100, 109-112, Tables 3 and 4.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from lawden.errors import InvalidInputError, check_positive


def _arrays(*xs):
    return np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in xs))


def polar_to_flat(r: ArrayLike, phi: ArrayLike, v: ArrayLike, gamma: ArrayLike, r_E: float):
    """Map G (Cerf 2012, eq. 76/94): polar ``(r, phi, v, gamma)`` -> flat ``(d, h, v_d, v_h)``.

    Parameters
    ----------
    r : float or array_like
        Radius [m].
    phi : float or array_like
        Polar angle [rad], clockwise.
    v : float or array_like
        Speed [m/s].
    gamma : float or array_like
        Flight-path angle [rad].
    r_E : float
        Earth radius [m] (Cerf 2012 Part 1 uses 6378.137 km, ``constants.R_EARTH_CERF``).

    Returns
    -------
    d, h, v_d, v_h : float or ndarray
        Downrange [m], altitude [m], horizontal and vertical velocity [m/s].
    """
    r_E = check_positive("r_E", r_E, "m")
    r, phi, v, gamma = _arrays(r, phi, v, gamma)
    return (r * phi)[()], (r - r_E)[()], (v * np.cos(gamma))[()], (v * np.sin(gamma))[()]


def flat_to_polar(d: ArrayLike, h: ArrayLike, v_d: ArrayLike, v_h: ArrayLike, r_E: float):
    """Map F (Cerf 2012, eq. 76/93): flat ``(d, h, v_d, v_h)`` -> polar ``(r, phi, v, gamma)``.

    Raises
    ------
    InvalidInputError
        If ``r_E + h <= 0``.
    """
    r_E = check_positive("r_E", r_E, "m")
    d, h, v_d, v_h = _arrays(d, h, v_d, v_h)
    r = r_E + h
    if np.any(~(r > 0.0)):
        raise InvalidInputError("h", h.tolist(), f"an altitude above -r_E = {-r_E} m")
    return r[()], (d / r)[()], np.hypot(v_d, v_h)[()], np.arctan2(v_h, v_d)[()]


def jac_polar_to_flat(r: ArrayLike, phi: ArrayLike, v: ArrayLike, gamma: ArrayLike) -> np.ndarray:
    """Jacobian dG of the polar -> flat map (Cerf 2012, eq. 111), shape ``(..., 4, 4)``.

    Rows ``(d, h, v_d, v_h)``, columns ``(r, phi, v, gamma)``; independent of ``r_E``.
    """
    r, phi, v, gamma = _arrays(r, phi, v, gamma)
    c, s = np.cos(gamma), np.sin(gamma)
    z, one = np.zeros_like(r), np.ones_like(r)
    rows = [
        [phi, r, z, z],
        [one, z, z, z],
        [z, z, c, -v * s],
        [z, z, s, v * c],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def jac_flat_to_polar(
    d: ArrayLike, h: ArrayLike, v_d: ArrayLike, v_h: ArrayLike, r_E: float
) -> np.ndarray:
    """Jacobian dF of the flat -> polar map (eq. 93), shape ``(..., 4, 4)``; ``dF = dG^-1`` (eq. 109).

    Rows ``(r, phi, v, gamma)``, columns ``(d, h, v_d, v_h)``.
    """
    r_E = check_positive("r_E", r_E, "m")
    d, h, v_d, v_h = _arrays(d, h, v_d, v_h)
    r = r_E + h
    v2 = v_d * v_d + v_h * v_h
    v = np.sqrt(v2)
    z, one = np.zeros_like(r), np.ones_like(r)
    rows = [
        [z, one, z, z],
        [1.0 / r, -d / (r * r), z, z],
        [z, z, v_d / v, v_h / v],
        [z, z, -v_h / v2, v_d / v2],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def costate_flat_to_polar(x_polar: ArrayLike, lam_flat: ArrayLike) -> np.ndarray:
    """Round-Earth costate from the modified-flat one: ``P_bar = dG(X_bar)^T P`` (eq. 110-112).

    Parameters
    ----------
    x_polar : array_like, shape (..., 4)
        Polar state ``(r, phi, v, gamma)`` [m, rad, m/s, rad].
    lam_flat : array_like, shape (..., 4)
        Costates ``(p_d, p_h, p_vd, p_vh)`` of the modified flat Earth problem.

    Returns
    -------
    ndarray, shape (..., 4)
        ``(p_r, p_phi, p_v, p_gamma)``: ``p_r = phi p_d + p_h``, ``p_phi = r p_d``,
        ``p_v = cos(gamma) p_vd + sin(gamma) p_vh``,
        ``p_gamma = -v sin(gamma) p_vd + v cos(gamma) p_vh`` (eq. 112).
    """
    x = np.asarray(x_polar, dtype=float)
    lam = np.asarray(lam_flat, dtype=float)
    J = jac_polar_to_flat(x[..., 0], x[..., 1], x[..., 2], x[..., 3])
    return np.einsum("...ji,...j->...i", J, lam)


def costate_polar_to_flat(x_flat: ArrayLike, lam_polar: ArrayLike, r_E: float) -> np.ndarray:
    """Modified-flat costate from the round-Earth one: ``P = dF(X)^T P_bar`` (inverse of eq. 110).

    Parameters
    ----------
    x_flat : array_like, shape (..., 4)
        Flat state ``(d, h, v_d, v_h)`` [m, m, m/s, m/s].
    lam_polar : array_like, shape (..., 4)
        Costates ``(p_r, p_phi, p_v, p_gamma)``.
    r_E : float
        Earth radius [m].
    """
    x = np.asarray(x_flat, dtype=float)
    lam = np.asarray(lam_polar, dtype=float)
    J = jac_flat_to_polar(x[..., 0], x[..., 1], x[..., 2], x[..., 3], r_E)
    return np.einsum("...ji,...j->...i", J, lam)


def thrust_polar_to_flat(u_v: ArrayLike, u_gamma: ArrayLike, gamma: ArrayLike):
    """Thrust direction rotation (Cerf 2012, eq. 77/95): ``(u_v, u_gamma)`` -> ``(u_d, u_h)``."""
    u_v, u_gamma, gamma = _arrays(u_v, u_gamma, gamma)
    c, s = np.cos(gamma), np.sin(gamma)
    return (c * u_v - s * u_gamma)[()], (s * u_v + c * u_gamma)[()]


def thrust_flat_to_polar(u_d: ArrayLike, u_h: ArrayLike, gamma: ArrayLike):
    """Inverse of :func:`thrust_polar_to_flat`: ``(u_d, u_h)`` -> ``(u_v, u_gamma)``."""
    u_d, u_h, gamma = _arrays(u_d, u_h, gamma)
    c, s = np.cos(gamma), np.sin(gamma)
    return (c * u_d + s * u_h)[()], (-s * u_d + c * u_h)[()]


def polar_to_cartesian_2d(r: ArrayLike, phi: ArrayLike, v: ArrayLike, gamma: ArrayLike):
    """Polar ``(r, phi, v, gamma)`` -> inertial ``(x, y, v_x, v_y)`` [m, m/s] (frame of Cerf 2012, Fig. 2).

    ``r_vec = r e_r``, ``v_vec = v sin(gamma) e_r + v cos(gamma) e_phi`` with
    ``e_r = (sin phi, cos phi)``, ``e_phi = (cos phi, -sin phi)``.
    """
    r, phi, v, gamma = _arrays(r, phi, v, gamma)
    sp, cp = np.sin(phi), np.cos(phi)
    vr, vt = v * np.sin(gamma), v * np.cos(gamma)
    return (r * sp)[()], (r * cp)[()], (vr * sp + vt * cp)[()], (vr * cp - vt * sp)[()]


def cartesian_2d_to_polar(x: ArrayLike, y: ArrayLike, v_x: ArrayLike, v_y: ArrayLike):
    """Inertial ``(x, y, v_x, v_y)`` -> polar ``(r, phi, v, gamma)``; ``phi`` in ``(-pi, pi]``."""
    x, y, v_x, v_y = _arrays(x, y, v_x, v_y)
    r = np.hypot(x, y)
    if np.any(~(r > 0.0)):
        raise InvalidInputError("x", x.tolist(), "a position away from the origin")
    phi = np.arctan2(x, y)
    sp, cp = x / r, y / r
    vr = v_x * sp + v_y * cp
    vt = v_x * cp - v_y * sp
    return r[()], phi[()], np.hypot(v_x, v_y)[()], np.arctan2(vr, vt)[()]


class PlanarOrbit(NamedTuple):
    """Osculating orbit of a planar state (SI, radians)."""

    a: float
    """Semi-major axis [m] (negative for hyperbolas)."""
    ecc: float
    """Eccentricity [-]."""
    h_apo: float
    """Apogee altitude ``a(1 + e) - r_E`` [m] (``inf`` if not elliptic)."""
    h_peri: float
    """Perigee altitude ``a(1 - e) - r_E`` [m]; negative when the perigee is below ground."""
    nu: float
    """True anomaly [rad] in ``(-pi, pi]``, counted along the motion."""
    phi_peri: float
    """Polar angle of the perigee ``phi - nu`` [rad] (clockwise like phi)."""


def polar_to_orbit(
    r: float, phi: float, v: float, gamma: float, mu: float, r_E: float
) -> PlanarOrbit:
    """Osculating apogee and perigee altitudes and true anomaly of a polar state.

    With ``x = r v^2 / mu``: ``e cos(nu) = x cos^2(gamma) - 1``,
    ``e sin(nu) = x sin(gamma) cos(gamma)`` (so that ``e^2`` is Cerf 2012 eq. 73), and
    ``1/a = 2/r - v^2/mu``.

    Parameters
    ----------
    r, phi, v, gamma : float
        Polar state [m, rad, m/s, rad].
    mu : float
        Gravitational parameter [m^3/s^2].
    r_E : float
        Earth radius [m] for the altitudes.

    Returns
    -------
    PlanarOrbit
    """
    mu = check_positive("mu", mu, "m^3/s^2")
    r_E = check_positive("r_E", r_E, "m")
    r = check_positive("r", r, "m")
    x = r * v * v / mu
    cg, sg = np.cos(gamma), np.sin(gamma)
    ec = x * cg * cg - 1.0
    es = x * sg * cg
    ecc = float(np.hypot(ec, es))
    nu = float(np.arctan2(es, ec))
    inv_a = 2.0 / r - v * v / mu
    a = 1.0 / inv_a if inv_a != 0.0 else float("inf")
    if ecc < 1.0:
        h_apo = a * (1.0 + ecc) - r_E
    else:
        h_apo = float("inf")
    h_peri = (a * (1.0 - ecc) if np.isfinite(a) else r * (1.0 + ec) / 2.0) - r_E
    return PlanarOrbit(a, ecc, float(h_apo), float(h_peri), nu, float(phi - nu))


__all__ = [
    "polar_to_flat",
    "flat_to_polar",
    "jac_polar_to_flat",
    "jac_flat_to_polar",
    "costate_flat_to_polar",
    "costate_polar_to_flat",
    "thrust_polar_to_flat",
    "thrust_flat_to_polar",
    "polar_to_cartesian_2d",
    "cartesian_2d_to_polar",
    "PlanarOrbit",
    "polar_to_orbit",
]
