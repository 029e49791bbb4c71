"""Pre-optimization of every ordered pair for a duration bound T0 (Cerf 2012 Part 2, §4.5).

``min dv_ij`` s.t. ``T_ij <= T0`` for a departure at a given date, over the drift semi-major
axis and the sense of the RAAN correction (the drift inclination follows the rule of §3.8.2 and
the drift orbit is circular, Remark 5).  Vectorized over all pairs and a grid of durations in
``(0, T0]``; infeasible transfers (drift outside the altitude bounds) and transfers above
``dv_max`` are flagged (§4.5.3).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from lawden.debris.legs import LegModel


@dataclass(frozen=True)
class PairTable:
    """Pre-optimized transfers of all ordered pairs (arrays of shape (n_nodes, n_nodes)).

    ``dv`` [m/s] (``inf`` if infeasible or filtered), ``T`` [s], ``a_d`` [m], ``inc_d`` [rad],
    ``sense`` (+1 forwards, -1 backwards), ``feasible`` (bool).
    """

    dv: np.ndarray
    T: np.ndarray
    a_d: np.ndarray
    inc_d: np.ndarray
    sense: np.ndarray
    feasible: np.ndarray
    T0: float
    t_dep: float


def preoptimize(model: LegModel, T0: float, t_dep: float = 0.0, dv_max: float = np.inf, n_grid: int = 64) -> PairTable:
    """Pre-optimize every ordered pair for ``T <= T0`` departing at ``t_dep`` [s] (§4.5.1)."""
    n = model.n_nodes
    I, J = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    Tg = np.linspace(T0 / n_grid, T0, n_grid)
    dv, a_d, inc_d, s = model.cost(I[..., None], J[..., None], t_dep, Tg[None, None, :])
    dv = np.where((I == J)[..., None], np.inf, dv)
    k = np.argmin(dv, axis=-1)
    take = lambda x: np.take_along_axis(x, k[..., None], axis=-1)[..., 0]  # noqa: E731
    best = take(dv)
    feas = np.isfinite(best) & (best <= dv_max)
    return PairTable(dv=np.where(feas, best, np.inf), T=np.where(feas, Tg[k], np.nan), a_d=take(a_d),
                     inc_d=take(np.broadcast_to(inc_d, dv.shape)), sense=take(np.broadcast_to(s, dv.shape)),
                     feasible=feas, T0=T0, t_dep=t_dep)


def slot_costs(model: LegModel, T_leg: float, *, at_most: bool = True, n_grid: int = 200) -> np.ndarray:
    """Leg costs [m/s] of every ordered pair in every time slot, shape (L, n_nodes, n_nodes).

    Slot ``k`` departs at ``k T_leg + offset_k``; the leg lasts ``<= T_leg`` (the
    pre-optimization of §4.5, ``at_most=True``) or exactly ``T_leg``.
    """
    c = model.campaign
    L = c.n_legs
    n = model.n_nodes
    from lawden.debris.path import leg_offsets

    off = leg_offsets(model, L)
    I, J = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    Tg = np.linspace(T_leg / n_grid, T_leg, n_grid) if at_most else np.array([T_leg])
    C = np.stack([model.cost(I[..., None], J[..., None], k * T_leg + off[k], Tg[None, None, :])[0].min(axis=-1)
                  for k in range(L)])
    C[:, np.arange(n), np.arange(n)] = np.inf
    return C


def fixed_duration_path(model: LegModel, T_leg: float, *, at_most: bool = True, max_enum: int = 2_000_000):
    """Best path when every transfer gets a slot of ``T_leg`` (Cerf 2012 §5.2, Table 5; §5.4).

    Leg ``k`` departs at ``k T_leg + offset_k`` and lasts ``<= T_leg`` (``at_most``, the
    pre-optimization semantics) or exactly ``T_leg``; exhaustive enumeration of the ordered
    selections (``N!/(N-n)!`` <= ``max_enum``).  Returns ``(total, path, costs)``.
    """
    c = model.campaign
    L = c.n_legs
    N = c.n_candidates
    n = model.n_nodes
    C = slot_costs(model, T_leg, at_most=at_most)
    count = 1
    for q in range(c.n_select):
        count *= N - q
    if count > max_enum:
        raise ValueError(f"{count} ordered selections exceed max_enum = {max_enum}")
    starts = [n - 1] if c.start is not None else None
    best = (np.inf, None)
    for perm in itertools.permutations(range(N), c.n_select):
        p = (starts + list(perm)) if starts else perm
        tot = sum(C[k, p[k], p[k + 1]] for k in range(L))
        if tot < best[0]:
            best = (tot, list(p))
    if best[1] is None:
        return np.inf, None, None
    p = best[1]
    return float(best[0]) + c.dv_deorb * c.n_select, p, np.array([C[k, p[k], p[k + 1]] for k in range(L)])


__all__ = ["PairTable", "preoptimize", "fixed_duration_path", "slot_costs"]
