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

from lawden.errors import InvalidInputError
from lawden.orbits.j2 import raan_rate
from lawden.orbits.maneuvers import combined_burn_dv, vis_viva

#: Fractions of the plane change given to the first burn of a transfer (``plane_split="optimal"``).
SPLIT_FRACTIONS = np.linspace(0.0, 1.0, 41)


def circle_to_ellipse_dv(r1, inc1, r_p, r_a, inc_d, mu: float, plane_split: str = "larger"):
    """Cost [m/s] circle ``r1`` (incl. ``inc1``) -> coaxial ellipse ``(r_p, r_a)`` (incl. ``inc_d``).

    Two burns, both at apsides: at ``r1`` onto the transfer ellipse ``(r1, r_x)`` and at ``r_x``
    (``r_p`` or ``r_a``, the cheaper) onto the drift ellipse; both velocities are horizontal there.

    Parameters
    ----------
    plane_split : {"larger", "optimal"}
        ``"larger"``: the whole plane change with the burn at the larger radius (Cerf 2012 eq. 7,
        the convention of the planners); ``"optimal"``: the plane change split between the two
        burns, the best of :data:`SPLIT_FRACTIONS` (a feasible manoeuvre, within ~1e-3 m/s of the
        optimal split).  Broadcasts over arrays.
    """
    r1, inc1, r_p, r_a, inc_d = (np.asarray(x, dtype=float) for x in (r1, inc1, r_p, r_a, inc_d))
    a_d = 0.5 * (r_p + r_a)
    dinc = np.abs(inc_d - inc1)
    best = np.inf
    for r_x in (r_p, r_a):
        a_t = 0.5 * (r1 + r_x)
        v_c = np.sqrt(mu / r1)
        v_t1 = vis_viva(r1, a_t, mu)
        v_tx = vis_viva(r_x, a_t, mu)
        v_dx = vis_viva(r_x, a_d, mu)
        if plane_split == "optimal":
            f = SPLIT_FRACTIONS.reshape((-1,) + (1,) * np.ndim(dinc))
            dv = np.min(combined_burn_dv(v_c, v_t1, f * dinc) + combined_burn_dv(v_tx, v_dx, (1 - f) * dinc), axis=0)
        elif plane_split == "larger":
            dv = np.where(r1 >= r_x, combined_burn_dv(v_c, v_t1, dinc) + np.abs(v_dx - v_tx),
                          np.abs(v_t1 - v_c) + combined_burn_dv(v_tx, v_dx, dinc))
        else:
            raise InvalidInputError("plane_split", plane_split, '"larger" or "optimal"')
        best = np.minimum(best, dv)
    return best[()]


def elliptic_pair_grid(model, i: int, j: int, T0: float, t_dep: float = 0.0, *, circular: bool = False,
                       plane_split: str = "larger", inc_margin: float = np.radians(1.0)) -> dict:
    """Grid optimum of leg ``i -> j`` with duration ``<= T0`` over ``(r_p, r_a, inc_d)`` (both senses).

    A derivative-free cross-check of :func:`elliptic_pair_optimum`: a coarse grid (10 km,
    0.1 deg) then a fine grid (1 km, 0.01 deg) around the 5 best coarse points, radii within the
    altitude bounds, ``inc_d`` within ``inc_margin`` of ``[min(I_i, I_j), max(I_i, I_j)]``,
    mean J2 rate with ``(1 - e^2)^-2`` (eq. 5).  ``circular=True`` imposes ``r_p = r_a``.
    Returns ``dv``, ``r_p``, ``r_a``, ``ecc``, ``inc_d`` [rad], ``T`` [s].
    """
    mu, r_eq, j2 = model.mu, model.r_eq, model.j2
    a_i, a_j, I_i, I_j = model.a[i], model.a[j], model.inc[i], model.inc[j]
    rate_j = model.rate[j]
    gaps = [float(model.gap(i, j, t_dep, s)) for s in (+1, -1)]
    lo_i, hi_i = min(I_i, I_j) - inc_margin, max(I_i, I_j) + inc_margin

    def evaluate(rp, ra, inc):
        ok = ra >= rp
        a_d = 0.5 * (rp + ra)
        e_d = (ra - rp) / (ra + rp)
        dr = raan_rate(a_d, e_d, inc, mu, r_eq, j2) - rate_j
        with np.errstate(divide="ignore", invalid="ignore"):
            T = np.where(dr > 0, gaps[0] / dr, gaps[1] / dr)
        ok &= (T > 0) & (T <= T0)
        dv = (circle_to_ellipse_dv(a_i, I_i, rp, ra, inc, mu, plane_split)
              + circle_to_ellipse_dv(a_j, I_j, rp, ra, inc, mu, plane_split))
        return np.where(ok, dv, np.inf), T, e_d

    def grid(rp_vals, ra_vals, inc_vals):
        if circular:
            rp, inc = np.meshgrid(rp_vals, inc_vals, indexing="ij")
            ra = rp
        else:
            rp, ra, inc = np.meshgrid(rp_vals, ra_vals, inc_vals, indexing="ij")
        dv, T, e_d = evaluate(rp.ravel(), ra.ravel(), inc.ravel())
        return dv, rp.ravel(), ra.ravel(), inc.ravel(), T, e_d

    lo, hi = model.a_min, model.a_max
    dv, rp, ra, inc, T, e_d = grid(np.arange(lo, hi + 1.0, 10e3), np.arange(lo, hi + 1.0, 10e3),
                                   np.arange(lo_i, hi_i + 1e-9, np.radians(0.1)))
    best = {"dv": np.inf}
    for q in np.argsort(dv)[:5]:
        if not np.isfinite(dv[q]):
            break
        w = np.arange(-10e3, 10e3 + 1.0, 1e3)
        fine = grid(np.clip(rp[q] + w, lo, hi), np.clip(ra[q] + w, lo, hi),
                    np.clip(inc[q] + np.radians(np.arange(-0.1, 0.1001, 0.01)), lo_i, hi_i))
        k = int(np.argmin(fine[0]))
        if fine[0][k] < best["dv"]:
            best = {"dv": float(fine[0][k]), "r_p": float(fine[1][k]), "r_a": float(fine[2][k]),
                    "ecc": float(fine[5][k]), "inc_d": float(fine[3][k]), "T": float(fine[4][k])}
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


__all__ = ["circle_to_ellipse_dv", "elliptic_pair_grid", "elliptic_pair_optimum", "SPLIT_FRACTIONS"]
