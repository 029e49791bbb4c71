"""``lawden sweep``: runs a study file, writes the CSV and the plot, resumes, exits 1 on failures."""

from __future__ import annotations

import typer
from typer.testing import CliRunner

from lawden.cli.sweep import sweep
from lawden.study import load_results

app = typer.Typer()
app.command("sweep")(sweep)


@app.callback()
def _root() -> None:
    """Test root (the lead registers ``sweep`` in lawden.cli)."""


def test_sweep_writes_rows_and_plot(study_file, tmp_path):
    out, png = tmp_path / "r.csv", tmp_path / "r.png"
    res = CliRunner().invoke(app, ["sweep", str(study_file), "--workers", "2", "--out", str(out), "--plot", str(png)])
    assert res.exit_code == 0, res.output
    assert "20 run now, 0 resumed, 0 failed" in res.output
    assert len(load_results(out)) == 20
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    res = CliRunner().invoke(app, ["sweep", str(study_file), "--serial", "--out", str(out)])
    assert res.exit_code == 0 and "0 run now, 20 resumed" in res.output


def test_sweep_exit_code_on_failed_cases(study_file, tmp_path):
    text = study_file.read_text().replace("values = [0, 7, 14, 21, 28.5]", "values = [0, 190]")
    study_file.write_text(text)
    res = CliRunner().invoke(app, ["sweep", str(study_file), "--serial", "--out", str(tmp_path / "r.csv")])
    assert res.exit_code == 1
    assert "4 failed" in res.output


def test_sweep_refuses_two_executors(study_file, tmp_path):
    res = CliRunner().invoke(app, ["sweep", str(study_file), "--serial", "--workers", "2"])
    assert res.exit_code != 0


def test_sweep_table_writes_the_catalog_transfer_table(tmp_path):
    from pathlib import Path

    import numpy as np

    from lawden.constants import DAY
    from lawden.debris.catalog import read_gtoc9
    from lawden.study import SerialExecutor, load_transfer_table, transfer_table

    cat = Path(__file__).resolve().parents[2] / "examples/debris/gtoc9/debris_data.txt"
    out = tmp_path / "t.csv"
    res = CliRunner().invoke(app, ["sweep", str(cat), "--table", "--objects", "6", "--date", "0", "--date", "30",
                                   "--serial", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "6 objects, 2 dates, 6 departures computed, 0 resumed" in res.output
    got = load_transfer_table(out)
    objs = read_gtoc9(cat)[:6]
    ref = load_transfer_table(transfer_table(objs, tmp_path / "ref.csv", dates=(0.0, 30 * DAY),
                                             executor=SerialExecutor()).path)
    assert got.dv.shape == (6, 6, 2) and np.allclose(got.dates, [0.0, 30 * DAY])
    np.testing.assert_array_equal(got.dv, ref.dv)  # m/s, the same pair costs (nan on the diagonal)
    np.testing.assert_array_equal(got.duration, ref.duration)
    res = CliRunner().invoke(app, ["sweep", str(cat), "--table", "--objects", "6", "--date", "0", "--date", "30",
                                   "--serial", "--out", str(out)])
    assert res.exit_code == 0 and "0 departures computed, 6 resumed" in res.output
