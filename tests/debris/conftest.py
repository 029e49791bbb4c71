"""Shared fixtures of the debris tests (Cerf 2012 Part 2, Table 4 campaign)."""

from pathlib import Path

import pytest

from lawden.constants import J2_CERF_PRINTED
from lawden.debris import campaign, read_catalog

ROOT = Path(__file__).resolve().parents[2]
TABLE4 = ROOT / "examples" / "debris" / "cerf2012_11.csv"
GTOC9 = Path(__file__).resolve().parents[2] / "examples/debris/gtoc9/debris_data.txt"
TLE = ROOT / "examples" / "debris" / "sso_synthetic.tle"


@pytest.fixture(scope="session")
def table4():
    return read_catalog(TABLE4)


@pytest.fixture(scope="session")
def cerf_campaign(table4):
    """5 of 11, 365 days, printed J2 = 1.086e-3, drift altitudes 400-1200 km (thesis §5.1)."""
    return campaign(table4, n_select=5, duration_days=365.0, j2=J2_CERF_PRINTED)
