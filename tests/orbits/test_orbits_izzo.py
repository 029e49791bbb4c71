"""Pure-Python Izzo (2015) Lambert kernel: the paper's identities, the iteration, re-propagation
and the cross-check against lamberthub's numba implementation."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from lawden.errors import InvalidInputError
from lawden.orbits import izzo
from lawden.orbits.kepler import propagate
from lawden.orbits.lambert import lambert, lambert_all

MU = 3.986e14
LAMS = [-0.999, -0.9, -0.5, -0.1, 0.0, 0.1, 0.5, 0.9, 0.999]


def _t00(lam):
    return math.acos(lam) + lam * math.sqrt(1.0 - lam * lam)  # Izzo 2015, eq. 19


# ------------------------------------------------------------------------------------------
# Time-of-flight equation (non-dimensional)
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("lam", LAMS)
def test_tof_at_minimum_energy_and_parabola(lam):
    """T(0) = T00 + M pi (eq. 19) and T(1) = T1 = 2/3 (1 - lam^3) (eq. 21, Battin's series)."""
    for m in range(4):
        assert izzo.tof_equation(0.0, lam, m) == pytest.approx(_t00(lam) + m * math.pi, rel=1e-14)
    assert izzo.tof_equation(1.0, lam, 0) == pytest.approx(2.0 / 3.0 * (1.0 - lam**3), rel=1e-14)


@pytest.mark.parametrize("lam", LAMS)
def test_battin_series_and_lancaster_are_the_same_function(lam, monkeypatch):
    """Eq. 20 (Battin's series, used for |x - 1| < BATTIN_DIST) and eq. 18 (Lancaster, used
    outside) agree around the switch, so T(x) has no jump there."""
    xs = [1.0 + d for d in (-0.3, -izzo.BATTIN_DIST, -0.1, 0.1, izzo.BATTIN_DIST, 0.3)]
    monkeypatch.setattr(izzo, "BATTIN_DIST", 0.0)
    lancaster = [izzo.tof_equation(x, lam, 0) for x in xs]
    monkeypatch.setattr(izzo, "BATTIN_DIST", 0.5)
    battin = [izzo.tof_equation(x, lam, 0) for x in xs]
    # measured 5.4e-13 at lam = 0.999, where T ~ 2e-3 and eta = y - lam x cancels
    np.testing.assert_allclose(battin, lancaster, rtol=1e-12, atol=0)


def test_hypergeometric_series_against_exact_rational_sum():
    """2F1(3, 1; 5/2; z) of eq. 20 (Horner on 4 + ln(2^-56)/ln|z| coefficients) against its
    first 90 terms summed exactly in rational arithmetic (the tail is below 1e-27 for
    |z| <= 0.45): within 4 ulp over the range met in the Battin zone (measured 1.5e-16)."""
    for z in np.linspace(-0.45, 0.45, 13):
        z = float(z)
        zf, c, total, zn = Fraction(z), Fraction(1), Fraction(1), Fraction(1)
        for k in range(90):
            c = c * (3 + k) / (Fraction(5, 2) + k)
            zn *= zf
            total += c * zn
        assert abs(Fraction(izzo._hyp2f1b(z)) - total) / total < 4 * 2.0**-52


def _tof_eq18_longdouble(x, lam):
    """Eq. 18 with eq. 17 in 80-bit extended precision (reference for the double kernel)."""
    x, lam = np.longdouble(x), np.longdouble(lam)
    y = np.sqrt(1 - lam * lam * (1 - x * x))
    om = 1 - x * x
    if om > 0:
        sq = np.sqrt(om)
        psi = np.arctan2((y - x * lam) * sq, x * y + lam * om)
    else:
        sq = np.sqrt(-om)
        psi = np.arcsinh((y - x * lam) * sq)
    return float((psi / sq - x + lam * y) / om)


@pytest.mark.skipif(
    np.finfo(np.longdouble).eps > 1e-18, reason="needs x87 extended precision for the reference"
)
def test_tof_accuracy_near_the_parabola_against_extended_precision():
    """Near x = 1 the kernel (Battin's series) keeps ~1e-13 relative accuracy where eq. 18 in
    double precision loses digits (3e-11 at |x - 1| = 1e-3); the extended-precision reference
    itself is good to 1e-19 / |x - 1|^1.5, i.e. 3e-15 at the closest point used."""
    worst = 0.0
    for lam in np.linspace(-0.999, 0.999, 41):
        for d in (1e-3, 1e-2, 0.05, 0.1, 0.19, 0.21, 0.3, 0.5):
            for x in (1.0 - d, 1.0 + d):
                ref = _tof_eq18_longdouble(x, lam)
                worst = max(worst, abs(izzo.tof_equation(x, float(lam), 0) - ref) / ref)
    assert worst < 3e-13  # measured 1.4e-13 (lam -> 1: eta = y - lam x cancels)


@pytest.mark.parametrize("lam", [-0.9, -0.3, 0.2, 0.8])
@pytest.mark.parametrize(
    ("x", "revs"), [(-0.6, 0), (0.4, 0), (0.7, 0), (1.5, 0), (4.0, 0), (-0.5, 1), (0.3, 2)]
)
def test_derivatives_eq22_match_finite_differences(lam, x, revs):
    def T(u):
        return izzo.tof_equation(u, lam, revs)

    y = math.sqrt(1.0 - lam * lam * (1.0 - x * x))
    d1, d2, d3 = izzo.tof_derivatives(x, y, T(x), lam)
    h = 1e-3
    fd1 = (T(x - 2 * h) - 8 * T(x - h) + 8 * T(x + h) - T(x + 2 * h)) / (12 * h)
    fd2 = (-T(x - 2 * h) + 16 * T(x - h) - 30 * T(x) + 16 * T(x + h) - T(x + 2 * h)) / (12 * h * h)
    fd3 = (T(x + 2 * h) - 2 * T(x + h) + 2 * T(x - h) - T(x - 2 * h)) / (2 * h**3)
    assert d1 == pytest.approx(fd1, rel=1e-7)
    assert d2 == pytest.approx(fd2, rel=1e-6)
    assert d3 == pytest.approx(fd3, rel=1e-4)


# ------------------------------------------------------------------------------------------
# Iteration, T_min, revolution count
# ------------------------------------------------------------------------------------------


def test_householder_single_revolution_few_iterations():
    """Over 2000 random (lam, T) with T from 1e-3 to 300: T(x) = T to 1e-12 and at most 8 T(x)
    evaluations (measured over 50 000 cases: 3 in 94 %, 8 at most)."""
    rng = np.random.default_rng(11)
    counts = []
    for _ in range(2000):
        lam = rng.uniform(-0.999999, 0.999999)
        T = 10 ** rng.uniform(-3.0, 2.5)
        x, y, it = izzo.find_x(lam, T, 0)
        assert izzo.tof_equation(x, lam, 0) == pytest.approx(T, rel=1e-12)
        assert y == pytest.approx(math.sqrt(1 - lam * lam * (1 - x * x)), rel=1e-15)
        counts.append(it)
    assert max(counts) <= 8
    assert np.median(counts) <= 3


def test_multi_revolution_branches_and_t_min():
    """Both roots of random feasible M-revolution transfers: T(x) = T to 1e-12, the "low" root
    (low_path=True) right of x_min where T increases, the other left of it; low has the larger
    |x|, i.e. the larger semi-major axis a = a_m / (1 - x^2); at most 6 evaluations (measured 6
    over 19 000 pairs)."""
    rng = np.random.default_rng(12)
    n = 0
    while n < 300:
        lam = rng.uniform(-0.999999, 0.999999)
        m = int(rng.integers(1, 6))
        T = rng.uniform(m * math.pi, 2 * (m + 3) * math.pi)
        if izzo.max_revs_nondim(lam, T) < m:
            continue
        x_m, T_m = izzo.t_min(lam, m)
        xr, _, it_r = izzo.find_x(lam, T, m, True)
        xl, _, it_l = izzo.find_x(lam, T, m, False)
        for x in (xr, xl):
            assert izzo.tof_equation(x, lam, m) == pytest.approx(T, rel=1e-12)
        assert -1.0 < xl < x_m < xr < 1.0
        assert abs(xr) > abs(xl)
        assert max(it_r, it_l) <= 6
        n += 1


@pytest.mark.parametrize("lam", LAMS)
@pytest.mark.parametrize("m", [1, 2, 5])
def test_t_min_is_the_minimum(lam, m):
    x_m, T_m = izzo.t_min(lam, m)
    y = math.sqrt(1 - lam * lam * (1 - x_m * x_m))
    d1, d2, _ = izzo.tof_derivatives(x_m, y, T_m, lam)
    assert abs(d1) < 1e-9 * d2
    for dx in (-1e-3, 1e-3, -0.1, 0.1):
        assert izzo.tof_equation(x_m + dx, lam, m) > T_m
    # T_min lies between M pi (asymptote of the M-revolution curve) and T(x = 0)
    assert m * math.pi < T_m <= _t00(lam) + m * math.pi


def test_max_revs_matches_t_min():
    """M_max is feasible (T >= T_min(M_max)) and M_max + 1 is not (T < T_min(M_max + 1)).
    T is drawn so that about half the cases fall below T00 + floor(T/pi) pi (T_min decides)."""
    rng = np.random.default_rng(13)
    for _ in range(300):
        lam = rng.uniform(-0.999, 0.999)
        T = rng.uniform(0.1, 30.0)
        m = izzo.max_revs_nondim(lam, T)
        if m > 0:
            assert T >= izzo.t_min(lam, m)[1]
        assert T < izzo.t_min(lam, m + 1)[1]
        # the shortcut used by izzo2015 gives the same answer for every count
        assert [izzo.feasible(lam, T, k) for k in range(m + 3)] == [k <= m for k in range(m + 3)]


@pytest.mark.parametrize("rel", [1e-9, 1e-6, 1e-3])
@pytest.mark.parametrize("lam", [-0.9983539586378396, -0.5, 0.0, 0.7])
@pytest.mark.parametrize("m", [1, 3])
def test_both_branches_just_above_t_min(lam, m, rel):
    """T close to T_min: the two roots nearly merge, Householder's steps from eq. 31 can cross
    x_min (found for lam = -0.99835, M = 3, T = T_min (1 + 2.6e-6): the high branch ran off to
    x -> 1 before the bracket was bounded by x_min)."""
    x_m, T_m = izzo.t_min(lam, m)
    T = T_m * (1.0 + rel)
    xr, _, _ = izzo.find_x(lam, T, m, True)
    xl, _, _ = izzo.find_x(lam, T, m, False)
    assert xl < x_m < xr
    for x in (xr, xl):
        assert izzo.tof_equation(x, lam, m) == pytest.approx(T, rel=1e-12)


def test_short_chord_long_single_revolution():
    """lam -> 1 and T >> T00: eq. 30 starts near x = -1 and the raw Householder step goes the
    wrong way, out of the domain; the bracketed iteration still converges."""
    lam, T = 0.9999057548599223, 82.79939405462785
    x, _, it = izzo.find_x(lam, T, 0)
    assert izzo.tof_equation(x, lam, 0) == pytest.approx(T, rel=1e-12)
    assert -1.0 < x < 0.0 and it <= 8


@pytest.mark.parametrize("lam", LAMS)
def test_exact_parabola_and_minimum_energy(lam):
    """T = T1 gives the parabola x = 1 (the iteration steps off x = 1, where eq. 22 is 0/0);
    T = T00 gives the minimum-energy ellipse x = 0."""
    T1 = 2.0 / 3.0 * (1.0 - lam**3)
    x, _, _ = izzo.find_x(lam, T1, 0)
    assert abs(x - 1.0) < 1e-9
    x, _, _ = izzo.find_x(lam, _t00(lam), 0)
    assert abs(x) < 1e-12


# ------------------------------------------------------------------------------------------
# Dimensional solutions: re-propagation, infeasible revolutions
# ------------------------------------------------------------------------------------------


def _random_cases(n, seed, log_r=(6.8, 8.5), log_tof=(-3.0, 1.0), max_revs=3):
    """Random transfers around the Earth: radii 10**log_r m, tof 10**log_tof periods of the
    larger circular orbit (hyperbolic to many-revolution), random direction and branch, and a
    revolution count up to the number of periods of the smaller circle that fit in tof (and one
    more for every 8th case, so that some counts are infeasible)."""
    rng = np.random.default_rng(seed)
    cases = []
    while len(cases) < n:
        u1, u2 = rng.normal(size=3), rng.normal(size=3)
        r1 = u1 / np.linalg.norm(u1) * 10 ** rng.uniform(*log_r)
        r2 = u2 / np.linalg.norm(u2) * 10 ** rng.uniform(*log_r)
        if np.linalg.norm(np.cross(r1, r2)) < 1e-3 * np.linalg.norm(r1) * np.linalg.norm(r2):
            continue
        n1, n2 = sorted((np.linalg.norm(r1), np.linalg.norm(r2)))
        tof = 10 ** rng.uniform(*log_tof) * 2 * math.pi * math.sqrt(n2**3 / MU)
        prograde = bool(rng.integers(2))
        fit = int(tof / (2 * math.pi * math.sqrt(n1**3 / MU)))
        revs = int(rng.integers(0, min(max_revs, fit) + 1)) if len(cases) % 8 else fit + 1
        branch = "low" if rng.integers(2) else "high"
        cases.append((r1, r2, tof, prograde, revs, branch))
    return cases


def test_random_transfers_repropagate_to_one_millimetre():
    """Every branch of 150 random LEO-to-GEO transfers (radii 6.6e3 to 4.2e4 km, tof 0.05 to 5
    periods, 0 to 3 revolutions, both directions), propagated by the universal-variable Kepler
    solver, reaches r2 within 1 mm with v2 within 1 mm/s.  (Over the wider sample of the
    lamberthub test, strongly hyperbolic arcs of 100-1000 km/s miss by mm to m: that is the
    Kepler solver's documented cancellation, DOP853 confirms the Lambert arcs.)"""
    solved = 0
    for r1, r2, tof, prograde, _, _ in _random_cases(150, 21, (6.82, 7.62), (-1.3, 0.7)):
        for s in lambert_all(r1, r2, tof, MU, 3, prograde=prograde):
            r, v = propagate(r1, s.v1, tof, MU)
            assert np.linalg.norm(r - r2) < 1e-3, (s.revs, s.branch)
            assert np.linalg.norm(v - s.v2) < 1e-3, (s.revs, s.branch)
            assert (np.cross(r1, s.v1)[2] > 0) == prograde
            solved += 1
    assert solved > 300  # multi-revolution branches are part of the sample


def test_kernel_infeasible_revolutions_name_revs_and_the_maximum():
    r1, r2, tof = [7.0e6, 0.0, 0.0], [0.0, 7.0e6, 0.0], 20000.0
    m_max = izzo.max_revolutions(r1, r2, tof, MU)
    assert m_max == 3  # period of the 7000 km circle 5828 s: 3 revolutions + a quarter fit
    izzo.izzo2015(r1, r2, tof, MU, m_max, True, False)
    with pytest.raises(InvalidInputError) as exc:
        izzo.izzo2015(r1, r2, tof, MU, m_max + 1)
    assert exc.value.name == "revs" and "at most 3" in str(exc.value)


# ------------------------------------------------------------------------------------------
# Cross-check against lamberthub (numba JIT: the expensive test of this file)
# ------------------------------------------------------------------------------------------


@pytest.mark.slow  # 27 s wall on the loaded 2-core machine, ~20 s of it numba's JIT
def test_agrees_with_lamberthub_on_random_transfers():
    """400 random transfers (hyperbolic to 3 revolutions, prograde and retrograde, both
    branches) plus the Curtis Ex. 5.2 and Vallado Ex. 7-5 data: lawden's izzo2015 and
    lamberthub.izzo2015 give the same velocities to 1e-9 relative (measured 6e-15 over 8000
    cases) and agree on which revolution counts are infeasible."""
    pytest.importorskip("lamberthub")
    cases = _random_cases(250, seed=31) + _random_cases(150, 32, log_tof=(0.0, 1.0))
    cases.append(
        (np.array([5.0e6, 1.0e7, 2.1e6]), np.array([-1.46e7, 2.5e6, 7.0e6]), 3600.0, True, 0, "low")
    )
    cases.append(
        (
            np.array([15945.34e3, 0.0, 0.0]),
            np.array([12214.83899e3, 10249.46731e3, 0.0]),
            4560.0,
            True,
            0,
            "low",
        )
    )
    worst, n_ok, n_infeasible, n_multi = 0.0, 0, 0, 0
    for r1, r2, tof, prograde, revs, branch in cases:
        kw = dict(prograde=prograde, revs=revs, branch=branch)
        try:
            ref = lambert(r1, r2, tof, MU, method="lamberthub", **kw)
        except InvalidInputError as exc:
            assert exc.name == "revs"
            with pytest.raises(InvalidInputError):
                lambert(r1, r2, tof, MU, **kw)
            n_infeasible += 1
            continue
        got = lambert(r1, r2, tof, MU, **kw)
        n_multi += revs > 0
        for g, r in zip(got, ref, strict=True):
            worst = max(worst, np.linalg.norm(g - r) / np.linalg.norm(r))
        n_ok += 1
    assert worst < 1e-9
    assert n_ok > 300 and n_infeasible > 30
    assert n_multi > 100
    # lambert_all: same list of (revs, branch) and velocities with both back-ends
    r1, r2 = np.array([7.0e6, 1.0e5, 3.0e5]), np.array([-2.0e6, 8.0e6, 5.0e5])
    a = lambert_all(r1, r2, 40000.0, MU, 8, prograde=False)
    b = lambert_all(r1, r2, 40000.0, MU, 8, prograde=False, method="lamberthub")
    assert [(s.revs, s.branch) for s in a] == [(s.revs, s.branch) for s in b]
    # M = 0..6: six periods of the 7000-8000 km orbits (5.8e3-7.1e3 s) fit in 40000 s
    assert len(a) == 13 == 1 + 2 * izzo.max_revolutions(r1, r2, 40000.0, MU, prograde=False)
    for s, t in zip(a, b, strict=True):
        np.testing.assert_allclose(s.v1, t.v1, rtol=1e-9, atol=0)
        np.testing.assert_allclose(s.v2, t.v2, rtol=1e-9, atol=0)
