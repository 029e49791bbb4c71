"""Remark 5 of Cerf 2012 Part 2 (free drift eccentricity in the pre-optimization), reviewed.

Independent check of `lawden.debris.elliptic` (docs/design/debris.md, "Remark 5"): the J2 rate
of an eccentric drift, the apsidal burns, and the finding that the eccentric optimum is cheaper
than the circular one only because the whole plane change rides on one burn (eq. 7 convention):
with the plane change split between the two burns of each transfer the gain is < 1 m/s.
"""

import math

import numpy as np
import pytest

from lawden.constants import DAY, MU_EARTH, R_EQ_EARTH
from lawden.debris import LegModel
from lawden.debris.elliptic import circle_to_ellipse_dv, elliptic_pair_grid
from lawden.debris.transfer import hohmann_combined_dv
from lawden.orbits.j2 import raan_rate
from lawden.orbits.maneuvers import combined_burn_dv


def test_eccentric_raan_rate():
    """Secular rate -3/2 J2 n (R/p)^2 cos i with p = a (1 - e^2) (Cerf 2012 eq. 5 for e > 0)."""
    a, e, i, j2 = 7065e3, 0.0094, math.radians(98.9), 1.086e-3
    n = math.sqrt(MU_EARTH / a**3)
    ref = -1.5 * j2 * n * (R_EQ_EARTH / (a * (1 - e * e))) ** 2 * math.cos(i)
    assert raan_rate(a, e, i, MU_EARTH, R_EQ_EARTH, j2) == pytest.approx(ref, rel=1e-12)
    # an e = 0.0094 drift is only 1.8e-4 faster than the circular one of the same a
    assert raan_rate(a, e, i, MU_EARTH, R_EQ_EARTH, j2) / raan_rate(a, 0.0, i, MU_EARTH, R_EQ_EARTH, j2) == (
        pytest.approx(1.0 + 2 * e * e, abs=1e-7))


def test_plane_split_options():
    """The optimal split is never dearer than the eq. 7 convention, equal without plane change,
    and a circular drift with the split equals the best split of a Hohmann transfer."""
    r1, r_d, i1, i_d = 7128.5e3, 7058e3, math.radians(98.4), math.radians(98.87)
    larger = circle_to_ellipse_dv(r1, i1, r_d, r_d, i_d, MU_EARTH)
    opt = circle_to_ellipse_dv(r1, i1, r_d, r_d, i_d, MU_EARTH, plane_split="optimal")
    assert larger == pytest.approx(hohmann_combined_dv(r1, r_d, i1, i_d, MU_EARTH), abs=1e-9)
    assert opt < larger - 1.0
    v_c1, v_cd = math.sqrt(MU_EARTH / r1), math.sqrt(MU_EARTH / r_d)
    at = 0.5 * (r1 + r_d)
    v1, v2 = math.sqrt(MU_EARTH * (2 / r1 - 1 / at)), math.sqrt(MU_EARTH * (2 / r_d - 1 / at))
    f = np.linspace(0, 1, 100001)
    ref = np.min(combined_burn_dv(v_c1, v1, f * (i_d - i1)) + combined_burn_dv(v2, v_cd, (1 - f) * (i_d - i1)))
    assert opt == pytest.approx(ref, abs=2e-3)
    assert circle_to_ellipse_dv(r1, i1, 7000e3, 7100e3, i1, MU_EARTH, plane_split="optimal") == pytest.approx(
        circle_to_ellipse_dv(r1, i1, 7000e3, 7100e3, i1, MU_EARTH), abs=1e-9)


@pytest.mark.slow
def test_remark5_pair_5_8(cerf_campaign):
    """5 -> 8, T <= 61 d from the mission start, free inclination (grid, 1 km / 0.01 deg):
    eq. 7 convention: eccentric 149.98 m/s (e = 0.0092, apogee on debris 5's orbit) vs circular
    163.07 m/s; plane change split: eccentric 148.57 vs circular 148.97 m/s (gain 0.4 m/s)."""
    m = LegModel(cerf_campaign)
    ids = list(cerf_campaign.ids)
    i, j = ids.index("5"), ids.index("8")
    res = {(ps, circ): elliptic_pair_grid(m, i, j, 61 * DAY, circular=circ, plane_split=ps)
           for ps in ("larger", "optimal") for circ in (True, False)}
    circ_l, ell_l = res["larger", True], res["larger", False]
    circ_o, ell_o = res["optimal", True], res["optimal", False]
    for r in res.values():
        assert r["T"] <= 61 * DAY * (1 + 1e-12)
    assert circ_l["dv"] == pytest.approx(163.1, abs=0.5)
    assert ell_l["dv"] == pytest.approx(150.0, abs=0.5)
    assert 0.007 < ell_l["ecc"] < 0.012
    assert ell_l["r_a"] == pytest.approx(m.a[i], abs=2e3)  # the thesis' 3-burn scenario (§3.8.1)
    assert circ_o["dv"] == pytest.approx(149.0, abs=0.5)
    assert 0.0 <= circ_o["dv"] - ell_o["dv"] < 1.0
    # the split circular drift is cheaper than the eq. 7 eccentric one
    assert circ_o["dv"] < ell_l["dv"]
