"""Elliptical drift orbits: the Remark 5 check of the pre-optimization (Cerf 2012 Part 2).

The pre-optimization of the thesis (§4.5.1, eq. 18) is solved with a free drift eccentricity and
"the optimum is found to be a null eccentricity".  This module solves that pair problem with a
coaxial elliptical drift orbit ``(r_p, r_a)`` (apsidal line free, so every transfer burn is at
an apsis) and a free drift inclination, to check the claim under lawden's model.

Transfer circle ``r1`` -> ellipse ``(r_p, r_a)``: a transfer ellipse ``(r1, r_x)`` with ``r_x`` one
apsis of the drift ellipse, i.e. a burn at ``r1`` and one at ``r_x`` (the cheaper choice of
``r_x``); the plane change is combined with the burn at the larger radius.  The reverse transfer
is symmetric.  With ``r_p = r_a`` it reduces to :func:`~lawden.debris.transfer.hohmann_combined_dv`.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from lawden.orbits.j2 import raan_rate
from lawden.orbits.maneuvers import combined_burn_dv, vis_viva


def circle_to_ellipse_dv(r1: float, inc1: float, r_p: float, r_a: float, inc_d: float, mu: float) -> float:
    """Cost [m/s] circle ``r1`` (incl. ``inc1``) -> coaxial ellipse ``(r_p, r_a)`` (incl. ``inc_d``)."""
    a_d = 0.5 * (r_p + r_a)
    best = np.inf
    dinc = abs(inc_d - inc1)
    for r_x in (r_p, r_a):
        a_t = 0.5 * (r1 + r_x)
        v_c = np.sqrt(mu / r1)
        v_t1 = vis_viva(r1, a_t, mu)
        v_tx = vis_viva(r_x, a_t, mu)
        v_dx = vis_viva(r_x, a_d, mu)
        if r1 >= r_x:  # plane change at r1 (larger radius)
            dv = combined_burn_dv(v_c, v_t1, dinc) + abs(v_dx - v_tx)
        else:
            dv = abs(v_t1 - v_c) + combined_burn_dv(v_tx, v_dx, dinc)
        best = min(best, float(dv))
    return best


def elliptic_pair_optimum(model, i: int, j: int, T0: float, t_dep: float = 0.0, sense: int | None = None) -> dict:
    """Minimize the cost of leg ``i -> j`` with duration ``<= T0`` over ``(r_p, r_a, inc_d)``.

    SLSQP from several starts (circular rule solutions and eccentric ones).  Returns ``dv``,
    ``r_p``, ``r_a``, ``ecc``, ``inc_d``, ``T`` of the best point found, and ``dv_circular``: the
    circular-drift optimum with free inclination from the same solver (the comparison of Remark 5).
    """
    mu, r_eq, j2 = model.mu, model.r_eq, model.j2
    a_i, a_j = model.a[i], model.a[j]
    I_i, I_j = model.inc[i], model.inc[j]
    rate_j = model.rate[j]
    senses = (+1, -1) if sense is None else (sense,)
    lo, hi = model.a_min, model.a_max
    scale = 1e5  # m

    def parts(x):
        r_p, r_a, inc_d = x[0] * scale, x[1] * scale, x[2]
        a_d = 0.5 * (r_p + r_a)
        e_d = (r_a - r_p) / (r_a + r_p)
        return r_p, r_a, inc_d, a_d, e_d

    def cost(x):
        r_p, r_a, inc_d, _, _ = parts(x)
        return (circle_to_ellipse_dv(a_i, I_i, r_p, r_a, inc_d, mu)
                + circle_to_ellipse_dv(a_j, I_j, r_p, r_a, inc_d, mu))

    results = {}
    for circular in (False, True):
        best = {"dv": np.inf}
        for s in senses:
            g = float(model.gap(i, j, t_dep, s))

            def dur_margin(x, g=g, s=s):
                _, _, inc_d, a_d, e_d = parts(x)
                rd = raan_rate(a_d, e_d, inc_d, mu, r_eq, j2)
                dr = rd - rate_j
                if s * dr <= 0:
                    return -1.0
                return 1.0 - (g / dr) / T0  # >= 0  <=>  T <= T0

            cons = [{"type": "ineq", "fun": dur_margin},
                    {"type": "ineq", "fun": lambda x: x[1] - x[0]}]
            if circular:
                cons.append({"type": "eq", "fun": lambda x: x[1] - x[0]})
            bnds = [(lo / scale, hi / scale), (lo / scale, hi / scale),
                    (min(I_i, I_j) - np.radians(1.0), max(I_i, I_j) + np.radians(1.0))]
            for a0 in np.linspace(lo, hi, 5):
                for de in ((0.0, 40e3) if not circular else (0.0,)):
                    for inc0 in (I_i, I_j):
                        x0 = np.array([max(a0 - de, lo) / scale, min(a0 + de, hi) / scale, inc0])
                        try:
                            r = minimize(cost, x0, method="SLSQP", bounds=bnds, constraints=cons,
                                         options={"maxiter": 200, "ftol": 1e-9})
                        except ValueError:
                            continue
                        ok = all(c["fun"](r.x) >= -1e-7 if c["type"] == "ineq" else abs(c["fun"](r.x)) < 1e-6
                                 for c in cons)
                        if ok and r.fun < best["dv"]:
                            r_p, r_a, inc_d, a_d, e_d = parts(r.x)
                            rd = raan_rate(a_d, e_d, inc_d, mu, r_eq, j2)
                            best = {"dv": float(r.fun), "r_p": r_p, "r_a": r_a, "ecc": e_d, "inc_d": inc_d,
                                    "T": float(g / (rd - rate_j)), "sense": s}
        results[circular] = best
    out = dict(results[False])
    out["dv_circular"] = results[True]["dv"]
    return out


__all__ = ["circle_to_ellipse_dv", "elliptic_pair_optimum"]
