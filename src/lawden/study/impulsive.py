"""Cheapest real case of the study layer: a Hohmann transfer with an optimal plane-change split.

Between two circular orbits of radii ``r1``, ``r2`` whose planes differ by ``dinc``,
a two-impulse Hohmann-type transfer turns the plane by ``alpha`` at the first burn
and by ``dinc - alpha`` at the second.  Each burn is a combined burn (law of
cosines, Curtis 2014 eq. 6.35; Cerf 2012 Part 2 eq. 7):

    dv1(alpha) = sqrt(v1^2 + vp^2 - 2 v1 vp cos(alpha))
    dv2(alpha) = sqrt(va^2 + v2^2 - 2 va v2 cos(dinc - alpha))

with ``v1, v2`` the circular speeds and ``vp, va`` the perigee and apogee speeds of
the transfer ellipse.  The optimal split minimizes ``dv1 + dv2`` over
``alpha in [0, dinc]`` (Curtis 2014 Example 6.13 treats the same split).  It is a
one-dimensional convex problem solved here by a safeguarded Newton iteration on
``d(dv)/d(alpha) = 0`` whose iteration count depends on the starting point: a
neighbouring case's split fraction is a better start than the cold guess
``alpha = 0``, which is what the study layer's warm starts are tested on.

Pure kernel: floats in SI (m, rad, m/s), no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lawden.errors import InvalidInputError, check_positive

#: Convergence of the split angle [rad] (1e-12 rad moves dv by far less than 1e-9 m/s).
ALPHA_TOL = 1e-12
MAX_ITER = 100


@dataclass(frozen=True)
class PlaneSplit:
    """Optimal split of a plane change over the two burns of a Hohmann transfer.

    Attributes
    ----------
    alpha : float
        Plane change done at the first burn [rad], in ``[0, dinc]``.
    dv1, dv2 : float
        Impulse magnitudes [m/s].
    tof : float
        Transfer duration, half the period of the transfer ellipse [s].
    iterations : int
        Newton iterations used.
    converged : bool
        The step fell below :data:`ALPHA_TOL` within :data:`MAX_ITER` iterations.
    """

    alpha: float
    dv1: float
    dv2: float
    tof: float
    iterations: int
    converged: bool

    @property
    def dv(self) -> float:
        """Total delta-v [m/s]."""
        return self.dv1 + self.dv2


def _speeds(r1: float, r2: float, mu: float) -> tuple[float, float, float, float]:
    at = 0.5 * (r1 + r2)
    return (math.sqrt(mu / r1), math.sqrt(mu * (2 / r1 - 1 / at)),
            math.sqrt(mu * (2 / r2 - 1 / at)), math.sqrt(mu / r2))


def split_dv(alpha: float, r1: float, r2: float, dinc: float, mu: float) -> tuple[float, float]:
    """Impulses ``(dv1, dv2)`` [m/s] for a first-burn plane change ``alpha`` [rad]."""
    v1, vp, va, v2 = _speeds(r1, r2, mu)
    dv1 = math.sqrt(max(v1 * v1 + vp * vp - 2 * v1 * vp * math.cos(alpha), 0.0))
    dv2 = math.sqrt(max(va * va + v2 * v2 - 2 * va * v2 * math.cos(dinc - alpha), 0.0))
    return dv1, dv2


def optimal_plane_split(
    r1: float, r2: float, dinc: float, mu: float, alpha0: float | None = None
) -> PlaneSplit:
    """Minimum-delta-v split of ``dinc`` over the two Hohmann burns.

    Parameters
    ----------
    r1, r2 : float
        Radii of the departure and arrival circular orbits [m].
    dinc : float
        Angle between the two orbit planes [rad], in ``[0, pi)``.
    mu : float
        Gravitational parameter [m^3/s^2].
    alpha0 : float, optional
        Starting split [rad] (a warm start); default 0 (all the plane change at the
        second burn, the classical rule for r2 >> r1).

    Returns
    -------
    PlaneSplit
    """
    check_positive("r1", r1, "m")
    check_positive("r2", r2, "m")
    check_positive("mu", mu, "m^3/s^2")
    if not 0.0 <= dinc < math.pi:
        raise InvalidInputError("dinc", dinc, "a plane change in [0, pi) rad")
    v1, vp, va, v2 = _speeds(r1, r2, mu)
    tof = math.pi * math.sqrt((0.5 * (r1 + r2)) ** 3 / mu)
    if dinc == 0.0:
        dv1, dv2 = split_dv(0.0, r1, r2, 0.0, mu)
        return PlaneSplit(0.0, dv1, dv2, tof, 0, True)
    b1, b2 = 2 * v1 * vp, 2 * va * v2
    a1, a2 = v1 * v1 + vp * vp, va * va + v2 * v2

    def derivs(alpha: float) -> tuple[float, float]:
        # g = sqrt(a - b cos x): g' = b sin x / (2 g), g'' = b cos x / (2 g) - b^2 sin^2 x / (4 g^3)
        beta = dinc - alpha
        g1 = math.sqrt(max(a1 - b1 * math.cos(alpha), 1e-300))
        g2 = math.sqrt(max(a2 - b2 * math.cos(beta), 1e-300))
        d1 = b1 * math.sin(alpha) / (2 * g1)
        d2 = b2 * math.sin(beta) / (2 * g2)
        h1 = b1 * math.cos(alpha) / (2 * g1) - b1 * b1 * math.sin(alpha) ** 2 / (4 * g1**3)
        h2 = b2 * math.cos(beta) / (2 * g2) - b2 * b2 * math.sin(beta) ** 2 / (4 * g2**3)
        return d1 - d2, h1 + h2

    lo, hi = 0.0, dinc
    # f' is increasing on [0, dinc] (f convex); an end point is optimal if f' does not change sign
    if derivs(lo)[0] >= 0.0:
        dv1, dv2 = split_dv(lo, r1, r2, dinc, mu)
        return PlaneSplit(lo, dv1, dv2, tof, 0, True)
    if derivs(hi)[0] <= 0.0:
        dv1, dv2 = split_dv(hi, r1, r2, dinc, mu)
        return PlaneSplit(hi, dv1, dv2, tof, 0, True)
    alpha = 0.0 if alpha0 is None else min(max(float(alpha0), lo), hi)
    converged = False
    it = 0
    while it < MAX_ITER:
        it += 1
        d, h = derivs(alpha)
        step = -d / h if h > 0 else math.inf
        if abs(step) < ALPHA_TOL:  # converged (also when started at the solution: step ~ 0)
            alpha = min(max(alpha + step, 0.0), dinc)
            converged = True
            break
        if d > 0:
            hi = alpha
        else:
            lo = alpha
        new = alpha + step
        if not lo < new < hi:  # Newton left the bracket: bisect (safeguard)
            new = 0.5 * (lo + hi)
        if abs(new - alpha) < ALPHA_TOL:
            alpha = new
            converged = True
            break
        alpha = new
    dv1, dv2 = split_dv(alpha, r1, r2, dinc, mu)
    return PlaneSplit(alpha, dv1, dv2, tof, it, converged)


__all__ = ["PlaneSplit", "optimal_plane_split", "split_dv", "ALPHA_TOL"]
