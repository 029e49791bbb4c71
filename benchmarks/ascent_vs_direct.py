"""lawden's indirect solver vs a direct collocation of the same problem, in the same run.

Cases: SSO at t_f = 3183.2 s (Cerf 2012 Table 8 row 1) and GEO at t_f = 18121.19 s
(Table 12 x1), both from scratch.  Indirect: ``lawden.ascent.solve.solve`` (route auto),
timed cold (first call, includes the Taylor integrator's JIT compilation) and warm.
Direct: ``lawden.ascent.direct.solve_direct``, Hermite-Simpson + IPOPT, with the arcs
as phases (at most two burns, any arc may collapse) from a straight-line guess, at two
mesh sizes; and for SSO also the structure-free throttle transcription (arcs detected)
refined into phases.  Terminal residuals are those of a re-propagation of each solution
(DOP853 for the direct one, the verifier's second integrator for the indirect one).

Run: ``.venv/bin/python benchmarks/ascent_vs_direct.py [--quick]``
"""

from __future__ import annotations

import argparse
import math
import time

from lawden.ascent.direct import solve_direct, structure_from_limits
from lawden.ascent.problem import UpperStageProblem

CASES = {
    "SSO t_f=3183.2 s": (UpperStageProblem.cerf2012_sso(final_time=3183.2), 100e3, 21294.18),
    "GEO t_f=18121.19 s": (UpperStageProblem.cerf2012_geo(final_time=13.61 + 17933.97 + 173.61), None, 6454.06),
}


def _indirect():
    try:
        from lawden.ascent.solve import solve
    except ImportError as exc:
        print(f"indirect solver lawden.ascent.solve.solve not available: {exc}")
        return None
    return solve


def _row(label, wall, mass, dr, dv, nflows, extra=""):
    print(f"  {label:<34} {wall:8.3f} s  m_f = {mass:10.4f} kg  |dr| = {dr:9.2e} m  |dv| = {dv:9.2e} m/s  "
          f"flows = {nflows}{extra}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="skip the structure-free throttle-mode solves")
    ap.add_argument("--repeat", type=int, default=3,
                    help="time every warm solve this many times and keep the fastest (both methods alike: "
                         "the machine is shared, the minimum is the least disturbed run)")
    args = ap.parse_args()
    solve = _indirect()
    for name, (problem, h_min, ref) in CASES.items():
        print(f"\n{name}  (reference {ref} kg)")
        t_ind = m_ind = None
        if solve is not None:
            for tag in ("cold", "warm"):
                wall = math.inf
                for _ in range(1 if tag == "cold" else max(1, args.repeat)):
                    t0 = time.perf_counter()
                    res = solve(problem)
                    wall = min(wall, time.perf_counter() - t0)
                chk = res.verification.get("checks", {})
                dr = chk.get("repropagation_r_m", [float("nan")])[0]
                dv = chk.get("repropagation_v_mps", [float("nan")])[0]
                _row(f"lawden indirect ({tag}, {res.route})", wall, res.final_mass_kg, dr, dv, res.nflows,
                     f"  success={res.success} kind={res.kind}")
                t_ind, m_ind = wall, res.final_mass_kg
        runs = [("direct phases N=100", dict(n_intervals=100, structure=structure_from_limits(2))),
                ("direct phases N=200", dict(n_intervals=200, structure=structure_from_limits(2)))]
        if not args.quick:
            runs.append(("direct throttle N=100 + refine", dict(n_intervals=100, refine=True)))
        for label, kw in runs:
            wall = math.inf
            for _ in range(max(1, args.repeat)):
                t0 = time.perf_counter()
                d = solve_direct(problem, min_altitude=h_min, **kw)
                wall = min(wall, time.perf_counter() - t0)
            _row(label, wall, d.final_mass, d.terminal_residual_r_m, d.terminal_residual_v_mps, d.nflows,
                 f"  IPOPT {d.ipopt_status} ({d.iterations} it, nfev={d.nfev})")
            arcs = ", ".join(f"{a['kind']} {a['end_s'] - a['start_s']:.2f} s" for a in d.arcs)
            print(f"  {'':<34} arcs: {arcs}; min altitude {d.min_altitude_km:.2f} km")
            for h in d.history:
                if h.get("stage") == "throttle":
                    print(f"  {'':<34} throttle stage: m_f = {h['final_mass_kg']:.3f} kg, {h['iterations']} it, "
                          f"{h['wall_time_s']:.1f} s, structure {h['structure']}")
            if t_ind is not None:
                print(f"  {'':<34} direct / warm indirect wall time = {wall / t_ind:6.1f}x;  "
                      f"|m_f(direct) - m_f(indirect)| = {abs(d.final_mass - m_ind):.4f} kg")


if __name__ == "__main__":
    main()
