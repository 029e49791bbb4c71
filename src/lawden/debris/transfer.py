"""Drift transfer model between two near-circular debris orbits (pure kernels, SI units).

Cerf 2012, Part 2, §3.6-3.8: Hohmann transfer from debris ``i`` to a circular drift orbit,
J2 drift until the RAAN gap is closed (eq. 6), Hohmann transfer from the drift orbit to debris
``j``.  The inclination change of each Hohmann transfer is combined with its apogee burn (the burn
at the larger radius, eq. 7, Fig. 12).  The drift inclination follows the rule of §3.8.2
(``min(I_i, I_j)`` above the target, ``max(I_i, I_j)`` below it) or is given explicitly.

All functions broadcast over numpy arrays; angles in rad, lengths in m, times in s.
"""

from __future__ import annotations

import numpy as np

from lawden.orbits.j2 import raan_rate
from lawden.orbits.maneuvers import combined_burn_dv, vis_viva

TWO_PI = 2.0 * np.pi


def hohmann_combined_dv(r1, r2, inc1, inc2, mu: float):
    """Cost [m/s] of a Hohmann transfer between circular orbits with the plane change at apogee.

    Parameters
    ----------
    r1, r2 : array_like
        Radii of the departure and arrival circular orbits [m].
    inc1, inc2 : array_like
        Their inclinations [rad]; the change ``|inc2 - inc1|`` is combined (eq. 7) with the burn
        at ``max(r1, r2)`` (the apogee of the transfer ellipse, Cerf 2012 §3.8.2, Fig. 12).
    mu : float
        Gravitational parameter [m^3/s^2].
    """
    r1 = np.asarray(r1, dtype=float)
    r2 = np.asarray(r2, dtype=float)
    dinc = np.abs(np.asarray(inc2, dtype=float) - np.asarray(inc1, dtype=float))
    at = 0.5 * (r1 + r2)
    r_lo = np.minimum(r1, r2)
    r_hi = np.maximum(r1, r2)
    v_circ_lo = np.sqrt(mu / r_lo)
    v_circ_hi = np.sqrt(mu / r_hi)
    v_per = vis_viva(r_lo, at, mu)
    v_apo = vis_viva(r_hi, at, mu)
    dv_lo = np.abs(v_per - v_circ_lo)  # perigee burn, in plane
    dv_hi = combined_burn_dv(v_apo, v_circ_hi, dinc)  # apogee burn with the plane change
    return (dv_lo + dv_hi)[()]


def drift_transfer_dv(a_i, inc_i, a_j, inc_j, a_d, inc_d, mu: float):
    """Total impulsive cost [m/s] of the drift strategy ``i -> drift -> j`` (Cerf 2012 §3.6).

    Four burns: Hohmann ``a_i -> a_d`` (plane change ``inc_i -> inc_d`` at its apogee), then
    Hohmann ``a_d -> a_j`` (plane change ``inc_d -> inc_j`` at its apogee).  Debris orbits are
    taken circular of radius ``a`` (their eccentricities are <= 3e-4 in Table 4).
    """
    return (hohmann_combined_dv(a_i, a_d, inc_i, inc_d, mu) + hohmann_combined_dv(a_d, a_j, inc_d, inc_j, mu))[()]


def rule_inclination(a_d, a_j, inc_i, inc_j):
    """Drift inclination of Cerf 2012 §3.8.2: ``min(I_i, I_j)`` if ``a_d > a_j`` else ``max``.

    This choice maximizes the RAAN-rate difference to the target for retrograde orbits.
    """
    return np.where(np.asarray(a_d) > np.asarray(a_j), np.minimum(inc_i, inc_j), np.maximum(inc_i, inc_j))[()]


def raan_gap(raan_i0, raan_j0, rate_i, rate_j, t, sense: int):
    """RAAN gap ``Omega_j(t) - Omega_i(t)`` [rad] taken modulo 2 pi in the given sense.

    ``sense = +1`` gives the gap in ``[0, 2 pi)`` (the chaser catches the target forwards, drift
    faster than the target); ``sense = -1`` gives it in ``(-2 pi, 0]`` (the chaser waits for the
    target, drift slower).  Cerf 2012 §3.3: "the value of Delta Omega is to take modulo 360 deg
    in order to match the sign of Delta Omega-dot and yield a positive duration".
    """
    d = np.asarray(raan_j0, dtype=float) - raan_i0 + (np.asarray(rate_j) - rate_i) * np.asarray(t, dtype=float)
    g = np.mod(d, TWO_PI)
    if sense < 0:
        g = g - TWO_PI
    return g[()]


