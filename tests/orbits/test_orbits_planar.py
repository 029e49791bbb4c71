"""Planar maps of Cerf (2012) Part 1: Tables 3 and 4, Jacobians, costate map, 2-D Cartesian."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lawden.constants import MU_EARTH_CERF, R_EARTH_CERF
from lawden.errors import InvalidInputError
from lawden.orbits import elements as el
from lawden.orbits import planar as pl

MU, R_E = MU_EARTH_CERF, R_EARTH_CERF
KM, DEG = 1.0e3, np.pi / 180.0

# Cerf 2012 Part 1 §6.1: (h0, v0, gamma0) -> Table values (v_d, v_h) and the text's
# initial apogee / perigee altitudes [km] and anomaly [deg].
CASES = {
    "SSO (Table 3)": dict(
        h0=200.0, v0=5500.0, g0=2.0, v_d=5496.6, v_h=191.9, apo=204, peri=-4194, nu=178
    ),
    "GEO (Table 4)": dict(
        h0=4000.0, v0=7700.0, g0=30.0, v_d=6668.4, v_h=3850.0, apo=31987, peri=745, nu=77
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_thesis_tables_3_and_4(name):
    c = CASES[name]
    r0 = R_E + c["h0"] * KM
    d, h, v_d, v_h = pl.polar_to_flat(r0, 0.0, c["v0"], c["g0"] * DEG, R_E)
    assert d == 0.0
    assert abs(h - c["h0"] * KM) < 1e-6
    assert abs(v_d - c["v_d"]) <= 0.1  # m/s, table precision
    assert abs(v_h - c["v_h"]) <= 0.1
    back = pl.flat_to_polar(d, h, v_d, v_h, R_E)
    np.testing.assert_allclose(back, [r0, 0.0, c["v0"], c["g0"] * DEG], rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("name", list(CASES))
def test_thesis_initial_orbits(name):
    """Text of §6.1.1 / §6.1.2, printed to 1 km and 1 deg: asserted to half a unit."""
    c = CASES[name]
    orb = pl.polar_to_orbit(R_E + c["h0"] * KM, 0.0, c["v0"], c["g0"] * DEG, MU, R_E)
    assert abs(orb.h_apo / KM - c["apo"]) <= 0.5
    assert abs(orb.h_peri / KM - c["peri"]) <= 0.5
    assert abs(np.degrees(orb.nu) - c["nu"]) <= 0.5
    # independent path: 3-D Cartesian -> classical elements
    x, y, vx, vy = pl.polar_to_cartesian_2d(R_E + c["h0"] * KM, 0.0, c["v0"], c["g0"] * DEG)
    a, ecc, inc, _, _, nu = el.cartesian_to_keplerian([x, y, 0.0], [vx, vy, 0.0], MU)
    assert abs(a - orb.a) <= 1e-6 * abs(a) and abs(ecc - orb.ecc) < 1e-12
    assert abs((nu - orb.nu + np.pi) % (2 * np.pi) - np.pi) < 1e-10
    assert abs(inc - np.pi) < 1e-12  # clockwise phi: motion is retrograde about +z


polar_state = st.tuples(
    st.floats(6.0e6, 5.0e7), st.floats(-3.0, 3.0), st.floats(100.0, 12000.0), st.floats(-1.5, 1.5)
)


def _fd_jac(fun, x, scale, rel=1e-6):
    """Central differences with steps rel * scale[j] (scale = the component's natural size)."""
    x = np.asarray(x, dtype=float)
    J = np.empty((4, 4))
    for j in range(4):
        hstep = rel * scale[j]
        xp, xm = x.copy(), x.copy()
        xp[j] += hstep
        xm[j] -= hstep
        J[:, j] = (np.array(fun(*xp)) - np.array(fun(*xm))) / (2 * hstep)
    return J


@settings(max_examples=200, deadline=None)
@given(polar_state)
def test_maps_round_trip_and_jacobians(xp):
    xf = np.array(pl.polar_to_flat(*xp, R_E))
    np.testing.assert_allclose(pl.flat_to_polar(*xf, R_E), xp, rtol=1e-12, atol=1e-12)
    dG = pl.jac_polar_to_flat(*xp)
    dF = pl.jac_flat_to_polar(*xf, R_E)
    # analytic vs central differences (truncation + round-off ~1e-8 relative)
    r, v = xp[0], xp[2]
    s_polar, s_flat = np.array([r, 1.0, v, 1.0]), np.array([r, r, v, v])
    dG_fd = _fd_jac(lambda *x: pl.polar_to_flat(*x, R_E), xp, s_polar)
    dF_fd = _fd_jac(lambda *x: pl.flat_to_polar(*x, R_E), xf, s_flat)

    # compare the nondimensional Jacobians diag(1/s_out) J diag(s_in): O(1) entries
    def nd(J, s_out, s_in):
        return J * s_in[None, :] / s_out[:, None]

    np.testing.assert_allclose(
        nd(dG, s_flat, s_polar), nd(dG_fd, s_flat, s_polar), rtol=0, atol=1e-7
    )
    np.testing.assert_allclose(
        nd(dF, s_polar, s_flat), nd(dF_fd, s_polar, s_flat), rtol=0, atol=1e-7
    )
    # dF(X) = dG(F(X))^-1 (eq. 109)
    np.testing.assert_allclose(dF @ dG, np.eye(4), atol=1e-9)


def _polar_rhs(x, thrust_acc, u_v, u_g):
    """Cerf 2012 eq. 71 without the mass equation."""
    r, _, v, g = x
    grav = MU / r**2
    return np.array(
        [
            v * np.sin(g),
            v * np.cos(g) / r,
            -grav * np.sin(g) + thrust_acc * u_v,
            (v / r - grav / v) * np.cos(g) + thrust_acc * u_g / v,
        ]
    )


def _flat_rhs(x, thrust_acc, u_d, u_h):
    """Cerf 2012 eq. 78 (modified flat Earth) without the mass equation."""
    d, h, v_d, v_h = x
    r = R_E + h
    return np.array(
        [
            v_d + d * v_h / r,
            v_h,
            thrust_acc * u_d - v_d * v_h / r,
            thrust_acc * u_h + v_d**2 / r - MU / r**2,
        ]
    )


@settings(max_examples=200, deadline=None)
@given(
    polar_state,
    st.floats(0.0, 20.0),
    st.floats(-np.pi, np.pi),
    st.lists(st.floats(-10.0, 10.0), min_size=4, max_size=4),
)
def test_costate_map_preserves_the_hamiltonian(xp, acc, ang, lam_flat):
    """eq. 98 (X_bar' = dF X') links eq. 71 and eq. 78; eq. 97 (H_bar = H) holds for eq. 110."""
    xp = np.array(xp)
    u_v, u_g = np.cos(ang), np.sin(ang)
    u_d, u_h = pl.thrust_polar_to_flat(u_v, u_g, xp[3])
    xf = np.array(pl.polar_to_flat(*xp, R_E))
    xdot_p = _polar_rhs(xp, acc, u_v, u_g)
    xdot_f = _flat_rhs(xf, acc, u_d, u_h)
    dG = pl.jac_polar_to_flat(*xp)
    np.testing.assert_allclose(dG @ xdot_p, xdot_f, rtol=1e-9, atol=1e-9 * np.abs(xdot_f).max())
    lam_flat = np.array(lam_flat)
    lam_p = pl.costate_flat_to_polar(xp, lam_flat)
    H_p, H_f = lam_p @ xdot_p, lam_flat @ xdot_f
    assert abs(H_p - H_f) <= 1e-9 * max(1.0, np.abs(lam_p * xdot_p).sum())
    np.testing.assert_allclose(
        pl.costate_polar_to_flat(xf, lam_p, R_E),
        lam_flat,
        rtol=1e-9,
        atol=1e-9 * np.abs(lam_flat).max(),
    )
    # eq. 112 written out
    r, phi, v, g = xp
    p_d, p_h, p_vd, p_vh = lam_flat
    np.testing.assert_allclose(
        lam_p,
        [
            phi * p_d + p_h,
            r * p_d,
            np.cos(g) * p_vd + np.sin(g) * p_vh,
            -v * np.sin(g) * p_vd + v * np.cos(g) * p_vh,
        ],
        rtol=1e-14,
        atol=1e-14 * np.abs(lam_p).max(),
    )
    # thrust rotation (eq. 77) inverts
    np.testing.assert_allclose(pl.thrust_flat_to_polar(u_d, u_h, g), (u_v, u_g), atol=1e-14)


def test_circular_orbit_is_stationary_in_modified_flat_coordinates():
    """§4.3.3: h = h0, v_h = 0, v_d = sqrt(mu/r0) give h' = v_h' = v_d' = 0 with zero thrust."""
    r0 = R_E + 800 * KM
    xf = np.array([0.0, 800 * KM, np.sqrt(MU / r0), 0.0])
    assert np.allclose(_flat_rhs(xf, 0.0, 0.0, 0.0)[1:], 0.0, atol=1e-12)
    xp = np.array(pl.flat_to_polar(*xf, R_E))
    orb = pl.polar_to_orbit(*xp, MU, R_E)
    assert (
        orb.ecc < 1e-14 and abs(orb.h_apo - 800 * KM) < 1e-6 and abs(orb.h_peri - 800 * KM) < 1e-6
    )


@settings(max_examples=200, deadline=None)
@given(polar_state)
def test_cartesian_2d_round_trip(xp):
    xc = pl.polar_to_cartesian_2d(*xp)
    back = pl.cartesian_2d_to_polar(*xc)
    np.testing.assert_allclose(back, xp, rtol=1e-12, atol=1e-12)
    # speed and radius are frame invariants; r' = v sin(gamma) is the radial velocity
    x, y, vx, vy = xc
    assert abs((x * vx + y * vy) / np.hypot(x, y) - xp[2] * np.sin(xp[3])) <= 1e-9 * xp[2]


def test_downrange_at_phi_zero_is_along_i():
    """At phi = 0 the vertical is j and a horizontal velocity points along +i (flat-Earth frame)."""
    x, y, vx, vy = pl.polar_to_cartesian_2d(7.0e6, 0.0, 7.5e3, 0.0)
    assert (
        (x, y) == (0.0, 7.0e6)
        and vx == pytest.approx(7.5e3)
        and vy == pytest.approx(0.0, abs=1e-12)
    )


def test_planar_bad_input():
    with pytest.raises(InvalidInputError) as exc:
        pl.flat_to_polar(0.0, -7.0e6, 1.0, 0.0, R_E)
    assert exc.value.name == "h"
    with pytest.raises(InvalidInputError) as exc:
        pl.polar_to_flat(7e6, 0, 1, 0, -1.0)
    assert exc.value.name == "r_E"
