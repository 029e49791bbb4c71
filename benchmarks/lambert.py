"""Lambert solvers, cold and warm: lawden's pure-Python izzo2015 vs lamberthub (numba).

Each measurement runs in a fresh interpreter (``python -c``), as the CLI and every pytest-xdist
worker do.  Printed per back-end, through the public API ``lawden.orbits.lambert.lambert``
(input checks included) and for the bare kernels (``lawden.orbits.izzo.izzo2015``,
``lamberthub.izzo2015``):

* cold: time to import the module and finish the first solve (numba compiles there), and
  the wall time from launching the subprocess to the end of its first solve (interpreter
  start, numpy and lawden imports included: what a CLI call or a pytest worker pays);
* warm: per-call time of further solves (a 0-revolution transfer, Curtis Ex. 5.2, and the
  high branch of a 2-revolution one), best of 5 batches;

then the ratios lamberthub / lawden.

Run: ``.venv/bin/python benchmarks/lambert.py [--repeat N]`` (N fresh processes per
back-end for the cold figures, default 2; each lamberthub one takes 5-20 s).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
mode = sys.argv[1]
import numpy as np
t_np = time.perf_counter()
if mode == "api-izzo" or mode == "api-lamberthub":
    from lawden.orbits.lambert import lambert
    method = mode.split("-")[1]
    method = "izzo2015" if method == "izzo" else "lamberthub"
    def solve(r1, r2, tof, mu, revs, low):
        return lambert(r1, r2, tof, mu, revs=revs, branch="low" if low else "high", method=method)
elif mode == "kernel-izzo":
    from lawden.orbits.izzo import izzo2015
    def solve(r1, r2, tof, mu, revs, low):
        return izzo2015(r1, r2, tof, mu, revs, True, low)
elif mode == "kernel-lamberthub":
    from lamberthub import izzo2015
    def solve(r1, r2, tof, mu, revs, low):
        return izzo2015(mu, r1, r2, tof, revs, True, low, 35, 1e-12, 1e-12)
t_import = time.perf_counter()
r1 = np.array([5.0e6, 1.0e7, 2.1e6]); r2 = np.array([-1.46e7, 2.5e6, 7.0e6])
ra = np.array([7.0e6, 1.0e5, 3.0e5]); rb = np.array([-2.0e6, 8.0e6, 5.0e5])
mu = 3.986e14
solve(r1, r2, 3600.0, mu, 0, True)
t_first = time.perf_counter()
wall_first = time.time() - float(sys.argv[2])
solve(ra, rb, 40000.0, mu, 2, False)
t_second = time.perf_counter()

def per_call(fn, n):
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t) / n)
    return best

warm0 = per_call(lambda: solve(r1, r2, 3600.0, mu, 0, True), 2000)
warm2 = per_call(lambda: solve(ra, rb, 40000.0, mu, 2, False), 2000)
print(json.dumps(dict(import_s=t_import - t_np, first_s=t_first - t_import,
                      cold_s=t_first - t_np, second_s=t_second - t_first, wall_s=wall_first,
                      warm0_s=warm0, warm2_s=warm2)))
"""

MODES = ["api-izzo", "api-lamberthub", "kernel-izzo", "kernel-lamberthub"]


def run(mode: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", CHILD, mode, repr(time.time())],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="fresh processes per back-end")
    args = ap.parse_args()
    res = {m: [run(m) for _ in range(args.repeat)] for m in MODES}

    def med(mode, key):
        return statistics.median(r[key] for r in res[mode])

    print(
        f"Lambert cold/warm, {args.repeat} fresh process(es) each, median  (python {sys.version.split()[0]})"
    )
    hdr = f"{'back-end':<20}{'import':>10}{'1st solve':>11}{'cold':>10}{'launch->1st':>12}{'warm M=0':>11}{'warm M=2':>11}"
    print(hdr)
    print("-" * len(hdr))
    for m in MODES:
        print(
            f"{m:<20}{med(m, 'import_s'):>9.3f}s{med(m, 'first_s'):>10.4f}s{med(m, 'cold_s'):>9.3f}s"
            f"{med(m, 'wall_s'):>11.2f}s{med(m, 'warm0_s') * 1e6:>9.1f}us{med(m, 'warm2_s') * 1e6:>9.1f}us"
        )
    print()
    for kind in ("api", "kernel"):
        a, b = f"{kind}-lamberthub", f"{kind}-izzo"
        print(
            f"{kind:<7} lamberthub / lawden izzo2015:  cold x{med(a, 'cold_s') / med(b, 'cold_s'):.0f}"
            f"  (launch to 1st solve x{med(a, 'wall_s') / med(b, 'wall_s'):.1f}),"
            f"  warm M=0 x{med(a, 'warm0_s') / med(b, 'warm0_s'):.2f},"
            f"  warm M=2 x{med(a, 'warm2_s') / med(b, 'warm2_s'):.2f}"
        )
    print("(cold = import of the solver module + first solve; numpy import excluded, both need it)")


if __name__ == "__main__":
    main()
