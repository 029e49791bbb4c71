"""The upper-stage runner builds the application's own problem from a study case."""

from __future__ import annotations

import math

import pytest

from lawden.ascent.problem import UpperStageProblem
from lawden.errors import InvalidInputError
from lawden.study.runners import CaseRunner, ImpulsiveTransferRunner, UpperStageRunner, runner_for

SSO = {"m0": 40_000.0, "thrust": 180e3, "isp": 450.0, "ignition_altitude": 200e3, "ignition_speed": 5500.0,
       "ignition_gamma": math.radians(2.0), "target_altitude": 800e3}


def test_upper_stage_case_is_cerf_case_1():
    p = UpperStageRunner().problem(SSO)
    ref = UpperStageProblem.cerf2012_sso()
    assert p.vehicle == ref.vehicle and p.target == ref.target
    assert p.ignition.r == ref.ignition.r and p.ignition.v == ref.ignition.v
    assert p.ignition.gamma == pytest.approx(ref.ignition.gamma, rel=1e-15)
    assert p.final_time == "optimal"
    q = UpperStageRunner().problem({**SSO, "final_time": 900.0, "target_apogee_altitude": 1200e3})
    assert q.final_time == 900.0 and q.target.apogee_radius == pytest.approx(q.r_earth + 1200e3)


def test_runner_inputs_are_checked_by_name():
    with pytest.raises(InvalidInputError) as err:
        UpperStageRunner().problem({k: v for k, v in SSO.items() if k != "thrust"})
    assert err.value.name == "thrust"
    with pytest.raises(InvalidInputError) as err:
        ImpulsiveTransferRunner()({"m0": 1.0, "isp": 300.0, "altitude1": 1.0, "altitude2": 2.0, "dinc": 0.0,
                                   "mass": 3.0}, None)
    assert err.value.name == "mass"
    with pytest.raises(InvalidInputError):
        runner_for("lowthrust")


def test_runners_follow_the_protocol_and_pickle():
    import pickle

    for r in (ImpulsiveTransferRunner(), UpperStageRunner(route="impulsive")):
        assert isinstance(r, CaseRunner)
        assert pickle.loads(pickle.dumps(r)) == r


def test_chain_state_recognizes_equal_steps():
    from lawden.study.runners import ChainState

    a = {"thrust": 180e3, "isp": 450.0}
    st = ChainState("s0", tuple(sorted(a.items()))).then("s1", {"thrust": 180e3, "isp": 452.0})
    assert st.last == "s1" and st.prev == "s0"
    assert st.secant_applies({"thrust": 180e3, "isp": 454.0})
    assert not st.secant_applies({"thrust": 180e3, "isp": 455.0})  # another step
    assert not st.secant_applies({"thrust": 190e3, "isp": 452.0})  # a turn of the snake path
    assert not ChainState("s0", tuple(sorted(a.items()))).secant_applies({"thrust": 180e3, "isp": 452.0})
