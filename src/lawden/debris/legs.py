"""Vectorized leg evaluation on a campaign's nodes: point costs and valid lower bounds.

A *leg* ``i -> j`` departing at date ``t`` and lasting ``T`` has a cost that depends only on the
drift RAAN rate it needs, ``r = rate_j + G(t)/T`` with ``G`` the RAAN gap in the chosen sense
(eq. 6 solved for the drift rate).  :class:`LegModel` evaluates that cost for arrays of
``(i, j, t, T)`` and gives rigorous lower bounds of it over boxes ``t in [t_lo, t_hi]``,
``T in [T_lo, T_hi]`` (used by the exact method, see docs/design/debris-exact.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lawden.debris.campaign import DebrisCampaign
from lawden.debris.transfer import TWO_PI, drift_transfer_dv, sma_for_rate


@dataclass
class LegModel:
    """Node arrays of a campaign and the drift-rate <-> cost maps of its ordered pairs.

    Parameters
    ----------
    campaign : DebrisCampaign
        The mission (its ``start`` node, if any, is node index ``N``).
    a_step : float
        Grid step [m] of the drift semi-major axis used by the lower bounds.
    """

    campaign: DebrisCampaign
    a_step: float = 100.0

    def __post_init__(self) -> None:
        c = self.campaign
        arr = c.arrays()
        self.a = arr["a"]
        self.ecc = arr["ecc"]
        self.inc = arr["inc"]
        self.raan = arr["raan"]
        self.rate = arr["rate"]
        self.mu, self.r_eq, self.j2 = c.mu, c.r_eq, c.j2
        self.a_min, self.a_max = c.a_min, c.a_max
        self.n_nodes = len(self.a)
        self._grid = None

    # -- point evaluation ----------------------------------------------------
    def gap(self, i, j, t, sense: int):
        """RAAN gap [rad] ``Omega_j(t) - Omega_i(t)`` modulo 2 pi in ``sense`` (+1 fwd, -1 bwd)."""
        d = self.raan[j] - self.raan[i] + (self.rate[j] - self.rate[i]) * t
        g = np.mod(d, TWO_PI)
        return g if sense > 0 else g - TWO_PI

    def drift_inc(self, i, j, sense: int):
        """Rule inclination (§3.8.2): forwards = drift below the target = ``max``; else ``min``."""
        return np.maximum(self.inc[i], self.inc[j]) if sense > 0 else np.minimum(self.inc[i], self.inc[j])

    def cost_at_rate(self, i, j, r, sense: int, inc_d=None):
        """Cost [m/s] and drift sma [m] of the leg ``i -> j`` on a drift of RAAN rate ``r`` [rad/s].

        ``inf`` / ``nan`` if the drift is outside the bounds or on the wrong side of the target
        (forwards needs ``a_d <= a_j``, backwards ``a_d >= a_j``).
        """
        if inc_d is None:
            inc_d = self.drift_inc(i, j, sense)
        a_d = sma_for_rate(r, inc_d, self.mu, self.r_eq, self.j2)
        aj = self.a[j]
        ok = np.isfinite(a_d) & (a_d >= self.a_min) & (a_d <= self.a_max)
        ok &= (a_d <= aj) if sense > 0 else (a_d >= aj)
        a_safe = np.where(ok, a_d, aj)
        dv = drift_transfer_dv(self.a[i], self.inc[i], aj, self.inc[j], a_safe, inc_d, self.mu)
        return np.where(ok, dv, np.inf), np.where(ok, a_d, np.nan)

    def cost(self, i, j, t, T, sense: int | None = None):
        """Cost [m/s] of leg ``i -> j`` departing at ``t`` [s] and lasting ``T`` [s] (arrays).

        Returns ``(dv, a_d, inc_d, sense)``; with ``sense=None`` the cheaper sense is chosen.
        """
        i = np.asarray(i)
        j = np.asarray(j)
        t = np.asarray(t, dtype=float)
        T = np.asarray(T, dtype=float)
        out = None
        for s in (+1, -1) if sense is None else (sense,):
            with np.errstate(divide="ignore", invalid="ignore"):
                r = self.rate[j] + self.gap(i, j, t, s) / T
            dv, a_d = self.cost_at_rate(i, j, r, s)
            inc_d = np.broadcast_to(self.drift_inc(i, j, s), np.shape(dv))
            if out is None:
                out = [dv, a_d, inc_d, np.full(np.shape(dv), s)]
            else:
                b = dv < out[0]
                out = [np.where(b, dv, out[0]), np.where(b, a_d, out[1]), np.where(b, inc_d, out[2]),
                       np.where(b, s, out[3])]
        return tuple(out)

    # -- lower bounds ----------------------------------------------------------
    def _ensure_grid(self, i, j):
        """Build (lazily, per ordered pair) the drift-cost grid and its sparse table of minima.

        Stored in float32, rounded down by 1e-3 m/s so that the stored values stay lower bounds.
        Returns the slot index array of the pairs ``(i, j)``.
        """
        n = self.n_nodes
        if self._grid is None:
            ag = np.arange(self.a_min, self.a_max + 0.5 * self.a_step, self.a_step)
            self._grid = {"ag": ag, "slot": np.full((n, n), -1, dtype=np.int64), "tables": {+1: None, -1: None}}
        G = self._grid
        ag = G["ag"]
        code = np.unique(np.asarray(i) * n + np.asarray(j))
        code = code[G["slot"].ravel()[code] < 0]
        if code.size:
            I, J = code // n, code % n
            start = 0 if G["tables"][+1] is None else G["tables"][+1][0].shape[0]
            for s in (+1, -1):
                inc_d = self.drift_inc(I, J, s)[:, None]
                f = drift_transfer_dv(self.a[I][:, None], self.inc[I][:, None], self.a[J][:, None],
                                      self.inc[J][:, None], ag[None, :], inc_d, self.mu)
                # Cellwise lower values: on cell [a_k, a_k+1] the cost is >= min(f_k, f_k+1) - L_k h/2
                # with L_k a local Lipschitz constant: 1.5 x the largest slope of the cell and its
                # two neighbours (the cost is a sum of four smooth burns whose slopes vary by a few
                # % over 3 grid steps; the kinks where a burn vanishes lie between cells of known
                # slopes).
                d = np.abs(np.diff(f, axis=-1)) / self.a_step
                dpad = np.concatenate([d[:, :1], d, d[:, -1:]], axis=-1)
                lk = 1.5 * np.maximum(np.maximum(dpad[:, :-2], dpad[:, 1:-1]), dpad[:, 2:])
                f = np.minimum(f[:, :-1], f[:, 1:]) - 0.5 * lk * self.a_step
                f = (f - 1e-3).astype(np.float32)
                levels = [f]
                k = 1
                while (1 << k) <= f.shape[-1]:
                    prev = levels[-1]
                    h = 1 << (k - 1)
                    levels.append(np.minimum(prev[:, :-h], prev[:, h:]))
                    k += 1
                old = G["tables"][s]
                G["tables"][s] = levels if old is None else [np.concatenate([a, b]) for a, b in zip(old, levels, strict=True)]
            G["slot"].ravel()[code] = start + np.arange(code.size)
        return G["slot"][np.asarray(i), np.asarray(j)]

    def _range_min(self, s, slot, lo_idx, hi_idx):
        """min of the grid cost over cells ``lo_idx..hi_idx`` (inclusive), vectorized."""
        levels = self._grid["tables"][s]
        length = hi_idx - lo_idx + 1
        k = np.floor(np.log2(np.maximum(length, 1))).astype(int)
        out = np.full(np.shape(lo_idx), np.inf)
        for kk in np.unique(k):
            m = k == kk
            lev = levels[kk]
            a1 = lev[slot[m], lo_idx[m]]
            a2 = lev[slot[m], hi_idx[m] - (1 << kk) + 1]
            out[m] = np.minimum(a1, a2)
        return out

    def lower_bound(self, i, j, t_lo, t_hi, T_lo, T_hi):
        """Valid lower bound [m/s] of the leg cost over the box ``t in [t_lo,t_hi]``, ``T in [T_lo,T_hi]``.

        The needed drift rate ``rate_j + G(t)/T`` is bilinear in ``(G, 1/T)`` and ``G`` is affine
        in ``t`` on each branch of the modulo, so its range over the box is spanned by the corners
        (each branch ``m`` of ``G = D(t) - 2 pi m`` met in the box is treated separately, clipped to
        the sense's range).  The rate range maps monotonically to an ``a_d`` interval (eq. 5
        inverted), where the cost is bounded below by the grid minimum minus ``L h / 2``
        (local Lipschitz constant ``L``, grid step ``h``).  ``inf`` if no feasible drift exists.
        """
        i, j, t_lo, t_hi, T_lo, T_hi = np.broadcast_arrays(
            np.asarray(i), np.asarray(j), np.asarray(t_lo, float), np.asarray(t_hi, float),
            np.asarray(T_lo, float), np.asarray(T_hi, float))
        slot = self._ensure_grid(i, j)
        ag = self._grid["ag"]
        T_lo = np.maximum(T_lo, 1.0)
        dr = self.rate[j] - self.rate[i]
        d_lo = self.raan[j] - self.raan[i] + dr * t_lo
        d_hi = self.raan[j] - self.raan[i] + dr * t_hi
        dmin = np.minimum(d_lo, d_hi)
        dmax = np.maximum(d_lo, d_hi)
        best = np.full(i.shape, np.inf)
        rj = self.rate[j]
        for s in (+1, -1):
            inc_d = self.drift_inc(i, j, s)
            # branches m with D - 2 pi m in the sense's range somewhere in [dmin, dmax]
            m_lo = np.floor(dmin / TWO_PI)
            m_hi = np.floor(dmax / TWO_PI)
            for dm in (0, 1):
                m = m_lo + dm
                valid = m <= m_hi
                if s > 0:  # G in [0, 2 pi)
                    g_lo = np.clip(dmin - TWO_PI * m, 0.0, TWO_PI)
                    g_hi = np.clip(dmax - TWO_PI * m, 0.0, TWO_PI)
                    r_lo = rj + g_lo / T_hi
                    r_hi = rj + g_hi / T_lo
                else:  # G in (-2 pi, 0]
                    g_lo = np.clip(dmin - TWO_PI * (m + 1), -TWO_PI, 0.0)
                    g_hi = np.clip(dmax - TWO_PI * (m + 1), -TWO_PI, 0.0)
                    r_lo = rj + g_lo / T_lo
                    r_hi = rj + g_hi / T_hi
                with np.errstate(divide="ignore", invalid="ignore"):
                    a_from = sma_for_rate(r_hi, inc_d, self.mu, self.r_eq, self.j2)  # smaller a
                    a_to = sma_for_rate(r_lo, inc_d, self.mu, self.r_eq, self.j2)
                a_from = np.where(np.isnan(a_from), -np.inf if s > 0 else np.inf, a_from)
                a_to = np.where(np.isnan(a_to), np.inf, a_to)  # rate -> 0+ : a -> inf
                if s > 0:
                    lo_a = np.maximum(a_from, self.a_min)
                    hi_a = np.minimum(np.minimum(a_to, self.a_max), self.a[j])
                else:
                    lo_a = np.maximum(np.maximum(a_from, self.a_min), self.a[j])
                    hi_a = np.minimum(a_to, self.a_max)
                feas = valid & (hi_a >= lo_a)
                if not feas.any():
                    continue
                ncell = len(ag) - 1
                lo_idx = np.clip(np.floor((lo_a - self.a_min) / self.a_step), 0, ncell - 1).astype(int)
                hi_idx = np.clip(np.ceil((hi_a - self.a_min) / self.a_step) - 1, 0, ncell - 1).astype(int)
                lo_idx = np.where(feas, lo_idx, 0)
                hi_idx = np.where(feas, np.maximum(hi_idx, lo_idx), 0)
                v = self._range_min(s, slot, lo_idx, hi_idx)
                best = np.where(feas, np.minimum(best, v), best)
        return np.maximum(best, 0.0)


__all__ = ["LegModel"]
