"""Dask distributed execution: a LocalCluster (2 worker processes, loopback) gives the serial rows.

Needs the ``[dask]`` extra (``dask[distributed]``, listed in the ``[test]`` extra).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from lawden.study import SerialExecutor, dask_executor, load_study, run_study

from .upper_stage_check import check_upper_stage_rows

distributed = pytest.importorskip("distributed", reason="dask[distributed] (the [dask] extra) is not installed")

MASS_TOL = 1e-6  # kg


@pytest.mark.slow
def test_local_cluster_rows_equal_serial_rows(study_file, tmp_path):
    s = load_study(study_file)
    ref = run_study(s, tmp_path / "serial.csv", SerialExecutor())
    with dask_executor(local_cluster=2) as ex:
        res = run_study(s, tmp_path / "dask.csv", ex)
    assert res.success and len(res.rows) == len(ref.rows) == 20
    assert all(r["worker"].startswith("tcp://127.0.0.1:") for r in res.rows)
    for a, b in zip(ref.rows, res.rows, strict=True):
        assert a["case"] == b["case"] and a["success"] == b["success"] and a["warm"] == b["warm"]
        assert b["final_mass_kg"] == pytest.approx(a["final_mass_kg"], abs=MASS_TOL)
        assert b["iterations"] == a["iterations"]


EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "study"


@pytest.mark.slow
def test_upper_stage_thrust_isp_sweep_on_local_cluster(tmp_path):
    """Issue 8: 20-case thrust x Isp sweep on a LocalCluster, every row against the serial solve."""
    s = load_study(EXAMPLES / "sso_thrust_isp.toml")
    assert s.n_cases == 20
    ref = run_study(s, tmp_path / "serial.csv", SerialExecutor())
    with dask_executor(local_cluster=2) as ex:
        res = run_study(s, tmp_path / "dask.csv", ex)
    check_upper_stage_rows(ref, res)
