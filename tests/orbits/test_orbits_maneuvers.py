"""Impulsive costs and J2 secular rates against the thesis (Cerf 2012 Part 2) and textbooks."""

from __future__ import annotations

import numpy as np
import pytest

from lawden.constants import DAY, DEG, G0_STANDARD, J2_CERF_PRINTED, J2_WGS84, MU_EARTH, R_EQ_EARTH
from lawden.orbits import (
    argp_rate,
    combined_burn_dv,
    hohmann,
    mean_anomaly_rate,
    plane_angle,
    plane_change_dv,
    raan_rate,
    tsiolkovsky_dv,
    tsiolkovsky_mass_ratio,
    vis_viva,
)

KM = 1.0e3

# Cerf 2012 Part 2, Table 2: RAAN precession rates [deg/day] for near-SSO debris (e = 0).
TABLE2 = [  # (a [km], inc [deg], rate [deg/day])
    (7000.0, 98.0, 1.002),
    (7200.0, 98.0, 0.908),
    (7000.0, 99.0, 1.126),
    (7200.0, 99.0, 1.020),
]
TABLE2_TOL = 0.002  # deg/day, the tolerance (printed to 0.001)


def _rate_deg_day(a_km, inc_deg, j2):
    return np.degrees(raan_rate(a_km * KM, 0.0, inc_deg * DEG, MU_EARTH, R_EQ_EARTH, j2)) * DAY


@pytest.mark.parametrize(("a_km", "inc_deg", "printed"), TABLE2)
def test_table2_raan_rates_with_wgs84_j2(a_km, inc_deg, printed):
    """Table 2 is reproduced with J2 = 1.08263e-3 (WGS-84), mu = 3.986e14, R_T = 6378137 m.

    Measured deviations: 0.0007, 0.0007, 0.0005, 0.0002 deg/day.
    """
    assert abs(_rate_deg_day(a_km, inc_deg, J2_WGS84) - printed) <= TABLE2_TOL


def test_table2_is_not_reproduced_with_the_printed_j2():
    """The printed J2 = 1.086e-3 gives rates 0.31 % higher: 1.0044 vs 1.002 at (7000 km, 98 deg),
    1.1290 vs 1.126 at (7000 km, 99 deg): every entry is off by 0.0021 to 0.0030 deg/day,
    beyond the table's 0.002 deg/day."""
    dev = [abs(_rate_deg_day(a, i, J2_CERF_PRINTED) - p) for a, i, p in TABLE2]
    assert min(dev) > TABLE2_TOL
    # the two J2 values differ by exactly their ratio, the rate being linear in J2
    ratio = _rate_deg_day(7000.0, 98.0, J2_CERF_PRINTED) / _rate_deg_day(7000.0, 98.0, J2_WGS84)
    assert ratio == pytest.approx(J2_CERF_PRINTED / J2_WGS84, rel=1e-12)


def test_sun_synchronous_rate_at_800_km():
    """Part 2 §3.1: SSO precess 360 deg/year = 0.986 deg/day; the typical SSO (H = 800 km,
    I = 98.6 deg, §3.2) has 0.9853 deg/day with WGS-84 J2 (within 0.002 deg/day)."""
    r = R_EQ_EARTH + 800 * KM
    rate = np.degrees(raan_rate(r, 0.0, 98.6 * DEG, MU_EARTH, R_EQ_EARTH, J2_WGS84)) * DAY
    assert abs(rate - 360.0 / 365.2422) <= 0.002


def test_j2_rates_identities():
    """Critical inclination: argp rate 0 at 63.435 deg; mean-anomaly rate = n at 54.7356 deg;
    the RAAN rate scales as (1 - e^2)^-2 at fixed a."""
    a, mu, R, j2 = 26560 * KM, MU_EARTH, R_EQ_EARTH, J2_WGS84
    n = np.sqrt(mu / a**3)
    assert abs(argp_rate(a, 0.7, np.arccos(np.sqrt(1 / 5)), mu, R, j2)) < 1e-20
    assert mean_anomaly_rate(a, 0.1, np.arccos(np.sqrt(1 / 3)), mu, R, j2) == pytest.approx(
        n, rel=1e-15
    )
    r0 = raan_rate(a, 0.0, 0.3, mu, R, j2)
    assert raan_rate(a, 0.6, 0.3, mu, R, j2) == pytest.approx(r0 / (1 - 0.36) ** 2, rel=1e-14)


# --------------------------------------------------------------------------- manoeuvres

H_SSO = 800 * KM  # Cerf 2012 Part 2 §3.2: typical circular SSO, H = 800 km, I = 98.6 deg
I_SSO = 98.6 * DEG


