"""GTO -> GEO minimum time (Caillau, Gergaud and Noailles 2003; control-toolbox data), MEE.

Published: tf = 14.80036 h at 60 N; thrust continuation to 0.7 N: tf = 1214.59 h.
"""

import pytest

from lawden.lowthrust.problem import gto_geo
from lawden.lowthrust.solve import solve_time


@pytest.mark.slow
def test_minimum_time_60N():
    r = solve_time(gto_geo(60.0), "mee")
    assert r.success, r.message
    assert abs(r.final_time_s / 3600.0 - 14.80036) < 1e-4
    # full thrust all along: m(tf) = m0 - T tf / c
    pb = gto_geo(60.0)
    assert abs(r.final_mass_kg - (pb.m0 - pb.T_max * r.final_time_s / pb.v_e)) < 1e-6


@pytest.mark.reference
def test_thrust_ladder_to_0_7N():
    r = solve_time(gto_geo(0.7), "mee", T_start=60.0)
    assert r.success, r.message
    assert abs(r.final_time_s / 3600.0 - 1214.59) < 0.01
