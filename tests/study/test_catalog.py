"""Catalog transfer tables: every ordered pair, any executor, resumable, reusable by the planner."""

from __future__ import annotations

import concurrent.futures as cf
import math
from pathlib import Path

import numpy as np
import pytest

from lawden.constants import DAY
from lawden.debris.catalog import read_gtoc9
from lawden.debris.transfer import leg_cost_for_duration
from lawden.study import SerialExecutor
from lawden.study.catalog import DriftPairCost, load_transfer_table, transfer_table

GTOC9 = str(Path(__file__).resolve().parents[2] / "examples/debris/gtoc9/debris_data.txt")
DATES = (0.0, 20 * DAY)


@pytest.fixture(scope="module")
def objects():
    return read_gtoc9(GTOC9)[:12]


def test_table_entries_are_the_cheapest_drift_leg(objects, tmp_path):
    cost = DriftPairCost()
    res = transfer_table(objects, tmp_path / "t.csv", cost, DATES, SerialExecutor())
    assert res.success and res.n_departures_run == 12
    tab = load_transfer_table(tmp_path / "t.csv")
    assert tab.ids == tuple(o.id for o in objects) and tab.dv.shape == (12, 12, 2)
    assert np.all(np.isnan(tab.dv[np.arange(12), np.arange(12)]))
    n_feasible = 0
    for i, a in enumerate(objects):
        for j, b in enumerate(objects):
            if i == j:
                continue
            for k, t in enumerate(DATES):
                # scalar evaluation, one duration at a time (no broadcasting)
                c = [float(leg_cost_for_duration(a.a, a.inc, a.raan, b.a, b.inc, b.raan, a.ecc, b.ecc, t, T,
                                                 mu=cost.mu, r_eq=cost.r_eq, j2=cost.j2,
                                                 a_min=cost.a_min, a_max=cost.a_max)[0]) for T in cost.durations]
                best = min(c)
                if math.isinf(best):
                    assert math.isinf(tab.dv[i, j, k]) and math.isnan(tab.duration[i, j, k])
                else:
                    n_feasible += 1
                    assert tab.dv[i, j, k] == pytest.approx(best, abs=1e-6)  # m/s (vectorized vs scalar round-off)
                    assert tab.duration[i, j, k] == cost.durations[int(np.argmin(c))]
    assert n_feasible > 50


def test_pool_table_equals_serial_table_and_resumes(objects, tmp_path):
    transfer_table(objects, tmp_path / "serial.csv", dates=DATES, executor=SerialExecutor())
    with cf.ProcessPoolExecutor(max_workers=2) as ex:
        res = transfer_table(objects, tmp_path / "pool.csv", dates=DATES, executor=ex)
    assert res.success
    a, b = load_transfer_table(tmp_path / "serial.csv"), load_transfer_table(tmp_path / "pool.csv")
    np.testing.assert_array_equal(a.dv, b.dv)
    np.testing.assert_array_equal(a.duration, b.duration)
    # cut the file inside the 5th departure's rows: 4 departures stay complete
    lines = (tmp_path / "serial.csv").read_text().splitlines(keepends=True)
    per_dep = 11 * len(DATES)
    (tmp_path / "serial.csv").write_text("".join(lines[: 1 + 4 * per_dep + 7]) + lines[1 + 4 * per_dep + 7][:10])
    again = transfer_table(objects, tmp_path / "serial.csv", dates=DATES, executor=SerialExecutor())
    assert again.success and again.n_departures_resumed == 4 and again.n_departures_run == 8
    c = load_transfer_table(tmp_path / "serial.csv")
    np.testing.assert_array_equal(a.dv, c.dv)
