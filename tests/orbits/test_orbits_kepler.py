"""Universal-variable Kepler propagation: textbook example, periodicity, independent integrator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from lawden.errors import InvalidInputError
from lawden.orbits.kepler import propagate, stumpff_c, stumpff_s

MU = 3.986e14
KM = 1.0e3


def test_curtis_example_3_7():
    """Curtis, Orbital Mechanics for Engineering Students, 3rd ed. (2014), Example 3.7.

    r0 = (7000, -12124, 0) km, v0 = (2.6679, 4.6210, 0) km/s, mu = 398600 km^3/s^2, 60 min:
    printed r = (-3297.8, 7413.4, 0) km, v = (-8.2977, -0.96309, 0) km/s.

    Position to the printed 0.1 km and vx to 0.1 m/s.  vy is checked to 1.5 m/s only:
    the book evaluates v with its rounded Lagrange coefficients fdot = -0.00055298 1/s and
    gdot = -1.6593, which give -0.96309; the unrounded coefficients give -0.96404 km/s
    (checked below from the book's own rounded coefficients).
    """
    r0 = np.array([7000.0, -12124.0, 0.0]) * KM
    v0 = np.array([2.6679, 4.6210, 0.0]) * KM
    r, v = propagate(r0, v0, 3600.0, 398600.0e9)
    np.testing.assert_allclose(r, np.array([-3297.8, 7413.4, 0.0]) * KM, rtol=0, atol=0.1 * KM)
    assert abs(v[0] - (-8297.7)) < 0.1
    assert abs(v[1] - (-963.09)) < 1.5
    vy_book_rounded = -0.00055298 * r0[1] + (-1.6593) * v0[1]
    assert abs(vy_book_rounded - (-963.09)) < 0.5


def _ode(t, y, mu):
    r = y[:3]
    return np.concatenate([y[3:], -mu * r / np.linalg.norm(r) ** 3])


@pytest.mark.parametrize(
    "v0",
    [
        [100.0, 7500.0, 1000.0],  # elliptic, e ~ 0.1
        [0.0, 11500.0, 500.0],  # hyperbolic
        [0.0, 10568.0, 0.0],  # highly eccentric ellipse (v_esc = 10613 m/s here)
    ],
)
def test_matches_numerical_integration(v0):
    """Independent method: DOP853 at rtol 1e-12 agrees to 1 m after 3 h."""
    r0 = np.array([7000.0, 1000.0, -300.0]) * KM
    v0 = np.array(v0)
    dt = 3 * 3600.0
    r, v = propagate(r0, v0, dt, MU)
    sol = solve_ivp(
        _ode, (0, dt), np.concatenate([r0, v0]), args=(MU,), method="DOP853", rtol=1e-12, atol=1e-6
    )
    assert np.linalg.norm(r - sol.y[:3, -1]) < 1.0
    assert np.linalg.norm(v - sol.y[3:, -1]) < 1e-3


@pytest.mark.parametrize("ecc_like", [0.0, 0.3, 0.8])
def test_one_period_in_steps_returns_to_start(ecc_like):
    """One period, taken in 7 unequal steps (no modulo shortcut), returns to the start to 1 mm."""
    r0 = np.array([6878.0, 0.0, 0.0]) * KM
    vc = math.sqrt(MU / r0[0])
    v0 = np.array([0.0, vc * math.sqrt(1 + ecc_like), 200.0])
    a = 1.0 / (2.0 / np.linalg.norm(r0) - v0 @ v0 / MU)
    period = 2 * math.pi * math.sqrt(a**3 / MU)
    steps = np.array([0.05, 0.2, 0.11, 0.3, 0.09, 0.15, 0.0])
    steps[-1] = 1.0 - steps[:-1].sum()
    r, v = r0, v0
    for s in steps:
        r, v = propagate(r, v, s * period, MU)
    assert np.linalg.norm(r - r0) < 1e-3
    assert np.linalg.norm(v - v0) < 1e-6


def test_backward_is_inverse_hyperbolic():
    r0 = np.array([7000.0, 1000.0, -300.0]) * KM
    v0 = np.array([0.0, 11500.0, 500.0])
    r, v = propagate(r0, v0, 5.0e4, MU)
    rb, vb = propagate(r, v, -5.0e4, MU)
    assert np.linalg.norm(rb - r0) < 1e-3 and np.linalg.norm(vb - v0) < 1e-6
    energy = lambda r, v: v @ v / 2 - MU / np.linalg.norm(r)  # noqa: E731
    assert abs(energy(r, v) - energy(r0, v0)) < 1e-6 * abs(energy(r0, v0))


@pytest.mark.parametrize("z", [-30.0, -0.5, -0.1, -1e-3, 0.0, 1e-9, 0.05, 0.1, 2.0, 30.0])
def test_stumpff_against_long_series(z):
    """Closed forms and short series agree with the defining series to 1e-13 relative.

    C(z) = sum_k (-z)^k / (2k+2)!,  S(z) = sum_k (-z)^k / (2k+3)!  (Curtis 2014, §3.7).
    """
    c_ref = sum((-z) ** k / math.factorial(2 * k + 2) for k in range(60))
    s_ref = sum((-z) ** k / math.factorial(2 * k + 3) for k in range(60))
    assert stumpff_c(z) == pytest.approx(c_ref, rel=1e-13)
    assert stumpff_s(z) == pytest.approx(s_ref, rel=1e-13)


def test_bad_input():
    with pytest.raises(InvalidInputError) as exc:
        propagate([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 10.0, MU)
    assert exc.value.name == "r0"
    with pytest.raises(InvalidInputError) as exc:
        propagate([7e6, 0, 0], [1.0, 0.0], 10.0, MU)
    assert exc.value.name == "v0"
    with pytest.raises(InvalidInputError) as exc:
        propagate([7e6, 0, 0], [0, 7.5e3, 0], float("nan"), MU)
    assert exc.value.name == "dt"
