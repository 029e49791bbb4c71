"""Transfer table of the GTOC9 catalog: cheapest drift transfer for every ordered pair and start date.

Run: python examples/study/gtoc9_table.py [OUT.csv] [--workers N]
The table is resumable (run again after an interruption) and is read back by
``lawden.study.catalog.load_transfer_table`` as arrays ``dv[i, j, k]``, ``duration[i, j, k]``.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
from pathlib import Path

import numpy as np

from lawden.constants import DAY
from lawden.debris.catalog import read_gtoc9
from lawden.study.catalog import load_transfer_table, transfer_table

GTOC9 = str(Path(__file__).resolve().parents[1] / "debris/gtoc9/debris_data.txt")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="gtoc9_table.csv")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--catalog", default=GTOC9)
    args = ap.parse_args()
    objects = read_gtoc9(args.catalog)
    dates = np.arange(0.0, 91.0, 30.0) * DAY  # a start every 30 days over 3 months
    with cf.ProcessPoolExecutor(max_workers=args.workers) as ex:
        res = transfer_table(objects, args.out, dates=dates, executor=ex)
    print(res.summary())
    tab = load_transfer_table(args.out, ids=[o.id for o in objects])
    ok = np.isfinite(tab.dv)
    print(f"{ok.sum()} feasible entries of {tab.dv.size - len(tab.ids) * len(tab.dates)}; "
          f"median cost {np.median(tab.dv[ok]):.1f} m/s, cheapest {tab.dv[ok].min():.1f} m/s")


if __name__ == "__main__":
    main()
