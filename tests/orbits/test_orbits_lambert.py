"""Lambert's problem: textbook examples, re-propagation, branches and input checks."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from lawden.errors import InvalidInputError
from lawden.orbits.kepler import propagate
from lawden.orbits.lambert import lambert, lambert_all

KM = 1.0e3
MS_TOL = 1.0  # m/s: the tolerance on textbook velocities
MU_CURTIS = 398600.0e9  # Curtis (2014) Earth mu, km^3/s^2 -> m^3/s^2
MU_VALLADO = 398600.4418e9  # Vallado (2013) Earth mu


def test_curtis_example_5_2():
    """Curtis, Orbital Mechanics for Engineering Students, 3rd ed. (2014), Example 5.2.

    r1 = (5000, 10000, 2100) km, r2 = (-14600, 2500, 7000) km, dt = 1 h, prograde:
    v1 = (-5.9925, 1.9254, 3.2456) km/s, v2 = (-3.3125, -4.1966, -0.38529) km/s.
    """
    r1 = np.array([5000.0, 10000.0, 2100.0]) * KM
    r2 = np.array([-14600.0, 2500.0, 7000.0]) * KM
    v1, v2 = lambert(r1, r2, 3600.0, MU_CURTIS)
    np.testing.assert_allclose(v1, np.array([-5.9925, 1.9254, 3.2456]) * KM, rtol=0, atol=MS_TOL)
    np.testing.assert_allclose(v2, np.array([-3.3125, -4.1966, -0.38529]) * KM, rtol=0, atol=MS_TOL)


def test_vallado_example_7_5():
    """Vallado, Fundamentals of Astrodynamics and Applications, 4th ed. (2013), Example 7-5.

    r0 = (15945.34, 0, 0) km, r = (12214.83899, 10249.46731, 0) km, dt = 76 min, short way:
    v0 = (2.058913, 2.915965, 0) km/s, v = (-3.451565, 0.910315, 0) km/s.
    """
    r1 = np.array([15945.34, 0.0, 0.0]) * KM
    r2 = np.array([12214.83899, 10249.46731, 0.0]) * KM
    v1, v2 = lambert(r1, r2, 76.0 * 60.0, MU_VALLADO)
    np.testing.assert_allclose(v1, np.array([2.058913, 2.915965, 0.0]) * KM, rtol=0, atol=MS_TOL)
    np.testing.assert_allclose(v2, np.array([-3.451565, 0.910315, 0.0]) * KM, rtol=0, atol=MS_TOL)


@pytest.mark.parametrize("prograde", [True, False])
def test_every_branch_repropagates_to_r2(prograde):
    """Independent check: Kepler propagation of (r1, v1) over tof reaches r2 (to 1 mm) with v2."""
    mu = 3.986e14
    r1 = np.array([7000.0, 0.0, 0.0]) * KM
    r2 = np.array([0.0, 8000.0, 500.0]) * KM
    tof = 40000.0
    sols = lambert_all(r1, r2, tof, mu, 5, prograde=prograde)
    assert [s.revs for s in sols][:3] == [0, 1, 1]
    assert len(sols) >= 5
    for s in sols:
        r, v = propagate(r1, s.v1, tof, mu)
        assert np.linalg.norm(r - r2) < 1e-3, (s.revs, s.branch)
        assert np.linalg.norm(v - s.v2) < 1e-6
        hz = np.cross(r1, s.v1)[2]
        assert (hz > 0) == prograde
    # the two branches of one revolution count are distinct solutions; "low" has the larger
    # semi-major axis (as the lambert() docstring says)
    assert np.linalg.norm(sols[1].v1 - sols[2].v1) > 100.0

    def sma(v1):
        return 1.0 / (2.0 / np.linalg.norm(r1) - v1 @ v1 / mu)

    for lo, hi in zip(sols[1::2], sols[2::2], strict=True):
        assert lo.revs == hi.revs and (lo.branch, hi.branch) == ("low", "high")
        assert sma(lo.v1) > sma(hi.v1)


unit = (
    st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array).filter(lambda u: np.linalg.norm(u) > 0.1)
)


@settings(max_examples=100, deadline=None)
@given(
    unit,
    unit,
    st.floats(6.6e6, 4.0e7),
    st.floats(6.6e6, 4.0e7),
    st.floats(1.0e3, 1.0e5),
    st.booleans(),
)
def test_random_transfers_repropagate(u1, u2, n1, n2, tof, prograde):
    """Property: the Lambert arc, propagated by the universal-variable Kepler solver, ends at r2
    to 1e-9 relative (measured over 3000 random cases: 4.5e-12 for elliptic arcs)."""
    r1 = u1 / np.linalg.norm(u1) * n1
    r2 = u2 / np.linalg.norm(u2) * n2
    assume(np.linalg.norm(np.cross(r1, r2)) > 1e-3 * n1 * n2)
    mu = 3.986e14
    v1, v2 = lambert(r1, r2, tof, mu, prograde=prograde)
    r, v = propagate(r1, v1, tof, mu)
    assert np.linalg.norm(r - r2) <= 1e-9 * n2
    assert np.linalg.norm(v - v2) <= 1e-9 * np.linalg.norm(v2)


def test_lambert_branch_matches_lambert_all():
    mu = 3.986e14
    r1 = [7.0e6, 0.0, 0.0]
    r2 = [0.0, 8.0e6, 5.0e5]
    sols = lambert_all(r1, r2, 40000.0, mu, 2)
    v1, _ = lambert(r1, r2, 40000.0, mu, revs=2, branch="high")
    hit = [s for s in sols if s.revs == 2 and s.branch == "high"]
    assert hit and np.allclose(hit[0].v1, v1, atol=1e-9)


def test_infeasible_revolutions_named():
    with pytest.raises(InvalidInputError) as exc:
        lambert([7.0e6, 0, 0], [0, 7.0e6, 0], 3000.0, 3.986e14, revs=3)
    assert exc.value.name == "revs"
    # lambert_all stops at the largest feasible count instead of raising
    sols = lambert_all([7.0e6, 0, 0], [0, 7.0e6, 0], 3000.0, 3.986e14, 3)
    assert [s.revs for s in sols] == [0]


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"r1": [1.0, 2.0]}, "r1"),
        ({"r2": [np.nan, 0.0, 0.0]}, "r2"),
        ({"r2": [14.0e6, 0.0, 0.0]}, "r2"),  # collinear with r1
        ({"r2": [-14.0e6, 0.0, 0.0]}, "r2"),  # 180 deg transfer
        ({"tof": -1.0}, "tof"),
        ({"mu": 0.0}, "mu"),
        ({"revs": -1}, "revs"),
        ({"revs": 1.5}, "revs"),
        ({"branch": "middle"}, "branch"),
        ({"method": "gooding"}, "method"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, name):
    args = {"r1": [7.0e6, 0.0, 0.0], "r2": [0.0, 8.0e6, 0.0], "tof": 3600.0, "mu": 3.986e14}
    args.update(kwargs)
    with pytest.raises(InvalidInputError) as exc:
        lambert(**args)
    assert exc.value.name == name


def test_lambert_does_not_import_numba():
    """The default back-end is pure Python: importing lawden.orbits and solving (0 and 2
    revolutions, lambert_all) loads neither lamberthub nor numba (fresh interpreter)."""
    code = (
        "import sys\n"
        "import lawden.orbits as o\n"
        "o.lambert([7.0e6, 0, 0], [0, 8.0e6, 1.0e5], 40000.0, 3.986e14, revs=2, branch='high')\n"
        "o.lambert_all([7.0e6, 0, 0], [0, 8.0e6, 1.0e5], 40000.0, 3.986e14, 3)\n"
        "bad = [m for m in ('numba', 'lamberthub', 'llvmlite') if m in sys.modules]\n"
        "print(bad)\n"
        "raise SystemExit(1 if bad else 0)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
