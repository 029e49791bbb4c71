"""Shared study fixtures: a small LEO -> GEO study on the cheap impulsive runner."""

from __future__ import annotations

import textwrap

import pytest

STUDY_TOML = textwrap.dedent(
    """
    [study]
    name = "leo-geo"
    application = "impulsive"
    sampling = "grid"
    figures = ["final_mass_kg", "dv_total_m_s", "split_deg", "iterations"]
    chain = 5

    [base]
    m0 = { value = 10, unit = "t" }
    altitude1 = { value = 300, unit = "km" }
    altitude2 = { value = 35786, unit = "km" }

    [[parameter]]
    name = "isp"
    unit = "s"
    low = 300
    high = 460
    n = 4

    [[parameter]]
    name = "dinc"
    unit = "deg"
    values = [0, 7, 14, 21, 28.5]
    """
)


@pytest.fixture
def study_file(tmp_path):
    p = tmp_path / "study.toml"
    p.write_text(STUDY_TOML)
    return p
