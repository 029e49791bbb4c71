"""Flow of the smooth eps-law (0 < eps <= 1) with its three regimes separated by events.

f* (Gonzalo et al., eq. 18) is continuous, but its derivative jumps where S = +-eps.  Two
measured failure modes of integrating ``clamp((eps - S)/(2 eps), 0, 1)`` (heyoka ``relu``)
directly: (1) the Taylor integrator steps over a kink and the variational equations lose
accuracy by the step size times the jump (STM error of order 1 on Earth -> Mars); (2) an
event placed at the kink leaves the argument of ``relu`` at +-1e-16 and the next Taylor
step takes the wrong branch for a whole step (final state wrong by 1e-2).

Here the throttle is ``f = a + b (eps - S)/(2 eps)`` with the regime ``(a, b)`` in {(0, 0)
coast, (1, 0) full, (0, 1) interior} held in runtime parameters, switched at the terminal
events ``S -+ eps = 0`` (the sign of dS/dt decides the new regime).  The state is continuous
at a regime change, so the STM needs no jump.  (Workaround until the engine's Flow accepts
piecewise laws with extra event surfaces; see docs/design/lowthrust.md.)
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import heyoka as hy
import numpy as np

from lawden.lowthrust.system import CFunc

__all__ = ["SmoothFlow", "SmoothFlowResult", "regime_law"]

_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_TIME_LIMIT = hy.taylor_outcome.time_limit
_REG = {0: (0.0, 0.0), 1: (1.0, 0.0), 2: (0.0, 1.0)}  # coast, full, interior


def regime_law(S, eps, a_par, b_par):
    """f = a + b (eps - S) / (2 eps)."""
    return a_par + b_par * (eps - S) / (2.0 * eps)


@dataclass
class SmoothFlowResult:
    zf: np.ndarray
    kinks: np.ndarray
    stm: np.ndarray | None = None
    dzf_dtf: np.ndarray | None = None
    nsteps: int = 0
    success: bool = True
    message: str = ""
    regimes: list = field(default_factory=list)

    @property
    def switch_times(self) -> np.ndarray:
        return self.kinks


class _Compiled:
    def __init__(self, system, tol, stm):
        n = system.n
        x = system.variables
        _, _, lam, lam_m = system.symbols
        flip = {str(v): -v for v in [*lam, lam_m]}
        # Engine convention: p = -lam, H_max(x, p) = -H_min(x, -p).
        fsym = hy.make_vars("_fthr")
        Hmax = -hy.subs(system.hamiltonian_with(fsym), flip)
        S = hy.subs(system.switching, flip)
        law = regime_law(S, hy.par[3], hy.par[4], hy.par[5])
        k = n + 1
        grad = [hy.diff(Hmax, v) for v in x]
        rhs = grad[k:] + [-g for g in grad[:k]]
        rhs = [hy.subs(e, {"_fthr": law}) for e in rhs]
        self.rhs = rhs
        self.S = S
        sys = list(zip(x, rhs, strict=True))
        ev = [hy.t_event(S - hy.par[3]), hy.t_event(S + hy.par[3])]
        z0 = np.zeros(2 * k)
        z0[:n] = 1.0
        kw = dict(tol=tol, t_events=ev, pars=np.zeros(6))
        if stm:
            ta = hy.taylor_adaptive(hy.var_ode_sys(sys, list(x), order=1), z0, compact_mode=True, **kw)
        else:
            ta = hy.taylor_adaptive(sys, z0, **kw)
        self.ta = ta
        dS = [hy.diff(S, v) for v in x]
        self.cf = CFunc([*rhs, S, hy.sum([dS[i] * rhs[i] for i in range(2 * k)])], list(x))


class SmoothFlow:
    """Flow of the eps-smoothed problem (engine costate convention p = -lam).

    Parameters
    ----------
    system : PMPSystem
        Energy/fuel system (not bang-bang).
    tol : float
    stm : bool
    """

    def __init__(self, system, tol: float = 1e-12, stm: bool = False, max_kinks: int = 2000):
        self.system = system
        self.tol = float(tol)
        self.stm = bool(stm)
        self.max_kinks = int(max_kinks)
        self._n2 = system.dim

    def _c(self) -> _Compiled:
        key = (self.tol, self.stm)
        cache = _CACHE.setdefault(self.system, {})
        if key not in cache:
            cache[key] = _Compiled(self.system, self.tol, self.stm)
        return cache[key]

    def compile(self) -> None:
        self._c()

    def _eval(self, z, params, reg):
        c = self._c()
        p = np.r_[np.asarray(params, float)[:4], _REG[reg]]
        out = c.cf(z, p)
        n2 = self._n2
        return out[:n2], out[n2], out[n2 + 1]

    @staticmethod
    def _regime_of(S, eps, dS=0.0):
        if S > eps or (S == eps and dS > 0):
            return 0
        if S < -eps or (S == -eps and dS < 0):
            return 1
        return 2

    def __call__(self, t0, z0, tf, params) -> SmoothFlowResult:
        c = self._c()
        ta = c.ta
        n2 = self._n2
        params = np.asarray(params, float)[:4]
        eps = float(params[3])
        z0 = np.asarray(z0, float)
        _, S0, dS0 = self._eval(z0, params, 2)
        reg = self._regime_of(S0, eps, dS0)
        ta.time = float(t0)
        ta.state[:n2] = z0
        if self.stm:
            ta.state[n2:] = np.eye(n2).reshape(-1)
        ta.pars[:] = np.r_[params, _REG[reg]]
        ta.reset_cooldowns()
        kinks: list[float] = []
        regimes = [reg]
        nsteps = 0
        ok, msg = True, "reached tf"
        while True:
            oc, _, _, ns, *_ = ta.propagate_until(float(tf))
            nsteps += ns
            if oc == _TIME_LIMIT:
                break
            if int(oc) < 0:
                z = ta.state[:n2]
                _, S, dS = self._eval(z, params, 2)
                surface = -int(oc) - 1  # 0: S = eps, 1: S = -eps
                if surface == 0:
                    reg = 2 if dS < 0 else 0
                else:
                    reg = 1 if dS < 0 else 2
                ta.pars[4:6] = _REG[reg]
                kinks.append(ta.time)
                regimes.append(reg)
                if len(kinks) > self.max_kinks:
                    ok, msg = False, "too many throttle kinks"
                    break
                continue
            ok, msg = False, f"integration stopped at t = {ta.time}: {oc}"
            break
        zf = ta.state[:n2].copy()
        res = SmoothFlowResult(zf=zf, kinks=np.array(kinks), nsteps=nsteps, regimes=regimes,
                               success=ok and bool(np.all(np.isfinite(zf))), message=msg)
        res.dzf_dtf = self._eval(zf, params, reg)[0]
        if self.stm:
            res.stm = ta.state[n2:].reshape(n2, n2).copy()
        return res

    def sample(self, t0, z0, tf, params, n=400):
        """Dense output ``(t (N,), z (N, 2n+2), f (N,))`` on a uniform grid plus the kinks."""
        plain = SmoothFlow(self.system, self.tol, stm=False)
        res = plain(t0, z0, tf, params)
        grid = np.unique(np.concatenate([np.linspace(t0, tf, n), res.kinks]))
        c = plain._c()
        ta = c.ta
        params = np.asarray(params, float)[:4]
        Z = np.empty((grid.size, self._n2))
        Z[0] = z0
        ta.time = float(t0)
        ta.state[:] = np.asarray(z0, float)
        ta.pars[:] = np.r_[params, _REG[res.regimes[0]]]
        ta.reset_cooldowns()
        k = 0
        for i in range(1, grid.size):
            while True:
                oc, *_ = ta.propagate_until(float(grid[i]))
                if oc == _TIME_LIMIT:
                    break
                k += 1
                ta.pars[4:6] = _REG[res.regimes[min(k, len(res.regimes) - 1)]]
            Z[i] = ta.state
        f = np.array([self.system.evaluate(np.r_[z[: self._n2 // 2], -z[self._n2 // 2 :]],
                                           [*params, 0.0])[3] for z in Z])
        return grid, Z, f
