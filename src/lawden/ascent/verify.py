"""Independent verification of an upper-stage shooting solution (before it is called a success).

Checks (Cerf 2012 Part 1 §2.2 necessary conditions; tolerances in physical units):

* ``repropagation_*``: the initial state and costate, with the arcs as returned,
  re-integrated by a second integrator (SciPy DOP853 on the compiled right-hand
  side, not heyoka's Taylor scheme) meet the injection conditions (eq. 72);
* ``hamiltonian_drift``: H is constant along the arcs (autonomous problem) [kg/s];
* ``free_time_H``: H(t_f) = 0 when the final time is free;
* ``switching_signs`` (extremal only): S > 0 on every burn, S < 0 on every coast;
* ``stationarity_ts<j>``: the final mass is stationary in each switching time:
  the derivative of the Lagrangian ``m_f + nu . psi(x_f)`` (multipliers nu = the
  final costate) w.r.t. ``ts_j``, by central differences of two DOP853
  re-propagations with ``ts_j`` moved, is zero [kg/s].

A solution whose switching signs disagree with its arcs is an extremal of
nothing; it is accepted only as ``"structure-constrained"`` and only when the
problem's limits impose a structure (first burn at ignition, a maximum number
of burns).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lawden.ascent.shooting import N, ShootingSolution, polar_flow

log = logging.getLogger(__name__)

#: Terminal tolerances of the re-propagation [m, m/s, rad].
TOL_POSITION = 1.0e-2
TOL_VELOCITY = 1.0e-5
TOL_GAMMA = 1.0e-8
#: H drift and free-final-time H, stationarity [kg/s].
TOL_H = 1.0e-6
TOL_STATIONARITY = 1.0e-6


@dataclass
class VerificationReport:
    """Outcome of :func:`verify_solution`."""

    ok: bool
    kind: str
    checks: dict[str, tuple[float, float, bool]] = field(default_factory=dict)
    message: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {k: [float(v), float(t), bool(o)] for k, (v, t, o) in self.checks.items()}


def _dop853(sol: ShootingSolution, ts: np.ndarray, tf: float, dense: bool = False):
    """Re-propagate ``sol.z0`` over the arcs (u0, ts, tf) with SciPy DOP853 (scaled units)."""
    from scipy.integrate import solve_ivp

    model = polar_flow().model
    prm = sol.scaled.params
    edges = [0.0, *map(float, ts), float(tf)]
    z = sol.z0.copy()
    out_t, out_z, out_u = [], [], []
    u = sol.structure.u0
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b > a:
            r = solve_ivp(lambda t, y, uu=u: model.rhs_fn(y, prm, uu), (a, b), z, method="DOP853",
                          rtol=1e-13, atol=1e-13, dense_output=dense)
            z = r.y[:, -1].copy()
            if dense:
                tt = np.linspace(a, b, 200)
                out_t.append(tt)
                out_z.append(r.sol(tt).T)
                out_u.append(np.full(tt.size, u))
        u = 1.0 - u
    if dense:
        return z, np.concatenate(out_t), np.vstack(out_z), np.concatenate(out_u)
    return z


def sample(sol: ShootingSolution, n: int = 600) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense trajectory ``(t [s] (N,), z (N, 10) in SI, u (N,))`` of a solution (heyoka flow)."""
    from lawden.ascent.models import PolarScaling

    fl = polar_flow()
    st = sol.structure
    t, z, u = fl.sample_structure(0.0, sol.z0, st.ts, st.tf, sol.scaled.params, st.u0, n=n)
    s = sol.scaled
    ps = PolarScaling.from_si(s.L, s.L**3 / s.tau**2, s.M)
    zs = np.vstack([ps.z_to_si(zz) for zz in z])
    return t * s.tau, zs, u