def drift_duration(raan_i0, raan_j0, rate_i, rate_j, rate_d, t):
    """Duration [s] of the drift that closes the RAAN gap, eq. 6 (Cerf 2012 Part 2).

    ``T = (Omega_j(t0) - Omega_i(t0) + (rate_j - rate_i)(t - t0)) / (rate_d - rate_j)`` with the
    gap taken modulo 2 pi in the sense of ``rate_d - rate_j`` so that ``T > 0``.  ``inf`` when the
    rates are equal.
    """
    dr = np.asarray(rate_d, dtype=float) - rate_j
    sense = np.where(dr >= 0.0, 1, -1)
    gp = raan_gap(raan_i0, raan_j0, rate_i, rate_j, t, +1)
    g = np.where(sense > 0, gp, gp - TWO_PI)
    with np.errstate(divide="ignore", invalid="ignore"):
        T = np.where(dr == 0.0, np.inf, g / dr)
    return T[()]


def sma_for_rate(rate, inc, mu: float, r_eq: float, j2: float, ecc: float = 0.0):
    """Semi-major axis [m] of the orbit of inclination ``inc`` whose J2 RAAN rate is ``rate``.

    Inverse of eq. 5: ``a = (-3/2 J2 sqrt(mu) R^2 cos(i) / (rate (1-e^2)^2))^(2/7)``; ``nan`` when
    the sign of ``rate`` does not match ``-cos(i)``.
    """
    rate = np.asarray(rate, dtype=float)
    k = -1.5 * j2 * np.sqrt(mu) * r_eq**2 * np.cos(inc) / (1.0 - ecc**2) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        x = k / rate
        a = np.where(x > 0.0, np.abs(x) ** (2.0 / 7.0), np.nan)
    return a[()]


def leg_cost_for_duration(
    a_i, inc_i, raan_i0, a_j, inc_j, raan_j0, ecc_i, ecc_j, t, T, *, mu, r_eq, j2, a_min, a_max, sense=None
):
    """Cost [m/s] and drift orbit of a leg started at ``t`` [s] and lasting exactly ``T`` [s].

    The required drift rate is ``rate_j + gap/T`` (eq. 6 solved for the drift rate); the gap is
    taken forwards (drift below the target, ``inc_d = max``) or backwards (drift above,
    ``inc_d = min``), the rule of §3.8.2.  The drift semi-major axis follows from eq. 5; a drift
    orbit outside ``[a_min, a_max]`` or on the wrong side of the target is infeasible (cost inf).

    Parameters
    ----------
    sense : {None, +1, -1}
        Force the sense of the RAAN correction; ``None`` returns the cheaper of both.

    Returns
    -------
    dv : ndarray
        Cost [m/s] (``inf`` if infeasible).
    a_d, inc_d : ndarray
        Drift semi-major axis [m] and inclination [rad] (``nan`` if infeasible).
    """
    rate_i = raan_rate(a_i, ecc_i, inc_i, mu, r_eq, j2)
    rate_j = raan_rate(a_j, ecc_j, inc_j, mu, r_eq, j2)
    T = np.asarray(T, dtype=float)
    best_dv = None
    senses = (+1, -1) if sense is None else (sense,)
    for s in senses:
        g = raan_gap(raan_i0, raan_j0, rate_i, rate_j, t, s)
        with np.errstate(divide="ignore", invalid="ignore"):
            r_need = rate_j + g / T
        inc_d = np.maximum(inc_i, inc_j) if s > 0 else np.minimum(inc_i, inc_j)
        a_d = sma_for_rate(r_need, inc_d, mu, r_eq, j2)
        ok = np.isfinite(a_d) & (a_d >= a_min) & (a_d <= a_max)
        ok &= (a_d <= a_j) if s > 0 else (a_d >= a_j)
        a_safe = np.where(ok, a_d, a_j)
        dv = np.where(ok, drift_transfer_dv(a_i, inc_i, a_j, inc_j, a_safe, inc_d, mu), np.inf)
        inc_arr = np.broadcast_to(inc_d, np.shape(dv))
        if best_dv is None:
            best_dv, best_a, best_inc = dv, np.where(ok, a_d, np.nan), np.where(ok, inc_arr, np.nan)
        else:
            better = dv < best_dv
            best_dv = np.where(better, dv, best_dv)
            best_a = np.where(better, a_d, best_a)
            best_inc = np.where(better, inc_arr, best_inc)
    return best_dv[()], best_a[()], best_inc[()]


__all__ = [
    "hohmann_combined_dv",
    "drift_transfer_dv",
    "rule_inclination",
    "raan_gap",
    "drift_duration",
    "sma_for_rate",
    "leg_cost_for_duration",
]