@pytest.mark.parametrize("dh", [100 * KM, -100 * KM])
def test_section_3_2_altitude_change(dh):
    """§3.2: 'Delta H = +-100 km -> Delta V = 50 m/s (Hohmann)'.  Computed: 51.4 m/s (up) and
    52.5 m/s (down).  The thesis rounds to 50: asserted within 5 m/s (10 %)."""
    r1 = R_EQ_EARTH + H_SSO
    dv1, dv2, tof = hohmann(r1, r1 + dh, MU_EARTH)
    assert abs(dv1 + dv2 - 50.0) <= 5.0
    # independent: vis-viva on the transfer ellipse
    at = r1 + dh / 2
    v_t1 = vis_viva(r1, at, MU_EARTH)
    assert dv1 == pytest.approx(abs(v_t1 - np.sqrt(MU_EARTH / r1)), abs=1e-9)
    assert tof == pytest.approx(np.pi * np.sqrt(at**3 / MU_EARTH), rel=1e-15)


def test_section_3_2_inclination_change():
    """§3.2: 'Delta I = +-1 deg -> Delta V = 130 m/s (single impulse at the node)'.
    Computed 130.06 m/s: asserted within 1 m/s."""
    v = np.sqrt(MU_EARTH / (R_EQ_EARTH + H_SSO))
    assert abs(plane_change_dv(v, 1.0 * DEG) - 130.0) <= 1.0
    # the combined-burn formula (Part 2 eq. 7) reduces to it at constant speed
    assert combined_burn_dv(v, v, 1.0 * DEG) == pytest.approx(
        plane_change_dv(v, 1.0 * DEG), rel=1e-12
    )


@pytest.mark.parametrize(("draan_deg", "printed", "tol"), [(1.0, 130.0, 2.0), (10.0, 1300.0, 20.0)])
def test_section_3_2_raan_change(draan_deg, printed, tol):
    """§3.2: 'Delta Omega = +-1 deg -> 130 m/s, +-10 deg -> 1300 m/s'.  At I = 98.6 deg the plane
    rotates by 0.9888 deg (9.887 deg), costing 128.6 m/s (1284 m/s): the printed figures are
    v * Delta Omega, 1.1 % higher (sin I neglected).  Asserted within 1.5 %."""
    v = np.sqrt(MU_EARTH / (R_EQ_EARTH + H_SSO))
    theta = plane_angle(I_SSO, 0.0, I_SSO, draan_deg * DEG)
    dv = plane_change_dv(v, theta)
    assert abs(dv - printed) <= tol
    # small-angle limit: theta ~ sin(I) dOmega
    assert theta == pytest.approx(np.sin(I_SSO) * draan_deg * DEG, rel=2e-3)


def test_vallado_example_6_1_hohmann():
    """Vallado (2013), Example 6-1: 191.34411 km -> 35781.34857 km altitude (r_E = 6378.137 km,
    mu = 398600.4418 km^3/s^2): dva = 2.457038, dvb = 1.478187 km/s, tof = 5.256713 h."""
    mu = 398600.4418e9
    dv1, dv2, tof = hohmann((6378.137 + 191.34411) * KM, (6378.137 + 35781.34857) * KM, mu)
    assert abs(dv1 - 2457.038) <= 1.0 and abs(dv2 - 1478.187) <= 1.0
    assert abs(tof - 5.256713 * 3600) <= 1.0


def test_combined_burn_properties():
    """Part 2 eq. 7 (law of cosines): pure speed change at dinc = 0, and never more than doing
    the speed change and the plane change separately (triangle inequality)."""
    va, vb, di = 7450.0, 7400.0, 2.0 * DEG
    assert combined_burn_dv(va, vb, 0.0) == pytest.approx(50.0, abs=1e-9)
    assert combined_burn_dv(va, vb, di) <= abs(va - vb) + plane_change_dv(vb, di)
    arr = combined_burn_dv(np.array([va, va]), np.array([vb, va]), np.array([di, di]))
    assert arr.shape == (2,) and arr[1] == pytest.approx(plane_change_dv(va, di), rel=1e-12)


def test_tsiolkovsky():
    """Thesis Part 1 §6.1: Isp 450 s -> v_e = 4413 m/s; Isp 350 s -> 3432 m/s (printed to 1 m/s).
    dv and mass ratio are inverse of each other."""
    assert abs(450 * G0_STANDARD - 4413.0) <= 0.5 and abs(350 * G0_STANDARD - 3432.0) <= 0.5
    v_e = 450 * G0_STANDARD
    dv = tsiolkovsky_dv(40000.0, 25000.0, v_e)
    assert dv == pytest.approx(v_e * np.log(1.6), rel=1e-15)
    assert 40000.0 * tsiolkovsky_mass_ratio(dv, v_e) == pytest.approx(25000.0, rel=1e-14)
