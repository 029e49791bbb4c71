"""Plots of a study: one line per value of the other parameters, contours over two parameters."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from lawden.errors import InvalidInputError  # noqa: E402
from lawden.plotting.study import plot_study  # noqa: E402
from lawden.study import SerialExecutor, load_study, run_study  # noqa: E402


@pytest.fixture
def rows(study_file, tmp_path):
    return run_study(load_study(study_file), tmp_path / "r.csv", SerialExecutor()).rows


def test_one_parameter_gives_one_line_per_other_value(rows):
    ax = plot_study(rows, "final_mass_kg", "isp")
    lines = ax.get_lines()
    assert len(lines) == 5  # one per plane change
    for ln in lines:  # each line is the final mass over the 4 Isp values, increasing (Tsiolkovsky)
        x, y = ln.get_data()
        assert list(x) == sorted(x) and len(x) == 4
        assert all(b > a for a, b in zip(y, y[1:], strict=False))
    assert ax.get_xlabel() == "isp [s]"


def test_two_parameters_and_file(rows, tmp_path):
    ax = plot_study(rows, "dv_total_m_s", "isp", "dinc", path=tmp_path / "p.png")
    assert ax.get_ylabel() == "dinc [deg]"
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"


def test_unknown_column_is_named(rows):
    with pytest.raises(InvalidInputError, match="thrust"):
        plot_study(rows, "final_mass_kg", "thrust")
