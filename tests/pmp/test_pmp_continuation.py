r"""Continuation across a change of arc structure: a switch that appears at tf.

Problem (same 1-D primer double integrator as the closed-form test, ``a = 1``): from rest,
``x(T) = d`` fixed, final velocity free but penalized, maximize
``-c(T) - (k/2) (v(T) - V)^2``.  Transversality: ``lam_v(T) = -k (v(T) - V)``.

``lam_v`` is linear in time, ``S = |lam_v| - 1``.  For ``V`` near the coasting speed the
solution is burn-coast ("10"): ``tau1 = T - sqrt(T^2 - 2 d)`` (independent of V) and
``lam_v(T) = -k (tau1 - V)``.  When ``V`` decreases below ``V* = tau1 - 1/k``,
``lam_v(T) < -1`` and a braking burn appears at ``tf`` ("101").  With ``T = 3, d = 1, k = 2``:
``tau1 = 3 - sqrt 7 = 0.35424868893541``, ``V* = -0.14575131106459``.  The reference at
the target ``V = -0.6`` comes from the two algebraic conditions of the "101" structure
(distance and transversality, burn durations ``tau1``, ``tau3``) solved by scipy.optimize.fsolve,
independent of any ODE flow::

    T tau1 - tau1^2/2 - tau3^2/2 = d
    1 - 2 (T - tau1) / (T - tau1 - tau3) = -k (tau1 - tau3 - V)
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pmp_cases import di_model
from scipy.optimize import fsolve

from lawden.pmp import Flow, continuation, pc_continuation, solve_shooting
from lawden.results import Status

T, D, K = 3.0, 1.0, 2.0
TAU1 = T - math.sqrt(T**2 - 2 * D)
V_STAR = TAU1 - 1 / K
V0, V1 = 0.3, -0.6


def _reference_101(V):
    def eqs(w):
        t1, t3 = w
        return [T * t1 - t1**2 / 2 - t3**2 / 2 - D,
                1 - 2 * (T - t1) / (T - t1 - t3) + K * (t1 - t3 - V)]

    (t1, t3), info, ier, msg = fsolve(eqs, [0.4, 0.2], xtol=1e-12, full_output=True)
    assert max(abs(e) for e in eqs((t1, t3))) < 1e-14, msg
    return t1, T - t3


@pytest.fixture(scope="module")
def flow():
    return Flow(di_model(), tol=1e-14, stm=True)


def _F(flow, y, V):
    r = flow(0.0, [0.0, 0.0, 0.0, y[0], y[1], -1.0], T, [1.0])
    F = np.array([r.zf[0] - D, r.zf[4] + K * (r.zf[1] - V)])
    Jy = r.stm[np.ix_([0, 4], [3, 4])].copy()
    Jy[1] += K * r.stm[1, [3, 4]]
    return F, Jy, np.array([0.0, -K]), r


def test_discrete_continuation_crosses_switch_appearing_at_tf(flow):
    def solve(V, y):
        return solve_shooting(lambda yy: _F(flow, yy, V)[:2], y, jac=True, xtol=1e-14)

    def record(res, V):
        return {"structure": _F(flow, res.x, V)[3].structure}

    res = continuation(solve, [0.5, 1.2], V0, V1, step=0.2, record=record)
    print([(round(r["param"], 4), r["success"], r.get("structure")) for r in res.history])
    assert res.success and res.status == Status.CONVERGED, res.message
    assert res.param == V1
    structures = [row["structure"] for row in res.history if row["success"]]
    assert structures[0] == "10" and structures[-1] == "101"
    r = _F(flow, res.x, V1)[3]
    t1, t2 = _reference_101(V1)
    assert np.allclose(r.switch_times, [t1, t2], rtol=0, atol=1e-9)
    # the first arc is the structure-independent burn of the "10" family at V0
    r0 = _F(flow, solve(V0, [0.5, 1.2]).x, V0)[3]
    assert r0.structure == "10" and abs(r0.switch_times[0] - TAU1) < 1e-10


def test_pc_continuation_crosses_switch_appearing_at_tf(flow):
    seen = []

    def F(y, V):
        out = _F(flow, y, V)
        return out[:3]

    def record(y, V):
        s = _F(flow, y, V)[3].structure
        seen.append((V, s))
        return {"structure": s}

    res = pc_continuation(F, [0.5, 1.2], V0, V1, step=0.1, record=record)
    assert res.success, res.message
    assert res.param == V1
    assert any(s == "10" and V > V_STAR for V, s in seen)
    assert any(s == "101" and V < V_STAR for V, s in seen)
    r = _F(flow, res.x, V1)[3]
    t1, t2 = _reference_101(V1)
    assert np.allclose(r.switch_times, [t1, t2], rtol=0, atol=1e-9)


def test_continuation_stops_with_last_good_solution(flow):
    """Beyond the reachable set (d too far for T at full thrust) the solve fails; the driver
    halves to step_min and stops with a clear status and the last good solution."""

    def solve(d, y):
        def FJ(yy):
            r = flow(0.0, [0.0, 0.0, 0.0, yy[0], yy[1], -1.0], T, [1.0])
            return np.array([r.zf[0] - d, r.zf[1]]), r.stm[np.ix_([0, 1], [3, 4])]

        return solve_shooting(FJ, y, jac=True, maxfev=50)

    # rest-to-rest is feasible for d < T^2/4 = 2.25 only
    res = continuation(solve, [1.0, 1.5], 1.0, 3.0, step=0.5, step_min=1e-3)
    assert not res.success and res.status == Status.CONTINUATION_STOPPED
    assert 2.0 < res.param < 2.25
    assert res.solutions is not None and res.solutions.success
    assert any(not row["success"] for row in res.history)


def test_continuation_callback_stops(flow):
    def solve(V, y):
        return solve_shooting(lambda yy: _F(flow, yy, V)[:2], y, jac=True)

    res = continuation(solve, [0.5, 1.2], V0, V1, step=0.1, callback=lambda row: row["param"] < 0.1)
    assert res.status == Status.USER_STOP and not res.success
    assert res.param < 0.1


def test_secant_predictor_and_structure_column_from_shooting_function(flow):
    """ShootingFunction results carry the arc structure into the history without a record hook."""
    from lawden.pmp import Residual, ShootingFunction

    def solve(V, y):
        pieces = [Residual.z("x(T) = d", 0, D), Residual.z("v(T) = V", 1, V)]
        # rest to (d, V) with V >= 0 small: accelerate-coast-brake family
        sf = ShootingFunction(flow, 0.0, [0, 0, 0, 0, 0, -1.0], [3, 4], T, [1.0], pieces)
        return sf.solve(y, xtol=1e-14)

    res = continuation(solve, [0.9, 1.34], 0.0, 0.2, step=0.05, predictor="secant")
    assert res.success, res.message
    assert all(row["structure"] == "101" for row in res.history)
    # closed form at V: accelerate tau1, brake tau3 = tau1 - V, distance condition
    V = 0.2
    # T tau1 - tau1^2/2 - tau3^2/2 = d with tau3 = tau1 - V
    a, b, c = -1.0, T + V, -(V**2) / 2 - D
    tau1 = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    r = flow(0.0, [0, 0, 0, res.x[0], res.x[1], -1.0], T, [1.0])
    assert np.allclose(r.switch_times, [tau1, T - (tau1 - V)], rtol=0, atol=1e-9)


def test_failed_step_clipped_at_p1_halves_the_attempted_step():
    """After a failure at a step clipped to p1, the next attempt halves |p_next - p| (it used to
    halve the unclipped step and re-attempt p1 itself, each failed attempt showing twice).

    The toy ``solve`` converges (y = p, exactly) for p <= 0.9 and beyond only for steps <= 0.06
    from the last good value, so the sequence of attempts is known in closed form: 0.3, 0.9 accepted, 1.0 (step
    0.1) fails, 0.95 (0.05) accepted, then 1.0 (0.05) accepted.
    """
    from types import SimpleNamespace

    state = {"last": 0.0}

    def solve(p, y):
        ok = abs(p - state["last"]) <= 0.06 + 1e-12 or p <= 0.9 + 1e-12
        if ok:
            state["last"] = p
        return SimpleNamespace(success=ok, x=np.array([p]), residual_norm=0.0 if ok else 1.0, nfev=1,
                               message="ok" if ok else "too far")

    res = continuation(solve, [0.0], 0.0, 1.0, step=0.3, step_min=1e-3)
    assert res.success and res.param == 1.0
    params = [row["param"] for row in res.history]
    steps = [row["step"] for row in res.history]
    assert params == pytest.approx([0.0, 0.3, 0.9, 1.0, 0.95, 1.0], abs=1e-15)
    assert steps[3:5] == pytest.approx([0.1, 0.05], abs=1e-15)
    failed = [row["param"] for row in res.history if not row["success"]]
    assert len(failed) == len(set(failed)) == 1
