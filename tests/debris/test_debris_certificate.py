"""The exact method's certificate (docs/design/debris-exact.md): proven leg bounds, the Table 4
certificate, brute-force enumeration on small instances, and a gap that does not close.

The leg bounds must not rest on sampled slopes: they are checked here against dense evaluations
of the closed-form cost (eq. 5-7), including the cells that contain a kink (a burn vanishing at
``a_d = a_i`` or ``a_d = a_j``).
"""

import itertools

import numpy as np
import pytest

from lawden.constants import DAY, MU_EARTH, R_EQ_EARTH
from lawden.debris import Debris, campaign, plan
from lawden.debris.exact import solve_exact
from lawden.debris.legs import LegModel, drift_cost_lower_bound, hohmann_lower_bound, sma_interval
from lawden.debris.path import evaluate, leg_offsets, optimize_split
from lawden.debris.transfer import drift_transfer_dv, hohmann_combined_dv, sma_for_rate
from lawden.orbits.j2 import raan_rate

OPT_PATH = ["5", "8", "2", "6", "10"]


def test_cell_bound_below_dense_cost():
    """The interval bound of the four burns is below every dense sample of the cost on the cell
    (1e-6 m/s: rounding of the double evaluation), and tight: <= 0.1 m/s loss on 100 m cells."""
    rng = np.random.default_rng(3)
    n = 3000
    a_i, a_j = rng.uniform(6.8e6, 7.6e6, (2, n))
    inc_i, inc_j, inc_d = np.radians(rng.uniform(95.0, 102.0, (3, n)))
    h = rng.choice([100.0, 2000.0, 50e3], n)
    x0 = rng.uniform(6.75e6, 7.65e6, n)
    kink = rng.random(n) < 0.3  # cells containing a_i (a burn vanishes there)
    x0 = np.where(kink, a_i - h * rng.random(n), x0)
    x = x0[:, None] + h[:, None] * np.linspace(0.0, 1.0, 1001)[None, :]
    f = drift_transfer_dv(a_i[:, None], inc_i[:, None], a_j[:, None], inc_j[:, None], x, inc_d[:, None], MU_EARTH)
    lb = drift_cost_lower_bound(a_i, inc_i, a_j, inc_j, x0, x0 + h, inc_d, MU_EARTH)
    assert np.all(lb <= f.min(axis=1) + 1e-6)
    small = h == 100.0
    assert np.max(f.min(axis=1)[small] - lb[small]) < 0.1
    # a degenerate cell (one point) gives the cost itself
    one = hohmann_lower_bound(7.0e6, 7.0e6, 7.2e6, np.radians(1.0), MU_EARTH)
    assert one == pytest.approx(hohmann_combined_dv(7.0e6, 7.2e6, 0.0, np.radians(1.0), MU_EARTH), abs=1e-9)


def test_sma_interval_both_senses_of_cos():
    """Retrograde and prograde orbits: the interval contains the radii of every rate in the range."""
    j2 = 1.08263e-3
    for inc in np.radians([60.0, 98.0]):
        a = np.linspace(6.8e6, 7.6e6, 50)
        r = raan_rate(a, 0.0, inc, MU_EARTH, R_EQ_EARTH, j2)
        lo, hi = sma_interval(r.min(), r.max(), inc, MU_EARTH, R_EQ_EARTH, j2)
        assert lo <= a.min() and hi >= a.max()
        assert lo == pytest.approx(a.min(), rel=1e-8) and hi == pytest.approx(a.max(), rel=1e-8)
        assert sma_for_rate(r[10], inc, MU_EARTH, R_EQ_EARTH, j2) == pytest.approx(a[10], rel=1e-12)
    # a range that crosses zero: the far end is unbounded
    lo, hi = sma_interval(-1e-9, 1e-7, np.radians(98.0), MU_EARTH, R_EQ_EARTH, j2)
    assert np.isinf(hi) and lo > 0


def test_box_bound_below_sampled_legs(cerf_campaign):
    """LegModel.lower_bound on random (date, duration) boxes <= 400 sampled costs in each box."""
    m = LegModel(cerf_campaign)
    rng = np.random.default_rng(11)
    n = 1500
    N = cerf_campaign.n_candidates
    i = rng.integers(0, N, n)
    j = (i + rng.integers(1, N, n)) % N
    tl = rng.uniform(0, 300, n) * DAY
    th = tl + rng.choice([0.0, 0.5, 5.0, 60.0], n) * DAY
    Tl = rng.uniform(0.5, 200, n) * DAY
    Th = Tl + rng.choice([0.01, 1.0, 20.0], n) * DAY
    lb = m.lower_bound(i, j, tl, th, Tl, Th)
    u = rng.random((2, n, 400))
    t = tl[:, None] + u[0] * (th - tl)[:, None]
    T = Tl[:, None] + u[1] * (Th - Tl)[:, None]
    c = m.cost(i[:, None], j[:, None], t, T)[0]
    assert np.all(lb <= c.min(axis=1) + 1e-9)
    assert np.isfinite(lb).sum() >= np.isfinite(c.min(axis=1)).sum()


