"""Transfer model (Cerf 2012 Part 2 §3): Table 2 rates and Table 7 legs from its drift orbits."""

import math

import numpy as np
import pytest

from lawden.constants import DAY, J2_CERF_PRINTED, J2_WGS84, MU_EARTH, R_EQ_EARTH
from lawden.debris.legs import LegModel
from lawden.debris.transfer import (
    drift_duration,
    drift_transfer_dv,
    hohmann_combined_dv,
    raan_gap,
    sma_for_rate,
)
from lawden.orbits.j2 import raan_rate
from lawden.orbits.maneuvers import hohmann

D = math.radians


@pytest.mark.parametrize(
    "a_km, inc_deg, rate_deg_day",
    [(7000, 98, 1.002), (7200, 98, 0.908), (7000, 99, 1.126), (7200, 99, 1.020)],
)
def test_table2_rates_wgs84(a_km, inc_deg, rate_deg_day):
    """Table 2 (printed to 1e-3 deg/day) is reproduced with the WGS-84 J2 to 1e-3 deg/day."""
    r = raan_rate(a_km * 1e3, 0.0, D(inc_deg), MU_EARTH, R_EQ_EARTH, J2_WGS84)
    assert math.degrees(r) * DAY == pytest.approx(rate_deg_day, abs=1.0e-3)


def test_table2_printed_j2_is_off():
    """With the printed J2 = 1.086e-3 the 7000 km / 98 deg entry is 1.0044, 2.4e-3 above Table 2."""
    r = math.degrees(raan_rate(7000e3, 0.0, D(98), MU_EARTH, R_EQ_EARTH, J2_CERF_PRINTED)) * DAY
    assert r - 1.002 == pytest.approx(2.44e-3, abs=1e-4)


# Table 7: (from, to, drift a [km], drift i [deg], RAAN change [deg], dv [m/s], T [days])
TABLE7 = [
    (5, 8, 7090.6, 98.7, 5.6, 107.9, 103.0),  # printed "+3.6": the gap is 5.6 deg (issue 6)
    (8, 2, 7042.6, 98.7, 8.0, 165.2, 100.8),
    (2, 6, 7028.2, 98.5, 5.8, 126.4, 92.8),
    (6, 10, 7247.7, 98.5, -3.1, 101.2, 69.4),
]


def test_table7_legs_from_published_drift_orbits(table4):
    """Each leg of Table 7 evaluated on its published drift orbit: dv to 1 m/s, T to 0.5 day.

    Printed J2 (1.086e-3); the legs start at the dates accumulated along the path.
    """
    byid = {d.id: d for d in table4}
    t = 0.0
    for i, j, a_d, inc_d, draan, dv_ref, T_ref in TABLE7:
        di, dj = byid[str(i)], byid[str(j)]
        ri = raan_rate(di.a, di.ecc, di.inc, MU_EARTH, R_EQ_EARTH, J2_CERF_PRINTED)
        rj = raan_rate(dj.a, dj.ecc, dj.inc, MU_EARTH, R_EQ_EARTH, J2_CERF_PRINTED)
        rd = raan_rate(a_d * 1e3, 0.0, D(inc_d), MU_EARTH, R_EQ_EARTH, J2_CERF_PRINTED)
        T = drift_duration(di.raan, dj.raan, ri, rj, rd, t)
        dv = drift_transfer_dv(di.a, di.inc, dj.a, dj.inc, a_d * 1e3, D(inc_d), MU_EARTH)
        g = raan_gap(di.raan, dj.raan, ri, rj, t, 1 if rd > rj else -1)
        assert dv == pytest.approx(dv_ref, abs=1.0)
        assert T / DAY == pytest.approx(T_ref, abs=0.5)
        assert math.degrees(g) == pytest.approx(draan, abs=0.06)
        t += T


def test_hohmann_combined_reduces_to_hohmann():
    dv1, dv2, _ = hohmann(7000e3, 7300e3, MU_EARTH)
    assert hohmann_combined_dv(7000e3, 7300e3, 1.0, 1.0, MU_EARTH) == pytest.approx(dv1 + dv2, abs=1e-9)


def test_apogee_plane_change_against_vectors():
    """The apogee burn with a plane change equals the norm of the velocity vector difference."""
    mu, r1, r2, di = MU_EARTH, 7000e3, 7200e3, D(0.7)
    at = 0.5 * (r1 + r2)
    va = math.sqrt(mu * (2 / r2 - 1 / at))
    vc = math.sqrt(mu / r2)
    v_before = np.array([va, 0.0, 0.0])
    v_after = vc * np.array([math.cos(di), math.sin(di), 0.0])
    vp = math.sqrt(mu * (2 / r1 - 1 / at))
    ref = abs(vp - math.sqrt(mu / r1)) + np.linalg.norm(v_after - v_before)
    assert hohmann_combined_dv(r1, r2, 0.0, di, mu) == pytest.approx(ref, abs=1e-9)


