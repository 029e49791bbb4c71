"""Element-set conversions: hypothesis round trips (<= 1e-10 relative) and definitions.

Orbits are drawn with a in [6600, 50000] km, e in [0, 0.9] (with an explicit share of
exactly circular and near-circular e in [1e-12, 1e-6]) and inc in [0, 179.9 deg] (with
exactly and nearly equatorial inc in [1e-12, 1e-6] rad).  Cartesian round trips are
measured as |dr|/|r| and |dv|/|v|; element round trips as |dx|/max(1, |x|) for the
dimensionless elements, |dx|/x for lengths, and the wrapped difference for angles.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lawden.errors import InvalidInputError
from lawden.orbits import anomalies as an
from lawden.orbits import elements as el

MU = 3.986e14
REL = 1e-10
TWO_PI = 2 * np.pi

angle = st.floats(0.0, TWO_PI, allow_nan=False, exclude_max=True)
ecc_any = st.one_of(st.just(0.0), st.floats(1e-12, 1e-6), st.floats(0.0, 0.9))
inc_any = st.one_of(st.just(0.0), st.floats(1e-12, 1e-6), st.floats(0.0, np.radians(179.9)))
sma = st.floats(6.6e6, 5.0e7)
orbit_any = st.tuples(sma, ecc_any, inc_any, angle, angle, angle)
orbit_regular = st.tuples(
    sma, st.floats(0.01, 0.9), st.floats(0.01, np.pi - 0.01), angle, angle, angle
)

SETTINGS = settings(max_examples=300, deadline=None)


def _dangle(x, y):
    return abs((x - y + np.pi) % TWO_PI - np.pi)


def _state_rel(r1, v1, r2, v2):
    return max(
        np.linalg.norm(r1 - r2) / np.linalg.norm(r1), np.linalg.norm(v1 - v2) / np.linalg.norm(v1)
    )


@SETTINGS
@given(orbit_any)
def test_cartesian_round_trip_through_every_set(orbit):
    r, v = el.keplerian_to_cartesian(*orbit, MU)
    for fwd, back in [
        (el.cartesian_to_keplerian, el.keplerian_to_cartesian),
        (el.cartesian_to_mee, el.mee_to_cartesian),
        (el.cartesian_to_equinoctial, el.equinoctial_to_cartesian),
    ]:
        r2, v2 = back(*fwd(r, v, MU), MU)
        assert _state_rel(r, v, r2, v2) <= REL, fwd.__name__


@SETTINGS
@given(orbit_any)
def test_mee_round_trip(orbit):
    mee = el.keplerian_to_mee(*orbit)
    mee2 = el.cartesian_to_mee(*el.mee_to_cartesian(*mee, MU), MU)
    assert abs(mee2[0] - mee[0]) <= REL * mee[0]
    for x, y in zip(mee[1:5], mee2[1:5], strict=True):
        assert abs(x - y) <= REL * max(1.0, abs(x))
    assert _dangle(mee[5], mee2[5]) <= REL


@SETTINGS
@given(orbit_any)
def test_equinoctial_round_trip(orbit):
    eq = el.keplerian_to_equinoctial(*orbit)
    eq2 = el.cartesian_to_equinoctial(*el.equinoctial_to_cartesian(*eq, MU), MU)
    assert abs(eq2[0] - eq[0]) <= REL * eq[0]
    for x, y in zip(eq[1:5], eq2[1:5], strict=True):
        assert abs(x - y) <= REL * max(1.0, abs(x))
    assert _dangle(eq[5], eq2[5]) <= REL
    # and equinoctial <-> MEE directly
    eq3 = el.mee_to_equinoctial(*el.equinoctial_to_mee(*eq))
    assert max(abs(x - y) / max(1.0, abs(x)) for x, y in zip(eq[:5], eq3[:5], strict=True)) <= REL
    assert _dangle(eq[5], eq3[5]) <= REL


@SETTINGS
@given(orbit_regular)
def test_keplerian_round_trip_where_regular(orbit):
    """The classical set is singular at e = 0 and inc = 0: tested away from them."""
    a, ecc, inc, raan, argp, nu = orbit
    back = el.cartesian_to_keplerian(*el.keplerian_to_cartesian(*orbit, MU), MU)
    assert abs(back[0] - a) <= REL * a
    assert abs(back[1] - ecc) <= REL
    for x, y in zip(orbit[2:], back[2:], strict=True):
        assert _dangle(x, y) <= REL
    for conv in (
        lambda o: el.mee_to_keplerian(*el.keplerian_to_mee(*o)),
        lambda o: el.equinoctial_to_keplerian(*el.keplerian_to_equinoctial(*o)),
    ):
        b = conv(orbit)
        assert abs(b[0] - a) <= REL * a and abs(b[1] - ecc) <= REL
        assert all(_dangle(x, y) <= REL for x, y in zip(orbit[2:], b[2:], strict=True))


@SETTINGS
@given(orbit_any)
def test_equinoctial_definitions(orbit):
    """Broucke-Cefola definitions evaluated from the classical elements (independent path)."""
    a, ecc, inc, raan, argp, nu = orbit
    varpi = raan + argp
    t = np.tan(inc / 2)
    lam = raan + argp + an.true_to_mean(nu, ecc)
    A, h, k, p, q, L = el.keplerian_to_equinoctial(*orbit)
    assert abs(A - a) <= REL * a
    np.testing.assert_allclose(
        [h, k, p, q],
        [ecc * np.sin(varpi), ecc * np.cos(varpi), t * np.sin(raan), t * np.cos(raan)],
        rtol=0,
        atol=REL * max(1.0, t),
    )
    assert _dangle(L, lam) <= REL


hyperbola = st.tuples(
    st.floats(-5.0e7, -7.0e6),
    st.floats(1.05, 3.0),
    st.floats(0.0, np.radians(179.0)),
    angle,
    angle,
    st.floats(-0.9, 0.9),  # fraction of the asymptote angle
)


@SETTINGS
@given(hyperbola)
def test_hyperbolic_round_trips(h):
    a, ecc, inc, raan, argp, frac = h
    nu = frac * np.arccos(-1.0 / ecc)
    r, v = el.keplerian_to_cartesian(a, ecc, inc, raan, argp, nu, MU)
    for fwd, back in [
        (el.cartesian_to_keplerian, el.keplerian_to_cartesian),
        (el.cartesian_to_mee, el.mee_to_cartesian),
    ]:
        r2, v2 = back(*fwd(r, v, MU), MU)
        assert _state_rel(r, v, r2, v2) <= REL


def test_vectorised_batch_matches_scalar():
    rng = np.random.default_rng(0)
    n = 50
    orb = [
        rng.uniform(7e6, 4e7, n),
        rng.uniform(0, 0.8, n),
        rng.uniform(0, 3.0, n),
        rng.uniform(0, 6.28, n),
        rng.uniform(0, 6.28, n),
        rng.uniform(0, 6.28, n),
    ]
    r, v = el.keplerian_to_cartesian(*orb, MU)
    assert r.shape == (n, 3)
    mee = el.cartesian_to_mee(r, v, MU)
    for i in (0, 17, 49):
        one = el.cartesian_to_mee(r[i], v[i], MU)
        assert np.allclose([m[i] for m in mee], one, rtol=1e-14, atol=1e-15)


def test_circular_equatorial_conventions():
    r, v = np.array([7.0e6, 0, 0]), np.array([0, np.sqrt(MU / 7.0e6), 0])
    a, ecc, inc, raan, argp, nu = el.cartesian_to_keplerian(r, v, MU)
    assert abs(a - 7.0e6) < 1e-6 and ecc < 1e-15 and inc == 0.0 and raan == 0.0 and argp == 0.0
    assert _dangle(nu, 0.0) < 1e-15
    p, f, g, h, k, L = el.cartesian_to_mee(r, v, MU)
    assert (f, g, h, k) == pytest.approx((0, 0, 0, 0), abs=1e-15) and _dangle(L, 0.0) < 1e-15


def test_bad_input_names_the_parameter():
    r, v = np.array([7.0e6, 0, 0]), np.array([0, -7.5e3, 0])  # retrograde equatorial
    with pytest.raises(InvalidInputError) as exc:
        el.cartesian_to_mee(r, v, MU)
    assert exc.value.name == "v"
    with pytest.raises(InvalidInputError) as exc:
        el.keplerian_to_cartesian(7e6, 1.2, 0, 0, 0, 0, MU)  # a > 0 with ecc > 1
    assert exc.value.name == "a"
    with pytest.raises(InvalidInputError) as exc:
        el.mee_to_equinoctial(7e6, 0.8, 0.8, 0, 0, 0)  # hyperbolic
    assert exc.value.name == "f"
    with pytest.raises(InvalidInputError) as exc:
        el.cartesian_to_keplerian([7e6, 0, 0], [1.0, 0, 0], MU)  # rectilinear
    assert exc.value.name == "v"
    with pytest.raises(InvalidInputError) as exc:
        el.cartesian_to_mee([7e6, 0], [0, 1.0], MU)
    assert exc.value.name == "r"


# ------------------------------------------------------------------ anomalies


@SETTINGS
@given(st.floats(-20.0, 20.0), st.floats(0.0, 0.95))
def test_elliptic_anomaly_round_trip_keeps_revolutions(nu, ecc):
    E = an.true_to_eccentric(nu, ecc)
    M = an.eccentric_to_mean(E, ecc)
    assert abs(E - nu) < np.pi  # same revolution
    assert abs(an.mean_to_eccentric(M, ecc) - E) <= 1e-12 * max(1.0, abs(E))
    assert abs(an.mean_to_true(M, ecc) - nu) <= 1e-10 * max(1.0, abs(nu))


@SETTINGS
@given(st.floats(-0.95, 0.95), st.floats(1.01, 5.0))
def test_hyperbolic_anomaly_round_trip(frac, ecc):
    nu = frac * np.arccos(-1.0 / ecc)
    H = an.true_to_eccentric(nu, ecc)
    M = an.eccentric_to_mean(H, ecc)
    assert abs(ecc * np.sinh(H) - H - M) <= 1e-12 * max(1.0, abs(M))
    assert abs(an.mean_to_true(M, ecc) - nu) <= 1e-10


def test_kepler_equation_textbook():
    """Vallado (2013) Example 2-1: M = 235.4 deg, e = 0.4 -> E = 220.512074767522 deg."""
    E = an.mean_to_eccentric(np.radians(235.4), 0.4)
    assert np.degrees(E) == pytest.approx(220.512074767522, abs=1e-9)


def test_anomaly_bad_input():
    with pytest.raises(InvalidInputError) as exc:
        an.true_to_mean(0.3, 1.0)
    assert exc.value.name == "ecc"
    with pytest.raises(InvalidInputError) as exc:
        an.true_to_eccentric(3.0, 2.0)  # beyond the asymptote arccos(-1/2) = 120 deg
    assert exc.value.name == "nu"
