"""The thesis' method: iterated linearized MILP (Cerf 2012 Part 2, eq. 11-17, §4.6) with HiGHS.

One iteration linearizes every feasible transfer around its reference drift semi-major axis
``a_ref`` and departure date ``t_ref`` (eq. 11): cost ``C0 + C1 alpha`` (secant slope, eq. 12),
duration ``T(a_lo, t_ref) + T1 (alpha - alpha_lo) + T2 tau`` (secant in ``a``, which
over-estimates the convex duration, and slope in ``t``), the products ``s alpha``, ``s tau`` and
``x y`` linearized by eq. 13, and solves eq. 16-17 by branch and bound (HiGHS).

Deviation from the printed eq. 16 (docs/design/debris-milp.md): the printed model links the
dates only by the ordering constraint, so the MILP could pick a departure date unrelated to the
arrival at the previous debris; we add, for each selected edge, the big-M equality
``t_j = t_i + T_L,ij + T_deorb`` and fix the departure of the first debris at ``T_deorb``.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from lawden.constants import DAY
from lawden.debris.legs import LegModel
from lawden.debris.path import leg_offsets, optimize_split
from lawden.debris.preopt import fixed_duration_path, preoptimize
from lawden.debris.transfer import drift_transfer_dv
from lawden.orbits.j2 import raan_rate

log = logging.getLogger(__name__)


def _duration(model: LegModel, i, j, a_d, inc_d, t, sense):
    """True drift duration [s] (eq. 6) of ``i -> j`` on drift ``a_d`` departing at ``t``."""
    r_d = raan_rate(a_d, 0.0, inc_d, model.mu, model.r_eq, model.j2)
    g = model.gap(i, j, t, sense)
    with np.errstate(divide="ignore", invalid="ignore"):
        T = g / (r_d - model.rate[j])
    return np.where(T > 0, T, np.inf)


def _cost(model: LegModel, i, j, a_d, inc_d):
    return drift_transfer_dv(model.a[i], model.inc[i], model.a[j], model.inc[j], a_d, inc_d, model.mu)


def _path_from_edges(edges: dict, n_nodes: int):
    succ = dict(edges)
    heads = set(succ) - set(succ.values())
    if len(heads) != 1:
        return None
    p = [heads.pop()]
    while p[-1] in succ and len(p) <= n_nodes:
        p.append(succ[p[-1]])
    return p


def solve_linearized(model: LegModel, pairs, ref, box, *, time_limit: float = 60.0):
    """Build and solve one linearized MILP (eq. 16-17 + date linking) with HiGHS.

    Parameters
    ----------
    pairs : list of (i, j, sense, inc_d)
        Candidate transfers (infeasible ones already removed, §4.5.3).
    ref : dict
        ``a`` (per pair) reference drift sma [m]; ``t`` (per node) reference departure date [s].
    box : dict
        ``a_lo``, ``a_hi`` (per pair) [m]; ``t_lo``, ``t_hi`` (per node) [s].

    Returns
    -------
    dict with ``path``, ``alpha`` (per selected pair), ``dates`` (per node), ``cost_lin``,
    ``nodes`` (B&B nodes), ``status``.
    """
    import highspy

    c = model.campaign
    n = model.n_nodes
    n_sel = c.n_select + (1 if c.start is not None else 0)
    Tmax = c.duration
    Td = c.t_deorb
    P = len(pairs)
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", float(time_limit))
    h.setOptionValue("mip_rel_gap", 1e-7)
    inf = highspy.kHighsInf
    # variable layout: s_p (P) | alpha_p (P) | p_p (P) | q_p (P) | x_k y_k z_k s_k (4n) | t_k (n)
    iS, iA, iPp, iQ = 0, P, 2 * P, 3 * P
    iX, iY, iZ, iSk, iT = 4 * P, 4 * P + n, 4 * P + 2 * n, 4 * P + 3 * n, 4 * P + 4 * n
    nv = 4 * P + 5 * n
    lb = np.zeros(nv)
    ub = np.ones(nv)
    cost = np.zeros(nv)
    integ = np.zeros(nv, dtype=int)
    C0 = np.zeros(P)
    C1 = np.zeros(P)
    T0 = np.zeros(P)
    T1 = np.zeros(P)
    T2 = np.zeros(P)
    t_ref = ref["t"]
    tau_lo = box["t_lo"] - t_ref
    tau_hi = box["t_hi"] - t_ref
    for p, (i, j, s, inc_d) in enumerate(pairs):
        a0, alo, ahi = ref["a"][p], box["a_lo"][p], box["a_hi"][p]
        C0[p] = _cost(model, i, j, a0, inc_d)
        C1[p] = (_cost(model, i, j, ahi, inc_d) - _cost(model, i, j, alo, inc_d)) / (ahi - alo)
        Tlo_ = _duration(model, i, j, alo, inc_d, t_ref[i], s)
        Thi_ = _duration(model, i, j, ahi, inc_d, t_ref[i], s)
        T1[p] = (Thi_ - Tlo_) / (ahi - alo)
        T0[p] = Tlo_ - T1[p] * (alo - a0)  # eq. 11: T(a_min, t_d) + dT/da (alpha - alpha_min)
        dt = box["t_hi"][i] - box["t_lo"][i]
        if dt > 0:
            T2[p] = (_duration(model, i, j, a0, inc_d, box["t_hi"][i], s)
                     - _duration(model, i, j, a0, inc_d, box["t_lo"][i], s)) / dt
        lb[iA + p], ub[iA + p] = alo - a0, ahi - a0
        lb[iPp + p], ub[iPp + p] = min(0.0, alo - a0), max(0.0, ahi - a0)
        lb[iQ + p], ub[iQ + p] = min(0.0, tau_lo[i]), max(0.0, tau_hi[i])
        cost[iS + p] = C0[p]
        cost[iPp + p] = C1[p]
        integ[iS + p] = 1
    integ[iX:iT] = 1
    cost[iSk:iSk + n] = c.dv_deorb
    lb[iT:iT + n] = box["t_lo"] / DAY
    ub[iT:iT + n] = box["t_hi"] / DAY
    # internal units of the MILP: days and km (well-scaled rows for HiGHS)
    KM = 1e3
    T0, T1, C1 = T0 / DAY, T1 * KM / DAY, C1 * KM
    lb[iA:iA + 2 * P] /= KM
    ub[iA:iA + 2 * P] /= KM
    lb[iQ:iQ + P] /= DAY
    ub[iQ:iQ + P] /= DAY
    t_ref = t_ref / DAY
    tau_lo, tau_hi = tau_lo / DAY, tau_hi / DAY
    Tmax, Td = Tmax / DAY, Td / DAY
    box = {**box, "t_lo": box["t_lo"] / DAY, "t_hi": box["t_hi"] / DAY}
    bad = ~np.isfinite(T0) | ~np.isfinite(T1) | ~np.isfinite(T2) | ~np.isfinite(C0) | ~np.isfinite(C1)
    ub[iS:iS + P][bad] = 0.0
    T0, T1, T2, C0, C1 = (np.nan_to_num(x, nan=0.0, posinf=0.0, neginf=0.0) for x in (T0, T1, T2, C0, C1))
    cost[iS:iS + P] = np.where(bad, 0.0, C0)
    cost[iPp:iPp + P] = C1
    h.addVars(nv, lb, ub)
    h.changeColsCost(nv, np.arange(nv), cost)
    h.changeColsIntegrality(nv, np.arange(nv), integ)

    def row(idx, val, lo, hi):
        h.addRow(lo, hi, len(idx), np.asarray(idx, dtype=np.int32), np.asarray(val, dtype=float))

    row([iS + p for p in range(P)], np.ones(P), n_sel - 1, n_sel - 1)  # sum s_ij = n - 1
    row([iZ + k for k in range(n)], np.ones(n), n_sel - 2, n_sel - 2)  # sum z_k = n - 2
    for k in range(n):
        ins = [p for p, q in enumerate(pairs) if q[1] == k]
        outs = [p for p, q in enumerate(pairs) if q[0] == k]
        row([iX + k] + [iS + p for p in ins], [1.0] + [-1.0] * len(ins), 0.0, 0.0)  # x_k = sum_i s_ik
        row([iY + k] + [iS + p for p in outs], [1.0] + [-1.0] * len(outs), 0.0, 0.0)  # y_k
        row([iSk + k, iX + k, iY + k, iZ + k], [1.0, -1.0, -1.0, 1.0], 0.0, 0.0)  # s = x + y - z
        # z = x y (eq. 13 with binary v)
        row([iZ + k, iX + k], [1.0, -1.0], -inf, 0.0)
        row([iZ + k, iY + k], [1.0, -1.0], -inf, 0.0)
        row([iZ + k, iX + k, iY + k], [1.0, -1.0, -1.0], -1.0, inf)
        # first debris departs when its operations end: t_k <= T_deorb + M x_k
        start_date = Td if c.start is None else 0.0  # days
        row([iT + k, iX + k], [1.0, -Tmax], -inf, start_date)
        if c.start is not None and k == n - 1:
            row([iX + k], [1.0], 0.0, 0.0)
            row([iY + k], [1.0], 1.0, 1.0)
    if c.start is not None:
        pass
    M = 4.0 * Tmax  # days
    tl_row_idx, tl_row_val = [], []
    for p, (i, j, _s, _inc) in enumerate(pairs):
        a_lo_p, a_hi_p = lb[iA + p], ub[iA + p]
        # products (eq. 13): p = s alpha, q = s tau_i
        row([iPp + p, iS + p], [1.0, -a_lo_p], 0.0, inf)
        row([iPp + p, iS + p], [1.0, -a_hi_p], -inf, 0.0)
        row([iPp + p, iA + p, iS + p], [1.0, -1.0, -a_hi_p], -a_hi_p, inf)
        row([iPp + p, iA + p, iS + p], [1.0, -1.0, -a_lo_p], -inf, -a_lo_p)
        tl, th = tau_lo[i], tau_hi[i]
        # tau_i = t_i - t_ref_i
        row([iQ + p, iS + p], [1.0, -tl], 0.0, inf)
        row([iQ + p, iS + p], [1.0, -th], -inf, 0.0)
        row([iQ + p, iT + i, iS + p], [1.0, -1.0, -th], -th - t_ref[i], inf)
        row([iQ + p, iT + i, iS + p], [1.0, -1.0, -tl], -inf, -tl - t_ref[i])
        # increasing dates (eq. 16): t_i - t_j + Tmax s_ij <= Tmax - T_deorb
        row([iT + i, iT + j, iS + p], [1.0, -1.0, Tmax], -inf, Tmax - Td)
        # date linking (added): t_j - t_i - T1 alpha - T2 (t_i - t_ref_i) = T0 + T_deorb if s = 1
        rhs = T0[p] + Td - T2[p] * t_ref[i]
        idx = [iT + j, iT + i, iA + p, iS + p]
        row(idx, [1.0, -(1.0 + T2[p]), -T1[p], M], -inf, rhs + M)
        row(idx, [1.0, -(1.0 + T2[p]), -T1[p], -M], rhs - M, inf)
        tl_row_idx += [iS + p, iPp + p, iQ + p]
        tl_row_val += [T0[p], T1[p], T2[p]]
    # T_L <= T_max (eq. 17) with sum_k s_k T_k
    tl_row_idx += [iSk + k for k in range(n)]
    tl_row_val += [Td] * n
    row(tl_row_idx, tl_row_val, -inf, Tmax)
    h.run()
    st = h.getModelStatus()
    ok = st == highspy.HighsModelStatus.kOptimal
    info = h.getInfo()
    out = {"status": str(st), "nodes": int(getattr(info, "mip_node_count", 0)), "path": None}
    if not ok:
        return out
    x = np.array(h.getSolution().col_value)
    sel = [p for p in range(P) if x[iS + p] > 0.5]
    edges = {pairs[p][0]: pairs[p][1] for p in sel}
    out.update(path=_path_from_edges(edges, n), alpha={p: x[iA + p] * KM for p in sel}, dates=x[iT:iT + n] * DAY,
               cost_lin=float(h.getInfo().objective_function_value), selected=sel)
    return out


def solve_thesis(campaign, *, T0_days: float = 61.0, max_iter: int = 15, da0: float = 60e3, dt0: float = 30 * DAY,
                 model: LegModel | None = None, time_limit: float = 60.0) -> dict:
    """Cerf's iteration (§4.6): pre-optimization, iterated linearized MILP, post-optimization.

    Returns a dict with ``initial`` (the fixed-duration path of Table 5), ``iterations`` (rows of
    Table 6: iteration, nodes, path, true cost [m/s], true duration [days]), ``path``,
    ``split`` (post-optimized :func:`optimize_split` dict), ``total``, ``time``.
    """
    t_start = time.perf_counter()
    m = model or LegModel(campaign)
    c = campaign
    n = m.n_nodes
    T0 = T0_days * DAY
    # §4.5: pre-optimization of every pair at the mission start for T <= T0
    pre = preoptimize(m, T0, t_dep=leg_offsets(m, 1)[0], dv_max=c.dv_max)
    pairs = []
    a_ref = []
    for i in range(n):
        for j in range(n):
            if i == j or not pre.feasible[i, j] or (c.start is not None and j == n - 1):
                continue
            pairs.append((i, j, int(pre.sense[i, j]), float(pre.inc_d[i, j])))
            a_ref.append(float(pre.a_d[i, j]))
    a_ref = np.array(a_ref)
    # §5.2: initial path with T0 per transfer at successive dates
    init_total, init_path, init_costs = fixed_duration_path(m, T0)
    rows = [{"iteration": "initial", "nodes": None, "path": init_path, "dv": init_total,
             "duration_days": T0_days * c.n_legs}]
    # reference dates: successive T0 allocations along the initial path, else the start
    t_ref = np.full(n, leg_offsets(m, 1)[0])
    if init_path is not None:
        for k, node in enumerate(init_path):
            t_ref[node] = k * T0 + k * c.t_deorb + leg_offsets(m, 1)[0]
    side = np.array([p[2] for p in pairs])
    a_j = np.array([m.a[p[1]] for p in pairs])
    eps = 2e3  # keep the interval off the duration asymptote a_d = a_j (§4.5.3)
    side_lo = np.where(side > 0, c.a_min, a_j + eps)
    side_hi = np.where(side > 0, a_j - eps, c.a_max)
    da, dt = da0, dt0
    prev_path, prev_total = init_path, init_total
    best = None
    for it in range(1, max_iter + 1):
        a_lo = np.clip(a_ref - da, side_lo, side_hi)
        a_hi = np.clip(a_ref + da, side_lo, side_hi)
        a_ref = np.clip(a_ref, side_lo, side_hi)
        a_hi = np.maximum(a_hi, a_lo + 1.0)
        # dates: the duration is affine in the departure date (eq. 6), so the date interval only
        # needs to keep the modulo branch; the date variables range over the whole mission
        t_lo = np.zeros(n)
        t_hi = np.full(n, c.duration)
        sol = solve_linearized(m, pairs, {"a": a_ref, "t": t_ref},
                               {"a_lo": a_lo, "a_hi": a_hi, "t_lo": t_lo, "t_hi": t_hi}, time_limit=time_limit)
        if sol["path"] is None:
            log.info("iteration %d: %s", it, sol["status"])
            rows.append({"iteration": it, "nodes": sol["nodes"], "path": None, "dv": np.nan, "duration_days": np.nan})
            da, dt = da * 0.5, dt * 0.5
            continue
        path = sol["path"]
        # move the references of the selected transfers; true cost and duration on that path
        for p, alpha in sol["alpha"].items():
            a_ref[p] = a_ref[p] + alpha
        pidx = {(pairs[p][0], pairs[p][1]): p for p in sol["selected"]}
        t = leg_offsets(m, 1)[0]
        total = 0.0
        for k in range(len(path) - 1):
            p = pidx[(path[k], path[k + 1])]
            i, j, s, inc_d = pairs[p]
            T = float(_duration(m, i, j, a_ref[p], inc_d, t, s))
            total += float(_cost(m, i, j, a_ref[p], inc_d))
            t_ref[i] = t
            t = t + T + c.t_deorb
            t_ref[j] = t
        total += c.dv_deorb * c.n_select
        dur = (t - c.t_deorb) / DAY if c.start is None else t / DAY
        rows.append({"iteration": it, "nodes": sol["nodes"], "path": path, "dv": total, "duration_days": dur})
        log.info("iteration %d: %s %.1f m/s %.1f d", it, path, total, dur)
        if best is None or (total < best[0] and dur * DAY <= c.duration * 1.01):
            best = (total, path)
        if path == prev_path:
            da, dt = da * 0.5, dt * 0.5  # §4.6.2: path stable -> tighten the intervals
            if prev_total is not None and abs(prev_total - total) < 0.1:
                break
        prev_path, prev_total = path, total
    final_path = best[1] if best is not None else init_path
    split = optimize_split(m, final_path, c.transfer_time_budget) if final_path is not None else None
    total = split["total"] + c.dv_deorb * c.n_select if split is not None else np.inf
    return {"initial": {"path": init_path, "total": init_total, "costs": init_costs, "T_leg": T0},
            "iterations": rows, "path": final_path, "split": split, "total": total,
            "time": time.perf_counter() - t_start, "pairs": len(pairs)}


__all__ = ["solve_thesis", "solve_linearized"]