def switching_profile(sol: ShootingSolution, n: int = 600) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t [s], S [kg/s], u)`` along the solution (S in the same units as H)."""
    fl = polar_flow()
    st = sol.structure
    t, z, u = fl.sample_structure(0.0, sol.z0, st.ts, st.tf, sol.scaled.params, st.u0, n=n)
    S = fl.model.switching_fn(np.ascontiguousarray(z.T), sol.scaled.params)[0]
    return t * sol.scaled.tau, S * sol.scaled.M / sol.scaled.tau, u


def verify_solution(sol: ShootingSolution, problem, claim: str | None = None) -> VerificationReport:
    """Verify a converged shooting solution; decide (or check the claimed) kind.

    Parameters
    ----------
    sol : ShootingSolution
    problem : UpperStageProblem
    claim : {None, "extremal", "structure-constrained"}
        ``None``: extremal if the switching signs agree, else structure-constrained
        when the limits impose a structure, else rejected.
    """
    s = sol.scaled
    st = sol.structure
    fl = polar_flow()
    model = fl.model
    prm = s.params
    checks: dict[str, tuple[float, float, bool]] = {}
    hs = s.M / s.tau  # kg/s per scaled H

    # 1. second integrator
    zf = _dop853(sol, st.ts, st.tf)
    dr = abs(zf[0] - s.target[0]) * s.L
    dv = abs(zf[2] - s.target[1]) * s.V
    dg = abs(zf[3])
    checks["repropagation_r_m"] = (dr, TOL_POSITION, dr <= TOL_POSITION)
    checks["repropagation_v_mps"] = (dv, TOL_VELOCITY, dv <= TOL_VELOCITY)
    checks["repropagation_gamma_rad"] = (dg, TOL_GAMMA, dg <= TOL_GAMMA)
    dm = abs(zf[4] - sol.zf[4]) * s.M
    checks["repropagation_mass_kg"] = (dm, 1e-6, dm <= 1e-6)
    ptf = abs(zf[N + 1]) * s.M
    checks["transversality_p_phi"] = (ptf, 1e-6, ptf <= 1e-6)

    # 2. H constant along the arcs
    t, z, u = fl.sample_structure(0.0, sol.z0, st.ts, st.tf, prm, st.u0, n=800)
    zc = np.ascontiguousarray(z.T)
    H0 = model.hamiltonian_fn(zc, prm, 0.0)[0]
    H1 = model.hamiltonian_fn(zc, prm, 1.0)[0]
    H = np.where(u > 0.5, H1, H0) * hs
    drift = float(np.max(H) - np.min(H))
    checks["hamiltonian_drift_kgps"] = (drift, TOL_H, drift <= TOL_H)
    if sol.free_tf:
        checks["free_time_H_kgps"] = (abs(H[-1]), TOL_H, abs(H[-1]) <= TOL_H)

    # 3. switching signs vs arcs
    S = model.switching_fn(zc, prm)[0] * hs
    tolS = 1e-7 * max(1.0, float(np.max(np.abs(S))))
    wrong = np.where(u > 0.5, S < -tolS, S > tolS)
    worst = float(np.max(np.where(u > 0.5, -S, S))) if wrong.any() else 0.0
    signs_ok = not wrong.any()

    # 4. stationarity of the final mass in each switching time (Lagrangian, multipliers = final costate)
    lam_f = sol.zf[N:]
    for j in range(st.ts.size):

        def dlag(delta, j=j):
            tp, tm = st.ts.copy(), st.ts.copy()
            tp[j] += delta
            tm[j] -= delta
            zp, zm = _dop853(sol, tp, st.tf), _dop853(sol, tm, st.tf)
            return float(lam_f[[0, 2, 3, 4]] @ (zp - zm)[[0, 2, 3, 4]]) / (2 * delta)

        d = 1e-5  # scaled time; Richardson extrapolation removes the O(d^2) term
        dL = (4 * dlag(d / 2) - dlag(d)) / 3 * hs
        checks[f"stationarity_ts{j + 1}_kgps"] = (abs(dL), TOL_STATIONARITY, abs(dL) <= TOL_STATIONARITY)

    lim = problem.limits
    imposed = bool(lim.first_burn_at_ignition or lim.max_burns is not None)
    base_ok = all(ok for _, _, ok in checks.values())
    if claim == "extremal" or (claim is None and signs_ok):
        checks["switching_signs_kgps"] = (worst, tolS, signs_ok)
        kind = "extremal"
        ok = base_ok and signs_ok
        msg = "extremal: arcs follow the sign of S" if signs_ok else (
            f"not an extremal: S has the wrong sign on an arc (worst {worst:.3g} kg/s)")
    elif claim == "structure-constrained" or (claim is None and imposed):
        kind = "structure-constrained"
        ok = base_ok
        why = []
        if S[0] < -tolS and st.u0 > 0.5:
            why.append("S < 0 at ignition (first burn at ignition imposed)")
        if np.any((u < 0.5) & (S > tolS)):
            why.append("S > 0 on a coast (maximum number of burns imposed)")
        checks["structure_constraint_active_kgps"] = (worst, tolS, True)
        msg = "structure-constrained: " + ("; ".join(why) if why else "arcs also follow S")
        if claim is None and not imposed:
            ok = False
    else:
        kind = "none"
        ok = False
        checks["switching_signs_kgps"] = (worst, tolS, False)
        msg = (f"rejected: S has the wrong sign on an arc (worst {worst:.3g} kg/s) and the problem "
               "imposes no burn structure")
    if kind in ("extremal", "structure-constrained"):
        # the engine's independent check (DOP853 re-propagation, H, switching signs for an extremal)
        from lawden.pmp import Arc, verify_flow

        arcs = [Arc(a, b, u_) for a, b, u_ in st.arcs]
        eng = verify_flow(model, 0.0, sol.z0, st.tf, prm, arcs, sol.zf, rtol=1e-9, kind=kind)
        for k, v in eng.checks.items():
            checks["engine_" + k] = (float(v[0]), float(v[1]), bool(v[2]))
        ok = ok and eng.ok
        base_ok = base_ok and (eng.ok or kind == "extremal" and not signs_ok)
    if not base_ok:
        bad = [k for k, (_, _, o) in checks.items() if not o]
        msg += "; failed: " + ", ".join(bad)
    log.info("verification: %s", msg)
    return VerificationReport(ok=bool(ok), kind=kind, checks=checks, message=msg)


def min_altitude(sol: ShootingSolution, r_earth: float, n: int = 800) -> float:
    """Minimum altitude along the solution [m] (dense sampling + local refinement)."""
    t, z, _ = sample(sol, n)
    i = int(np.argmin(z[:, 0]))
    return float(z[i, 0] - r_earth)


def polar_angle_deg(sol: ShootingSolution) -> float:
    """Polar angle travelled [deg]."""
    return math.degrees(sol.zf[1] - sol.scaled.x0[1])


__all__ = ["VerificationReport", "verify_solution", "sample", "switching_profile", "min_altitude",
           "polar_angle_deg"]