def test_sma_for_rate_inverts_eq5():
    a = np.array([6900e3, 7100e3, 7500e3])
    r = raan_rate(a, 0.0, D(98.5), MU_EARTH, R_EQ_EARTH, J2_CERF_PRINTED)
    assert np.allclose(sma_for_rate(r, D(98.5), MU_EARTH, R_EQ_EARTH, J2_CERF_PRINTED), a, atol=1e-3)
    assert np.isnan(sma_for_rate(-r[0], D(98.5), MU_EARTH, R_EQ_EARTH, J2_CERF_PRINTED))


def test_gap_sense_gives_positive_duration():
    g_f = raan_gap(D(350.0), D(10.0), 0.0, 0.0, 0.0, +1)
    g_b = raan_gap(D(350.0), D(10.0), 0.0, 0.0, 0.0, -1)
    assert math.degrees(g_f) == pytest.approx(20.0)
    assert math.degrees(g_b) == pytest.approx(-340.0)
    assert drift_duration(D(350.0), D(10.0), 0.0, 0.0, 1e-7, 0.0) > 0
    assert drift_duration(D(350.0), D(10.0), 0.0, 0.0, -1e-7, 0.0) > 0


def test_leg_cost_roundtrip(cerf_campaign):
    """LegModel.cost at a given duration returns a drift orbit whose eq.-6 duration is that duration."""
    m = LegModel(cerf_campaign)
    dv, a_d, inc_d, s = m.cost(4, 7, 0.0, 102.84 * DAY)
    rd = raan_rate(a_d, 0.0, inc_d, MU_EARTH, R_EQ_EARTH, J2_CERF_PRINTED)
    T = drift_duration(m.raan[4], m.raan[7], m.rate[4], m.rate[7], rd, 0.0)
    assert T / DAY == pytest.approx(102.84, abs=1e-6)
    assert a_d / 1e3 == pytest.approx(7090.6, abs=0.1)  # Table 7 drift orbit of 5 -> 8
    assert dv == pytest.approx(107.9, abs=1.0)


def test_lower_bound_is_valid(cerf_campaign):
    """The box lower bound never exceeds the cost sampled inside the box (2000 random boxes)."""
    m = LegModel(cerf_campaign)
    rng = np.random.default_rng(0)
    K = 2000
    i = rng.integers(0, 11, K)
    j = (i + rng.integers(1, 11, K)) % 11
    tl = rng.uniform(0, 300, K) * DAY
    th = tl + rng.uniform(0, 10, K) * DAY
    Tl = rng.uniform(1, 250, K) * DAY
    Th = Tl + rng.uniform(0, 10, K) * DAY
    lb = m.lower_bound(i, j, tl, th, Tl, Th)
    best = np.full(K, np.inf)
    for u in np.linspace(0, 1, 7):
        for w in np.linspace(0, 1, 7):
            best = np.minimum(best, m.cost(i, j, tl + u * (th - tl), Tl + w * (Th - Tl))[0])
    assert np.all(lb <= best + 1e-9)
    fin = np.isfinite(best)
    assert fin.sum() > 500
    assert np.median(best[fin] - lb[fin]) < 1.0  # and it is tight (m/s)


def test_elliptic_transfer_kernel():
    """Circle -> coaxial ellipse: reduces to the Hohmann kernel for a circular drift, and a drift
    ellipse with its apogee on the departure circle needs a single burn (vis-viva)."""
    from lawden.debris.elliptic import circle_to_ellipse_dv

    assert circle_to_ellipse_dv(7128.5e3, 1.70, 7020e3, 7020e3, 1.72, MU_EARTH) == pytest.approx(
        hohmann_combined_dv(7128.5e3, 7020e3, 1.70, 1.72, MU_EARTH), abs=1e-9)
    r1, r_p = 7128.5e3, 6912e3
    one_burn = math.sqrt(MU_EARTH / r1) - math.sqrt(MU_EARTH * (2 / r1 - 2 / (r1 + r_p)))
    assert circle_to_ellipse_dv(r1, 1.7, r_p, r1, 1.7, MU_EARTH) == pytest.approx(one_burn, abs=1e-9)
