"""Benchmark of the debris planner (issue 6).

Prints, in one run:
1. the wall-clock times of ``--method exact`` and ``--method thesis`` (and ``beam``) on the
   11-candidate example of Cerf 2012 (Table 4: 5 of 11, 365 days), through the CLI code path;
2. the beam method's result and time on the GTOC9 catalog (123 objects, 5 debris, one year);
3. the beam method's gap to the exact method on 10 random 12-candidate GTOC9 sub-catalogs
   (5 debris, one year; seed 2026), with the exact method's certificate status.

Run: ``.venv/bin/python benchmarks/debris.py`` (about 5 minutes on one core).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from lawden.debris import campaign, plan, read_catalog

ROOT = Path(__file__).resolve().parents[1]
TABLE4 = ROOT / "examples" / "debris" / "cerf2012_11.csv"
GTOC9 = Path(__file__).resolve().parents[1] / "examples/debris/gtoc9/debris_data.txt"


def main(n_sub: int = 10, seed: int = 2026) -> None:
    print("== Cerf 2012 Table 4: 5 of 11, 365 days, printed J2 ==")
    c = campaign(read_catalog(TABLE4), n_select=5, duration_days=365.0)
    times = {}
    for method in ("exact", "thesis", "beam"):
        t0 = time.perf_counter()
        r = plan(c, method=method)
        times[method] = time.perf_counter() - t0
        extra = f" lower bound {r.lower_bound_mps:.2f} gap {r.gap_mps:.2f} m/s" if method == "exact" else ""
        print(f"{method:>7}: {' -> '.join(r.path):<24} {r.total_dv_mps:8.2f} m/s {r.total_duration_days:7.2f} d "
              f"certified={r.certified_optimal} time {times[method]:6.2f} s{extra}")
    print(f"time ratio thesis/exact = {times['thesis'] / times['exact']:.2f}, beam/exact = "
          f"{times['beam'] / times['exact']:.2f}   (targets: exact <= 10 s, thesis <= 30 s)")

    if not GTOC9.is_file():
        print("GTOC9 catalog not found:", GTOC9)
        return
    g = read_catalog(GTOC9)
    print(f"\n== GTOC9 catalog ({len(g)} objects, common epoch = latest), 5 debris, 365 days ==")
    cg = campaign(g, n_select=5, duration_days=365.0)
    t0 = time.perf_counter()
    rb = plan(cg, method="beam")
    tb = time.perf_counter() - t0
    print(f"   beam: {' -> '.join(rb.path)}  {rb.total_dv_mps:.2f} m/s  {rb.total_duration_days:.1f} d  time {tb:.2f} s")

    print(f"\n== beam vs exact on {n_sub} random 12-candidate GTOC9 sub-catalogs (seed {seed}) ==")
    rng = np.random.default_rng(seed)
    gaps, tb_all, te_all, cert = [], [], [], 0
    for k in range(n_sub):
        idx = sorted(rng.choice(len(g), 12, replace=False).tolist())
        cs = campaign([g[q] for q in idx], n_select=5, duration_days=365.0)
        t0 = time.perf_counter()
        b = plan(cs, method="beam")
        tb_k = time.perf_counter() - t0
        t0 = time.perf_counter()
        e = plan(cs, method="exact", time_limit=120.0)
        te_k = time.perf_counter() - t0
        gap = 100.0 * (b.total_dv_mps - e.total_dv_mps) / e.total_dv_mps
        gap_lb = 100.0 * (b.total_dv_mps - e.lower_bound_mps) / e.lower_bound_mps
        gaps.append(gap)
        tb_all.append(tb_k)
        te_all.append(te_k)
        cert += int(e.certified_optimal)
        print(f"  #{k}: beam {b.total_dv_mps:8.2f}  exact {e.total_dv_mps:8.2f} (LB {e.lower_bound_mps:8.2f}, "
              f"certified={e.certified_optimal})  gap {gap:6.2f} % (<= {gap_lb:6.2f} % vs LB)  "
              f"times beam {tb_k:5.1f} s exact {te_k:5.1f} s")
        sys.stdout.flush()
    gaps = np.array(gaps)
    print(f"gap of beam to exact [%]: mean {gaps.mean():.2f}, median {np.median(gaps):.2f}, max {gaps.max():.2f}, "
          f"zero-gap {int(np.sum(gaps < 0.05))}/{n_sub}; exact certified {cert}/{n_sub}; "
          f"mean times beam {np.mean(tb_all):.1f} s, exact {np.mean(te_all):.1f} s")


if __name__ == "__main__":
    main()
