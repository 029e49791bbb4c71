"""Bi-impulse model of the upper-stage transfer (Cerf 2012, Part 1 §5).

The continuous-thrust problem at infinite thrust: an impulse at ignition t0, a
Keplerian coast, an impulse at injection.  Written as a rendezvous with the
injection point (eq. 121-126), the transfer is a Lambert problem and the whole
problem is an unconstrained NLP in two variables: the injection polar angle
``theta_f`` (equivalently the initial anomaly L_T0 on the target orbit) and the
coast duration ``tof``.

The injection is at the perigee of the target orbit with free downrange
(eq. 72): position ``r_f (cos theta_f, sin theta_f)``, velocity ``v_f`` along
the local horizontal.  For a circular target this is the thesis' free
injection anomaly; for an elliptic one it is the perigee injection of eq. 72.

The initial costate of the finite-thrust problem is the gradient of the optimal
final mass with respect to the initial state (eq. 127-128), in the
normalization p_m(t_f) = 1 (costates in kg per state unit):

* ``"multipliers"``: the Lagrange multipliers of the reformulation eq. 132,
  which by the envelope theorem equal the partial derivatives of m_f with
  respect to X0 at the optimal NLP variables (central differences);
* ``"finite-differences"``: one re-optimization per perturbed component (§5.2.1);
* ``"hohmann"``: the analytic estimate eq. 138 for p_r, p_v, p_m (p_gamma and
  p_phi taken from the multipliers, as the thesis says they must be).

All inputs and outputs are SI (m, s, kg, rad).  Pure kernels: no I/O.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from lawden.errors import InvalidInputError, check_positive
from lawden.orbits.izzo import LambertConvergenceError

log = logging.getLogger(__name__)

_STATE_NAMES = ("r", "phi", "v", "gamma", "m")


def _lambert(mu: float, r1: tuple, r2: tuple, tof: float) -> tuple:
    """Zero-revolution prograde Lambert arc (Izzo 2015), planar positions ``(x, y, 0)`` [m].

    The same kernel and checks as :func:`lawden.orbits.lambert.lambert` (``izzo2015``
    back-end: positive ``tof`` and ``mu``, finite nonzero positions, not collinear), done on
    plain floats: the NLP calls it about a thousand times per solve.
    """
    from lawden.orbits.izzo import izzo2015
    from lawden.orbits.lambert import COLLINEAR_SIN_TOL

    tof = check_positive("tof", tof, "s")
    mu = check_positive("mu", mu, "m^3/s^2")
    a1, b1, c1 = (float(q) for q in r1)
    a2, b2, c2 = (float(q) for q in r2)
    n1, n2 = a1 * a1 + b1 * b1 + c1 * c1, a2 * a2 + b2 * b2 + c2 * c2
    for name, r, nn in (("r1", r1, n1), ("r2", r2, n2)):
        if not math.isfinite(nn):
            raise InvalidInputError(name, r, "a position vector of 3 finite numbers in m")
        if not nn > 0.0:
            raise InvalidInputError(name, r, "a nonzero position vector in m")
    hx, hy, hz = b1 * c2 - c1 * b2, c1 * a2 - a1 * c2, a1 * b2 - b1 * a2
    if math.sqrt(hx * hx + hy * hy + hz * hz) / math.sqrt(n1 * n2) < COLLINEAR_SIN_TOL:
        raise InvalidInputError("r2", r2, "a position not collinear with r1 (transfer angle 0 or 180 deg "
                                "leaves the transfer plane undefined)")
    return izzo2015((a1, b1, c1), (a2, b2, c2), tof, mu, 0, True, True)


@dataclass(frozen=True)
class BiImpulse:
    """Optimal bi-impulse transfer and the finite-thrust initialization derived from it.

    Attributes
    ----------
    theta_f : float
        Injection polar angle, measured from the ignition polar angle [rad].
    tof : float
        Coast (transfer) duration [s].
    dv0, dvf : float
        Impulse moduli at ignition and at injection [m/s].
    dv0_vec, dvf_vec : ndarray (2,)
        Impulses in the local (radial, horizontal) frame at each end [m/s].
    m_coast : float
        Mass after the first impulse [kg].
    final_mass : float
        m_f = m0 exp(-(dv0 + dvf)/v_e) [kg] (eq. 125).
    costate0 : ndarray (5,)
        Initial costate (p_r, p_phi, p_v, p_gamma, p_m) in SI: kg/m, kg/rad,
        kg/(m/s), kg/rad, kg/kg (normalization p_m(t_f) = 1).
    costate_method : str
        How ``costate0`` was obtained.
    nlp_evaluations : int
        Lambert solves used by the NLP (points revisited by Nelder-Mead are not solved again).
    """

    theta_f: float
    tof: float
    dv0: float
    dvf: float
    dv0_vec: np.ndarray
    dvf_vec: np.ndarray
    m_coast: float
    final_mass: float
    costate0: np.ndarray
    costate_method: str
    nlp_evaluations: int

    def burn_durations(self, thrust: float, v_e: float, m0: float) -> tuple[float, float]:
        """Boost durations at thrust ``thrust`` [N] from eq. 140 [s]."""
        t1 = m0 * v_e / thrust * (1.0 - math.exp(-self.dv0 / v_e))
        t2 = self.m_coast * v_e / thrust * (1.0 - math.exp(-self.dvf / v_e))
        return t1, t2


def _dv_total(x0: np.ndarray, theta_f: float, tof: float, r_f: float, v_f: float, mu: float):
    """Impulses of the Lambert transfer from polar state ``x0 = (r, phi, v, gamma)``.

    Returns (dv0, dvf, dv0_vec_local, dvf_vec_local), or None when Lambert fails.
    """
    r0, phi0, v0, g0 = (float(x) for x in x0)
    c0, s0 = math.cos(phi0), math.sin(phi0)
    th = phi0 + theta_f
    cf, sf = math.cos(th), math.sin(th)
    try:
        v1, v2 = _lambert(mu, (r0 * c0, r0 * s0, 0.0), (r_f * cf, r_f * sf, 0.0), tof)
    except (InvalidInputError, LambertConvergenceError):
        # no transfer (collinear geometry, non-positive time, no convergence): not a candidate
        return None
    v1x, v1y, v2x, v2y = float(v1[0]), float(v1[1]), float(v2[0]), float(v2[1])
    if not all(math.isfinite(q) for q in (v1x, v1y, v2x, v2y)):
        return None
    # impulses in the local (radial, horizontal) frames; initial velocity (v sin g, v cos g)
    d0 = (v1x * c0 + v1y * s0 - v0 * math.sin(g0), -v1x * s0 + v1y * c0 - v0 * math.cos(g0))
    df = (-(v2x * cf + v2y * sf), v_f - (-v2x * sf + v2y * cf))
    return math.hypot(*d0), math.hypot(*df), np.array(d0), np.array(df)


def _final_mass(x0, m0, theta_f, tof, r_f, v_f, mu, v_e) -> float:
    out = _dv_total(np.asarray(x0, float), theta_f, tof, r_f, v_f, mu)
    if out is None:
        return -math.inf
    return m0 * math.exp(-(out[0] + out[1]) / v_e)


def _optimize(x0, m0, r_f, v_f, mu, v_e, guess=None) -> tuple[float, float, int]:
    """Maximize m_f over (theta_f, tof): coarse grid, then Nelder-Mead polish (eq. 126)."""
    r0 = x0[0]
    a_h = 0.5 * (r0 + r_f)
    t_h = math.pi * math.sqrt(a_h**3 / mu)  # Hohmann half period: scale of the search box
    neval = 0
    memo: dict[tuple[float, float], float] = {}  # Nelder-Mead revisits points (restarts, shrinks)

    def negm(y):
        nonlocal neval
        th, tof = float(y[0]), float(y[1])
        if not (1e-3 < th < 2 * math.pi - 1e-3) or tof <= 1.0:
            return 1e30
        key = (th, tof)
        if key in memo:
            return memo[key]
        neval += 1
        mf = _final_mass(x0, m0, th, tof, r_f, v_f, mu, v_e)
        memo[key] = out = -mf / m0 if math.isfinite(mf) else 1e30
        return out

    if guess is None:
        best = (1e30, None)
        for th in np.linspace(0.1, 2 * math.pi - 0.1, 18):
            for tof in np.linspace(0.05, 2.5, 20) * t_h:
                f = negm((th, tof))
                if f < best[0]:
                    best = (f, (th, tof))
        if best[1] is None:
            raise InvalidInputError("problem", "bi-impulse", "a geometry where a Lambert transfer exists")
        guess = best[1]
    y = np.array(guess, float)
    for _ in range(3):  # restarts make Nelder-Mead robust on the flat valley (Fig. 12)
        res = optimize.minimize(negm, y, method="Nelder-Mead",
                                options={"xatol": 1e-10, "fatol": 1e-15, "maxiter": 4000,
                                         "initial_simplex": [y, y + [0.02, 0.0], y + [0.0, 0.01 * t_h]]})
        y = res.x
    return float(y[0]), float(y[1]), neval


def _gradient(fun, x: np.ndarray, steps: np.ndarray) -> np.ndarray:
    g = np.zeros_like(x)
    for i, h in enumerate(steps):
        e = np.zeros_like(x)
        e[i] = h
        g[i] = (fun(x + e) - fun(x - e)) / (2 * h)
    return g


def solve_bi_impulse(
    x0: tuple[float, float, float, float],
    m0: float,
    r_f: float,
    v_f: float,
    mu: float,
    v_e: float,
    costate_method: str = "multipliers",
) -> BiImpulse:
    """Optimal bi-impulse transfer from a polar state to a perigee injection (Cerf 2012 §5.1-5.2).

    Parameters
    ----------
    x0 : (r, phi, v, gamma)
        Ignition state [m, rad, m/s, rad].
    m0 : float
        Ignition mass [kg].
    r_f, v_f : float
        Injection radius [m] and horizontal injection speed [m/s].
    mu : float
        Gravitational parameter [m^3/s^2].
    v_e : float
        Exhaust velocity [m/s].
    costate_method : {"multipliers", "finite-differences", "hohmann"}
        Initial costate estimate (§5.2.1-5.2.3).

    Returns
    -------
    BiImpulse
    """
    if costate_method not in ("multipliers", "finite-differences", "hohmann"):
        raise InvalidInputError("costate_method", costate_method,
                                "'multipliers', 'finite-differences' or 'hohmann'")
    x0 = np.asarray(x0, float)
    th, tof, neval = _optimize(x0, m0, r_f, v_f, mu, v_e)
    dv0, dvf, d0, df = _dv_total(x0, th, tof, r_f, v_f, mu)
    mf = m0 * math.exp(-(dv0 + dvf) / v_e)
    X = np.array([*x0, m0])
    steps = np.array([10.0, 1e-6, 0.01, 1e-6, 1.0])

    if costate_method == "finite-differences":
        def fopt(X):
            t, f, _ = _optimize(X[:4], X[4], r_f, v_f, mu, v_e, guess=(th - (X[1] - x0[1]), tof))
            return _final_mass(X[:4], X[4], t, f, r_f, v_f, mu, v_e)
        # larger steps so that the re-optimization tolerance does not pollute the difference
        p = _gradient(fopt, X, steps * 10)
    else:
        p = _gradient(lambda X: _final_mass(X[:4], X[4], th, tof, r_f, v_f, mu, v_e), X, steps)
    if costate_method == "hohmann":
        h = hohmann_costate(x0[0], x0[2], m0, r_f, v_f, mu, v_e)
        p[0], p[2], p[4] = h["p_r"], h["p_v"], h["p_m"]
    p[1] = 0.0 if abs(p[1]) < 1e-9 * abs(p[2]) * x0[2] else p[1]
    log.info("bi-impulse: m_f=%.3f kg tof=%.2f s theta_f=%.3f deg", mf, tof, math.degrees(th))
    return BiImpulse(theta_f=th, tof=tof, dv0=dv0, dvf=dvf, dv0_vec=d0, dvf_vec=df,
                     m_coast=m0 * math.exp(-dv0 / v_e), final_mass=mf, costate0=p,
                     costate_method=costate_method, nlp_evaluations=neval)


def hohmann_costate(r0: float, v0: float, m0: float, r_f: float, v_f: float, mu: float, v_e: float) -> dict:
    """Analytic costate estimate of a Hohmann-like transfer (Cerf 2012 eq. 135-138).

    Returns a dict with ``v0_plus``, ``vf_minus`` [m/s] (eq. 136), ``final_mass`` [kg]
    (eq. 125 with the tangential impulses eq. 137) and ``p_r`` [kg/m], ``p_v``
    [kg/(m/s)], ``p_m`` [-] (eq. 138).
    """
    a = 0.5 * (r0 + r_f)
    v0p = math.sqrt(mu * (2 / r0 - 1 / a))
    vfm = math.sqrt(mu * (2 / r_f - 1 / a))
    mf = m0 * math.exp(-((v0p - v0) + (v_f - vfm)) / v_e)
    return {"v0_plus": v0p, "vf_minus": vfm, "final_mass": mf,
            "p_r": mf / v_e * (mu / (r0**2 * v0p) - mu / (4 * a**2) * (1 / v0p - 1 / vfm)),
            "p_v": mf / v_e, "p_m": mf / m0}


def bi_impulse_final_mass(x0, m0, theta_f, tof, r_f, v_f, mu, v_e) -> float:
    """Final mass [kg] of the bi-impulse transfer at given (theta_f [rad], tof [s]) (eq. 125); -inf if none."""
    return _final_mass(np.asarray(x0, float), m0, theta_f, tof, r_f, v_f, mu, v_e)


def bi_impulse_for(problem, costate_method: str = "multipliers") -> BiImpulse:
    """:func:`solve_bi_impulse` on an :class:`~lawden.ascent.problem.UpperStageProblem`."""
    ig, tg, veh = problem.ignition, problem.target, problem.vehicle
    return solve_bi_impulse((ig.r, ig.phi, ig.v, ig.gamma), veh.m0, tg.r_f, tg.v_f, problem.mu, veh.v_e,
                            costate_method=costate_method)


__all__ = ["BiImpulse", "solve_bi_impulse", "hohmann_costate", "bi_impulse_final_mass", "bi_impulse_for"]
