"""Catalog readers: CSV (Table 4), TOML, GTOC9 element list, TLE via sgp4; errors name line and field."""

import math
from pathlib import Path

import pytest

from lawden.constants import J2_CERF_PRINTED, MU_EARTH, R_EQ_EARTH
from lawden.debris import Debris, DebrisCampaign, campaign, read_catalog
from lawden.debris.catalog import read_gtoc9
from lawden.errors import CaseFileError, InvalidInputError
from lawden.orbits.j2 import raan_rate

ROOT = Path(__file__).resolve().parents[2]
GTOC9 = Path(__file__).resolve().parents[2] / "examples/debris/gtoc9/debris_data.txt"
TLE = ROOT / "examples" / "debris" / "sso_synthetic.tle"


def test_table4_csv(table4):
    assert [d.id for d in table4] == [str(k) for k in range(1, 12)]
    d5 = table4[4]
    assert d5.a == pytest.approx(7128.5e3)
    assert math.degrees(d5.inc) == pytest.approx(98.4)
    assert math.degrees(d5.raan) == pytest.approx(174.7)


def test_malformed_csv_names_line_and_field(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("# comment\nid,a_km,e,i_deg,raan_deg\n1,7000,0.001,98,10\n2,70x0,0.001,98,20\n")
    with pytest.raises(CaseFileError) as exc:
        read_catalog(p)
    msg = str(exc.value)
    assert "line 4" in msg and "a_km" in msg and "70x0" in msg


def test_csv_out_of_range_eccentricity(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("id,a_km,e,i_deg,raan_deg\n1,7000,1.5,98,10\n2,7000,0.0,98,20\n")
    with pytest.raises(CaseFileError, match=r"line 2, field e"):
        read_catalog(p)


def test_csv_missing_column(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("id,a_km,e,i_deg\n1,7000,0.0,98\n")
    with pytest.raises(CaseFileError, match=r"line 1, header.*raan_deg"):
        read_catalog(p)


def test_toml(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('[[debris]]\nid = "A"\na_km = 7000.0\ne = 0.001\ni_deg = 98.0\nraan_deg = 10.0\nmass_kg = 900.0\n'
                 '[[debris]]\nid = "B"\na_km = 7100.0\ne = 0.0\ni_deg = 98.2\nraan_deg = 12.0\n')
    cat = read_catalog(p)
    assert [d.id for d in cat] == ["A", "B"] and cat[0].mass == 900.0
    p.write_text('[[debris]]\nid = "A"\na_km = "x"\ne = 0.001\ni_deg = 98.0\nraan_deg = 10.0\n')
    with pytest.raises(CaseFileError, match=r"debris\[0\].*a_km"):
        read_catalog(p)


def test_gtoc9_common_epoch():
    """123 objects brought to the latest epoch; a RAAN moves by its J2 secular rate times dt."""
    cat = read_gtoc9(GTOC9, j2=J2_CERF_PRINTED)
    assert len(cat) == 123
    raw = GTOC9.read_text().splitlines()[0].split()
    ep0, a, e, inc, raan = (float(raw[k]) for k in (1, 2, 3, 4, 5))
    ep_max = max(float(ln.split()[1]) for ln in GTOC9.read_text().splitlines() if ln.strip())
    expect = (raan + raan_rate(a, e, inc, MU_EARTH, R_EQ_EARTH, J2_CERF_PRINTED) * (ep_max - ep0) * 86400) % (2 * math.pi)
    assert cat[0].raan == pytest.approx(expect, abs=1e-12)
    assert cat[0].a == pytest.approx(a)


def test_gtoc9_malformed(tmp_path):
    p = tmp_path / "g.txt"
    p.write_text("0 21947.6 7165739.6 0.0014 1.70 5.42 0.51 3.22\n1 22167.2 7119482.4 abc 1.71 4.03 2.24 4.88\n")
    with pytest.raises(CaseFileError, match=r"line 2, field e"):
        read_gtoc9(p)


def test_tle_loads_and_brings_to_common_epoch():
    cat = read_catalog(TLE)
    assert len(cat) == 6 and cat[0].id == "SSO-SYNTH-1"
    assert 7000e3 < cat[0].a < 7200e3
    assert math.degrees(cat[0].inc) == pytest.approx(98.19, abs=1e-3)
    # the first TLE is 1.85 days older than the latest: its RAAN advanced by ~1.85 * 0.986 deg
    assert math.degrees(cat[0].raan) - 170.0 == pytest.approx(1.85 * 0.99, abs=0.05)


def test_tle_malformed(tmp_path):
    lines = TLE.read_text().splitlines()
    p = tmp_path / "bad.tle"
    p.write_text("\n".join(lines[:2] + ["3 garbage"]) + "\n")
    with pytest.raises(CaseFileError, match=r"line 2"):
        read_catalog(p)


def test_campaign_validation(table4):
    with pytest.raises(InvalidInputError, match="n_select"):
        campaign(table4, n_select=12, duration_days=365)
    with pytest.raises(InvalidInputError, match="a_max"):
        DebrisCampaign(catalog=table4, n_select=3, duration=1e7, a_min=7.2e6, a_max=7.1e6)
    with pytest.raises(InvalidInputError, match="ecc"):
        Debris(id="x", a=7e6, ecc=1.2, inc=1.7, raan=0.0)
    with pytest.raises(InvalidInputError, match="catalog.id"):
        campaign([table4[0], table4[0]], n_select=2, duration_days=10)
