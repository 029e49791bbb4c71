"""Two-body (Kepler) propagation with universal variables, SI units.

The universal Kepler equation is solved for the universal anomaly ``chi`` by
Laguerre-Conway iteration (robust where Newton cycles; Conway 1986) and the
state is mapped with the Lagrange coefficients ``f, g, fdot, gdot``.  Internally
the problem is scaled by the length ``|r0|`` and the time ``sqrt(|r0|^3/mu)``, so
that ``mu = 1`` and every quantity is O(1) (see docs/design/units-and-scaling.md).

References
----------
Vallado, D. A. (2013). *Fundamentals of Astrodynamics and Applications*, 4th ed.,
Algorithm 8 (KEPLER), §2.3.
Curtis, H. D. (2014). *Orbital Mechanics for Engineering Students*, 3rd ed.,
Algorithms 3.3 and 3.4, Example 3.7.
Conway, B. A. (1986). An improved algorithm due to Laguerre for the solution of
Kepler's equation. *Celestial Mechanics*, 39, 199-211.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from lawden.errors import InvalidInputError, LawdenError, check_finite, check_positive

_TOL = 1e-14  # on the scaled universal anomaly
_NEAR = 1e-8  # below this step, take two more steps and stop
_MAXITER = 60
_LAGUERRE_N = 5.0


class KeplerConvergenceError(LawdenError, RuntimeError):
    """The universal Kepler equation did not converge (not observed in the tests)."""


def stumpff_c(z: float) -> float:
    """Stumpff function ``C(z) = (1 - cos sqrt z)/z`` (hyperbolic form for ``z < 0``).

    Written ``2 sin^2(sqrt(z)/2) / z`` to avoid the cancellation of ``1 - cos``.
    """
    if z > 0.0:
        return 2.0 * math.sin(0.5 * math.sqrt(z)) ** 2 / z
    if z < 0.0:
        return 2.0 * math.sinh(0.5 * math.sqrt(-z)) ** 2 / (-z)
    return 0.5


def stumpff_s(z: float) -> float:
    """Stumpff function ``S(z) = (sqrt z - sin sqrt z)/z^(3/2)`` (series for ``|z| < 0.1``)."""
    if z > 0.1:
        s = math.sqrt(z)
        return (s - math.sin(s)) / s**3
    if z < -0.1:
        s = math.sqrt(-z)
        return (math.sinh(s) - s) / s**3
    # S(z) = sum_k (-z)^k / (2k+3)!, truncation error < 0.1^9 / 21! ~ 2e-29
    total, term = 0.0, 1.0 / 6.0
    for k in range(9):
        total += term
        term *= -z / ((2 * k + 4) * (2 * k + 5))
    return total


def _state_iv(r0, v0):
    r0 = np.asarray(r0, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    if r0.shape != (3,) or not np.all(np.isfinite(r0)) or not np.linalg.norm(r0) > 0:
        raise InvalidInputError(
            "r0", r0.tolist(), "a nonzero position vector of 3 finite numbers in m"
        )
    if v0.shape != (3,) or not np.all(np.isfinite(v0)):
        raise InvalidInputError("v0", v0.tolist(), "a velocity vector of 3 finite numbers in m/s")
    return r0, v0


def _solve_chi(dt, r0n, sigma0, alpha):
    """Solve the scaled universal Kepler equation ``F(chi) = 0`` (``mu = 1``).

    ``F = sigma0 chi^2 C + (1 - alpha r0) chi^3 S + r0 chi - dt`` (Curtis 2014
    §3.7, Vallado 2013 Algorithm 8), ``F' = r(chi)``, ``F'' = sigma0 (1 - z C) + (1 - alpha r0) chi (1 - z S)``.
    """
    # Initial guess (Vallado Algorithm 8): elliptic chi = alpha dt; hyperbolic log formula.
    if alpha > 1e-6:
        chi = dt * alpha
    elif alpha < -1e-6:
        a = 1.0 / alpha
        sgn = 1.0 if dt >= 0 else -1.0
        num = -2.0 * alpha * dt
        den = sigma0 + sgn * math.sqrt(-a) * (1.0 - r0n * alpha)
        arg = num / den if den != 0 else 0.0
        chi = sgn * math.sqrt(-a) * math.log(arg) if arg > 0 else dt / r0n
    else:
        chi = dt / r0n
    n = _LAGUERRE_N
    polish = -1  # Laguerre steps left once near the root
    for _ in range(_MAXITER):
        z = alpha * chi * chi
        c = stumpff_c(z)
        s = stumpff_s(z)
        f = sigma0 * chi * chi * c + (1.0 - alpha * r0n) * chi**3 * s + r0n * chi - dt
        fp = sigma0 * chi * (1.0 - z * s) + (1.0 - alpha * r0n) * chi * chi * c + r0n
        fpp = sigma0 * (1.0 - z * c) + (1.0 - alpha * r0n) * chi * (1.0 - z * s)
        disc = abs((n - 1.0) ** 2 * fp * fp - n * (n - 1.0) * f * fpp)
        den = fp + math.copysign(math.sqrt(disc), fp)
        delta = n * f / den
        chi -= delta
        if abs(delta) <= _TOL * max(1.0, abs(chi)) or polish == 0:
            return chi
        if polish > 0:
            polish -= 1
        elif abs(delta) <= _NEAR * max(1.0, abs(chi)):
            # cubic convergence: two more steps reach round-off, which for strongly
            # hyperbolic arcs (large |z|) can stay above _TOL
            polish = 1
    raise KeplerConvergenceError(
        f"universal Kepler equation: no convergence after {_MAXITER} iterations"
    )


def propagate(r0: ArrayLike, v0: ArrayLike, dt: float, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """Propagate a two-body state by ``dt`` (universal variables; elliptic, parabolic, hyperbolic).

    Parameters
    ----------
    r0 : array_like, shape (3,)
        Initial position [m], nonzero.
    v0 : array_like, shape (3,)
        Initial velocity [m/s].
    dt : float
        Time step [s], any sign (negative propagates backwards).
    mu : float
        Gravitational parameter [m^3/s^2].

    Returns
    -------
    r, v : ndarray, shape (3,)
        Position [m] and velocity [m/s] at ``t0 + dt``.

    Notes
    -----
    For elliptic orbits ``dt`` is first reduced modulo the period (exact), so that long
    propagations keep the Stumpff arguments small.  Accuracy is set by the universal
    anomaly tolerance (1e-14, scaled).  One period taken in 7 unequal steps returns to
    the start to 7e-9 m (circular LEO), 3e-8 m (e ~ 0.3) and 4e-6 m (e ~ 0.8)
    (tests/orbits/test_orbits_kepler.py).  Against DOP853 at rtol 1e-13, over 3000 random
    Lambert arcs: relative error <= 4.5e-12 on elliptic arcs; hyperbolic arcs lose accuracy
    when ``r/|a|`` is large (cancellation in the Stumpff terms): 1e-10 at 120 km/s and
    1e-8 at 210 km/s near the Earth, far outside orbital use.

    Examples
    --------
    Curtis (2014), Example 3.7: ``r = (-3297.8, 7413.4)`` km after one hour.

    >>> r, v = propagate([7.0e6, -12.124e6, 0.0], [2667.9, 4621.0, 0.0], 3600.0, 3.986e14)
    >>> (r / 1e3).round(1).tolist()
    [-3297.8, 7413.4, 0.0]
    """
    r0, v0 = _state_iv(r0, v0)
    dt = check_finite("dt", dt, "s")
    mu = check_positive("mu", mu, "m^3/s^2")
    # Scaling: length L = |r0|, time T = sqrt(L^3/mu), velocity L/T.
    L = float(np.linalg.norm(r0))
    T = math.sqrt(L**3 / mu)
    V = L / T
    rs = r0 / L
    vs = v0 / V
    tau = dt / T
    r0n = 1.0
    sigma0 = float(rs @ vs)
    alpha = 2.0 / r0n - float(vs @ vs)  # 1/a in units of L
    if alpha > 1e-9:
        period = 2.0 * math.pi / alpha**1.5
        tau = math.fmod(tau, period)
    if tau == 0.0:
        return r0.copy(), v0.copy()
    chi = _solve_chi(tau, r0n, sigma0, alpha)
    z = alpha * chi * chi
    c = stumpff_c(z)
    s = stumpff_s(z)
    # Lagrange coefficients (Curtis eq. 3.69, mu = 1).
    f = 1.0 - chi * chi / r0n * c
    g = tau - chi**3 * s
    r = f * rs + g * vs
    rn = float(np.linalg.norm(r))
    fdot = chi / (rn * r0n) * (z * s - 1.0)
    gdot = 1.0 - chi * chi / rn * c
    v = fdot * rs + gdot * vs
    return r * L, v * V


__all__ = ["propagate", "stumpff_c", "stumpff_s", "KeplerConvergenceError"]
