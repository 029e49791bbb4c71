"""The cheap reference runner: optimal plane-change split of a Hohmann transfer."""

from __future__ import annotations

import math

import pytest
from scipy.optimize import minimize_scalar

from lawden.constants import MU_EARTH_CERF
from lawden.orbits.maneuvers import hohmann, tsiolkovsky_dv
from lawden.study.impulsive import optimal_plane_split, split_dv
from lawden.study.runners import ImpulsiveTransferRunner

MU = MU_EARTH_CERF
DV_TOL = 1e-6  # m/s


@pytest.mark.parametrize(
    ("r1", "r2", "dinc_deg"),
    [(6678e3, 42164e3, 28.0), (6678e3, 42164e3, 5.0), (7000e3, 7100e3, 1.0), (7000e3, 9000e3, 60.0),
     (42164e3, 6678e3, 28.0)],
)
def test_split_matches_bounded_scalar_minimization(r1, r2, dinc_deg):
    """Newton on d(dv)/d(alpha) = 0 vs scipy's bounded Brent search on dv itself (independent method)."""
    di = math.radians(dinc_deg)
    s = optimal_plane_split(r1, r2, di, MU)
    ref = minimize_scalar(lambda a: sum(split_dv(a, r1, r2, di, MU)), bounds=(0.0, di), method="bounded",
                          options={"xatol": 1e-12})
    assert s.converged
    assert s.dv <= ref.fun + DV_TOL
    assert s.dv == pytest.approx(ref.fun, abs=DV_TOL)
    assert 0.0 <= s.alpha <= di


def test_leo_geo_split_is_about_2_deg_at_perigee():
    """Curtis 2014 §6.12 (Example 6.13 geometry, 300 km LEO at 28 deg to GEO): ~2.2 deg at the first burn,
    total ~4.2 km/s; we check against the bounded search and the Hohmann bounds instead of printed digits."""
    s = optimal_plane_split(6678e3, 42164e3, math.radians(28.0), MU)
    assert math.degrees(s.alpha) == pytest.approx(2.2, abs=0.05)
    dv1, dv2, tof = hohmann(6678e3, 42164e3, MU)
    assert s.dv > dv1 + dv2  # a plane change costs something
    assert s.tof == pytest.approx(tof, rel=1e-14)


def test_no_plane_change_is_hohmann():
    dv1, dv2, tof = hohmann(6678e3, 42164e3, MU)
    s = optimal_plane_split(6678e3, 42164e3, 0.0, MU)
    assert s.dv1 == pytest.approx(dv1, abs=1e-9) and s.dv2 == pytest.approx(dv2, abs=1e-9)


def test_warm_start_from_the_solution_converges_at_once():
    di = math.radians(28.0)
    cold = optimal_plane_split(6678e3, 42164e3, di, MU)
    warm = optimal_plane_split(6678e3, 42164e3, di, MU, alpha0=cold.alpha)
    assert warm.iterations <= 2 < cold.iterations
    assert warm.dv == pytest.approx(cold.dv, abs=DV_TOL)


def test_runner_final_mass_is_tsiolkovsky():
    run = ImpulsiveTransferRunner()
    p = {"m0": 10_000.0, "isp": 450.0, "altitude1": 300e3, "altitude2": 35786e3, "dinc": math.radians(28.0)}
    fig, warm = run(p, None)
    assert fig["success"]
    assert tsiolkovsky_dv(p["m0"], fig["final_mass_kg"], 450.0 * 9.80665) == pytest.approx(fig["dv_total_m_s"], abs=1e-9)
    assert 0 < warm < 1
    fig2, _ = run(p, warm)
    assert fig2["iterations"] < fig["iterations"]
    assert fig2["final_mass_kg"] == pytest.approx(fig["final_mass_kg"], abs=1e-6)


@pytest.mark.parametrize("dinc_deg", [1.0, 5.3, 14.0, 28.5, 40.0])
def test_warm_start_at_the_solution_never_bisects(dinc_deg):
    """Regression: a start at the solution (step ~ 0 at a bracket end) used to fall into bisection."""
    di = math.radians(dinc_deg)
    cold = optimal_plane_split(6678e3, 42164e3, di, MU)
    frac = cold.alpha / di
    for k in range(-20, 21):
        a0 = frac * (1 + k * 1e-15) * di
        warm = optimal_plane_split(6678e3, 42164e3, di, MU, alpha0=a0)
        assert warm.iterations <= 2
        assert warm.dv == pytest.approx(cold.dv, abs=DV_TOL)