def test_table4_certificate(cerf_campaign):
    """Table 4 (5 of 11, 365 d, printed J2): certified with the default tolerance
    max(0.5 m/s, 0.5 %) = 2.50 m/s; the rigorous gap is 0.71 m/s (< 1 m/s, certified at 1 m/s too)."""
    r = plan(cerf_campaign, method="exact", tol=1.0)
    assert r.certified_optimal and r.path == OPT_PATH
    assert r.total_dv_mps == pytest.approx(499.05, abs=0.05)
    assert r.lower_bound_mps == pytest.approx(498.35, abs=0.1)
    assert 0.0 <= r.gap_mps < 1.0


def test_gap_that_does_not_close_is_not_certified(cerf_campaign):
    """With a tolerance below the rigorous gap (0.71 m/s) the same run is not certified."""
    raw = solve_exact(cerf_campaign, tol=0.1)
    assert raw["path"] is not None and raw["gap"] > 0.1
    assert not raw["certified"]
    r = plan(cerf_campaign, method="exact", tol=0.1)
    assert r.success and not r.certified_optimal and r.message == "best plan found, not certified"
    # coarse duration cells (ratio 1.3) give a weaker but still valid bound; the flag follows the gap
    coarse = solve_exact(cerf_campaign, ratio=1.3)
    assert coarse["lower_bound"] <= raw["total"] + 1e-6
    assert coarse["certified"] == (coarse["gap"] <= coarse["tol"] * (1 + 1e-9) + 1e-9)
    # a search stopped by its time limit is never certified
    assert not solve_exact(cerf_campaign, time_limit=0.0)["certified"]


def _enumerate(c, n_grid):
    """Best plan by exhaustive enumeration of every ordered subset (path), each time split from a
    full grid of the durations (n_grid values per leg, cheaper sense per leg, departure dates from
    the partial sums) refined by SLSQP from the grid optimum."""
    m = LegModel(c)
    B = c.transfer_time_budget
    L = c.n_legs
    off = leg_offsets(m, L)
    Tg = np.linspace(B / n_grid, B, n_grid)
    extra = c.dv_deorb * c.n_select
    best = (np.inf, None)
    for p in itertools.permutations(range(c.n_candidates), L + 1):
        tot = np.zeros(())
        elapsed = np.zeros(())
        for k in range(L):
            shape = (1,) * k + (n_grid,)
            Tk = Tg.reshape(shape)
            tot = tot[..., None] + m.cost(p[k], p[k + 1], off[k] + elapsed[..., None], Tk)[0]
            elapsed = elapsed[..., None] + Tk
        tot = np.where(elapsed <= B * (1 + 1e-12), tot, np.inf)
        q = np.unravel_index(np.argmin(tot), tot.shape)
        if not np.isfinite(tot[q]):
            continue
        T0 = Tg[np.array(q)]
        assert evaluate(m, p, T0)["total"] == pytest.approx(float(tot[q]), abs=1e-9)
        v = min(float(tot[q]), optimize_split(m, p, B, T0)["total"])
        if v + extra < best[0]:
            best = (v + extra, p)
    return best


@pytest.mark.slow
@pytest.mark.parametrize("case", ["table4", "synthetic", "table4_3legs"])
def test_certified_optimum_against_brute_force(case, table4):
    """Small instances: the certified optimum is not above the enumerated best by more than the
    certificate's gap, and the proven lower bound is below the enumerated best."""
    n_grid = 240
    if case == "table4":
        c = campaign([table4[k] for k in (0, 2, 4, 6, 8, 10)], n_select=3, duration_days=150.0)
    elif case == "table4_3legs":  # 4 of 5, 120 paths, 40^3 duration grid each
        c = campaign([table4[k] for k in (1, 4, 6, 7, 9)], n_select=4, duration_days=240.0)
        n_grid = 40
    else:  # spread RAAN rates (0.1 deg/day): the date-aware bounds are switched on
        rng = np.random.default_rng(5)
        deb = [Debris(id=f"s{k}", a=float(a), ecc=0.0, inc=float(np.radians(i)), raan=float(np.radians(o)))
               for k, (a, i, o) in enumerate(zip(rng.uniform(6.9e6, 7.3e6, 6), rng.uniform(97.0, 99.5, 6),
                                                 rng.uniform(0.0, 25.0, 6), strict=True))]
        c = campaign(deb, n_select=3, duration_days=200.0, t_deorb=3.0 * DAY, dv_deorb=50.0)
    r = plan(c, method="exact")
    assert r.success
    best, p = _enumerate(c, n_grid)
    assert np.isfinite(best)
    assert r.certified_optimal
    assert r.lower_bound_mps <= best + 1e-6
    assert r.total_dv_mps <= best + r.gap_mps + 1e-6
    assert r.gap_mps <= max(0.5, 0.005 * r.total_dv_mps)
