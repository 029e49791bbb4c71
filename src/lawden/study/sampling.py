"""Cases of a study, ordered so that neighbours follow each other, cut into warm-start chains.

Grid studies are walked along a boustrophedon ("snake") path: consecutive cases
differ by one grid step in one parameter, so each case starts from the solution of
a case one step away.  Random and Latin hypercube samples are ordered by a greedy
nearest-neighbour tour in the normalized parameter box.  The ordered list is then
cut into chains of ``study.chain`` consecutive cases; a chain is the unit of
continuation (solved in order on one worker at a time), chains run in parallel.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from lawden.study.spec import Study


@dataclass(frozen=True)
class Case:
    """One case of a study.

    Attributes
    ----------
    index : int
        Case number, stable for a given study (the key of the results file).
    chain : int
        Warm-start chain it belongs to.
    step : int
        Position inside its chain (0 = cold start).
    inputs : dict
        Swept parameter values in the units of the study (``{"thrust": 180.0}`` for kN).
    params : dict
        Every runner input in SI (base case merged with the swept values).
    """

    index: int
    chain: int
    step: int
    inputs: dict[str, float]
    params: dict[str, float]


def snake_order(shape: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Multi-indices of a grid of ``shape`` along a boustrophedon path.

    Consecutive multi-indices differ by exactly 1 in exactly one position
    (reflected mixed-radix Gray code: a digit runs backwards when the sum of the
    digits before it is odd).
    """
    out = []
    for idx in itertools.product(*(range(n) for n in shape)):
        snake = list(idx)
        parity = 0
        for k in range(len(shape)):
            if parity % 2:
                snake[k] = shape[k] - 1 - idx[k]
            parity += snake[k]
        out.append(tuple(snake))
    return out


def nearest_neighbour_order(points: np.ndarray) -> list[int]:
    """Greedy tour through ``points`` (shape (n, d), normalized), from the point closest to the origin."""
    n = len(points)
    if n == 0:
        return []
    left = set(range(n))
    cur = int(np.argmin(np.linalg.norm(points, axis=1)))
    order = [cur]
    left.remove(cur)
    while left:
        idx = np.fromiter(left, dtype=int)
        d = np.linalg.norm(points[idx] - points[cur], axis=1)
        cur = int(idx[np.argmin(d)])
        order.append(cur)
        left.remove(cur)
    return order


def sample_points(study: Study) -> list[dict[str, float]]:
    """Swept-parameter values of every case, in visiting order, in the study's units."""
    ps = study.parameters
    if study.sampling == "grid":
        grids = [p.grid() for p in ps]
        return [{p.name: float(g[i]) for p, g, i in zip(ps, grids, idx, strict=True)}
                for idx in snake_order(tuple(len(g) for g in grids))]
    rng = np.random.default_rng(study.seed)
    d = len(ps)
    if study.sampling == "lhs":
        u = qmc.LatinHypercube(d=d, seed=rng).random(study.samples)
    else:
        u = rng.random((study.samples, d))
    order = nearest_neighbour_order(u)
    vals = np.column_stack([p.from_unit_interval(u[:, k]) for k, p in enumerate(ps)])
    return [{p.name: float(vals[i, k]) for k, p in enumerate(ps)} for i in order]


def cases(study: Study) -> list[Case]:
    """All cases of ``study`` in visiting order, with their chain and step."""
    out = []
    for i, inputs in enumerate(sample_points(study)):
        params = dict(study.base)
        for p in study.parameters:
            params[p.name] = inputs[p.name] * p.si_factor
        out.append(Case(index=i, chain=i // study.chain, step=i % study.chain, inputs=inputs, params=params))
    return out


__all__ = ["Case", "cases", "snake_order", "nearest_neighbour_order", "sample_points"]
