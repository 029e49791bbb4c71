"""Lambert's problem through :func:`lamberthub.izzo2015` (Izzo 2015), SI units.

A thin wrapper that checks its input, names the branches and converts
lamberthub's exceptions into lawden's.  The solver itself is Izzo's (2015)
Householder iteration on Lancaster-Blanchard's universal variable ``x``, as
implemented by lamberthub (inherited from poliastro).

Notes
-----
lamberthub compiles its kernels with numba on first use (no on-disk cache).
The first call of a process therefore pays the JIT compilation: measured
5.4 s on an idle core of the 2-core build machine and up to 15 s when the machine is
loaded (plus 0.5 s to import lamberthub and numba); every later call takes about
0.2 ms.  Batch work should solve many problems per process (e.g. one worker process per
core in a sweep), not one problem per process.  The wrapper always passes the same
argument types (float64 arrays, float, int, bool) so that numba compiles one
specialisation only.

References
----------
Izzo, D. (2015). Revisiting Lambert's problem. *Celestial Mechanics and Dynamical
Astronomy*, 121(1), 1-15.
Curtis, H. D. (2014). *Orbital Mechanics for Engineering Students*, 3rd ed., §5.3,
Algorithm 5.2, Example 5.2.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from lawden.errors import InvalidInputError, LawdenError, check_positive

log = logging.getLogger(__name__)

#: Smallest ``|sin(transfer angle)|`` accepted: below it the transfer plane is undefined.
COLLINEAR_SIN_TOL = 1e-10
#: Tolerances passed to Izzo's Householder iteration on ``x`` (dimensionless).
_X_ATOL = 1e-12
_X_RTOL = 1e-12
_MAXITER = 35

Branch = Literal["low", "high"]


class LambertConvergenceError(LawdenError, RuntimeError):
    """Izzo's iteration did not converge (never observed away from degenerate geometry)."""


@dataclass(frozen=True)
class LambertBranch:
    """One solution of Lambert's problem.

    Attributes
    ----------
    revs : int
        Number of complete revolutions (``>= 0``).
    branch : str or None
        ``"low"`` or ``"high"`` for ``revs >= 1`` (lamberthub's ``low_path``), ``None`` for
        ``revs == 0`` (single solution).
    v1, v2 : ndarray, shape (3,)
        Velocities at departure and arrival [m/s].
    """

    revs: int
    branch: str | None
    v1: np.ndarray
    v2: np.ndarray


def _vector3(name: str, value: ArrayLike) -> np.ndarray:
    try:
        x = np.array(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(name, value, "a position vector of 3 finite numbers in m") from None
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise InvalidInputError(name, value, "a position vector of 3 finite numbers in m")
    if not np.linalg.norm(x) > 0.0:
        raise InvalidInputError(name, value, "a nonzero position vector in m")
    return np.ascontiguousarray(x)


def _lambert_iv(r1, r2, tof, mu, revs):
    """Validate and convert the input of :func:`lambert` (SciPy-style ``_xxx_iv`` helper)."""
    r1 = _vector3("r1", r1)
    r2 = _vector3("r2", r2)
    tof = check_positive("tof", tof, "s")
    mu = check_positive("mu", mu, "m^3/s^2")
    if isinstance(revs, bool) or not isinstance(revs, int | np.integer) or revs < 0:
        raise InvalidInputError("revs", revs, "a non-negative integer number of revolutions")
    s = np.linalg.norm(np.cross(r1, r2)) / (np.linalg.norm(r1) * np.linalg.norm(r2))
    if s < COLLINEAR_SIN_TOL:
        raise InvalidInputError(
            "r2",
            r2.tolist(),
            "a position not collinear with r1 (transfer angle 0 or 180 deg "
            "leaves the transfer plane undefined)",
        )
    return r1, r2, tof, mu, int(revs)


def _izzo(r1, r2, tof, mu, revs, prograde, low_path):
    from lamberthub import izzo2015  # lazy: importing numba costs ~0.5 s

    try:
        v1, v2 = izzo2015(
            mu, r1, r2, tof, revs, bool(prograde), bool(low_path), _MAXITER, _X_ATOL, _X_RTOL
        )
    except ValueError:
        raise InvalidInputError(
            "revs",
            revs,
            "a number of revolutions feasible for this time of flight "
            "(the minimum-time multi-revolution transfer is longer than tof)",
        ) from None
    except (RuntimeError, AssertionError) as exc:
        raise LambertConvergenceError(f"izzo2015 failed: {exc}") from exc
    return np.asarray(v1, dtype=float), np.asarray(v2, dtype=float)


def lambert(
    r1: ArrayLike,
    r2: ArrayLike,
    tof: float,
    mu: float,
    *,
    prograde: bool = True,
    revs: int = 0,
    branch: Branch = "low",
) -> tuple[np.ndarray, np.ndarray]:
    """Solve Lambert's problem: the Keplerian arc from ``r1`` to ``r2`` in time ``tof``.

    Parameters
    ----------
    r1, r2 : array_like, shape (3,)
        Departure and arrival positions [m], not collinear.
    tof : float
        Time of flight [s], ``> 0``.
    mu : float
        Gravitational parameter [m^3/s^2].
    prograde : bool, optional
        ``True`` for the transfer whose angular momentum has a positive z component
        (transfer angle below 180 deg when ``(r1 x r2)_z > 0``), ``False`` for the other
        one.  This is lamberthub's convention; it is ill-defined for transfer planes that
        contain the z axis.
    revs : int, optional
        Number of complete revolutions ``M >= 0``.
    branch : {"low", "high"}, optional
        For ``revs >= 1``, which of the two solutions: ``"low"`` is lamberthub's
        ``low_path=True`` (the larger root in Izzo's ``x``; in the tests, prograde and
        retrograde, it is the solution with the larger semi-major axis), ``"high"`` the
        other one.
        Ignored for ``revs == 0``.

    Returns
    -------
    v1, v2 : ndarray, shape (3,)
        Velocities at ``r1`` and ``r2`` [m/s].

    Raises
    ------
    InvalidInputError
        Non-finite or wrongly shaped vectors, non-positive ``tof`` or ``mu``, collinear
        positions, a negative or infeasible ``revs``, an unknown ``branch``.
    LambertConvergenceError
        Izzo's iteration did not converge.

    Notes
    -----
    The first call in a process triggers numba's JIT compilation of lamberthub (5 to 15 s,
    see the module notes); later calls take about 0.2 ms.

    Examples
    --------
    Curtis (2014), Example 5.2: ``v1 = (-5.9925, 1.9254, 3.2456)`` km/s.

    >>> import numpy as np
    >>> v1, v2 = lambert([5.0e6, 1.0e7, 2.1e6], [-1.46e7, 2.5e6, 7.0e6], 3600.0, 3.986e14)
    >>> np.round(v1 / 1e3, 4).tolist()
    [-5.9925, 1.9254, 3.2456]
    """
    if branch not in ("low", "high"):
        raise InvalidInputError("branch", branch, "'low' or 'high'")
    r1, r2, tof, mu, revs = _lambert_iv(r1, r2, tof, mu, revs)
    return _izzo(r1, r2, tof, mu, revs, prograde, branch == "low")


def lambert_all(
    r1: ArrayLike,
    r2: ArrayLike,
    tof: float,
    mu: float,
    max_revs: int,
    *,
    prograde: bool = True,
) -> list[LambertBranch]:
    """Every solution of Lambert's problem with at most ``max_revs`` revolutions.

    Parameters
    ----------
    r1, r2 : array_like, shape (3,)
        Departure and arrival positions [m].
    tof : float
        Time of flight [s].
    mu : float
        Gravitational parameter [m^3/s^2].
    max_revs : int
        Largest number of complete revolutions to try (``>= 0``); revolution counts that
        are infeasible for ``tof`` are skipped.
    prograde : bool, optional
        Direction of motion, see :func:`lambert`.

    Returns
    -------
    list of LambertBranch
        The single-revolution solution first, then for each feasible ``M = 1..max_revs``
        the ``"low"`` and the ``"high"`` branch (``1 + 2 M_feasible`` entries).
    """
    if isinstance(max_revs, bool) or not isinstance(max_revs, int | np.integer) or max_revs < 0:
        raise InvalidInputError("max_revs", max_revs, "a non-negative integer")
    r1, r2, tof, mu, _ = _lambert_iv(r1, r2, tof, mu, 0)
    out = [LambertBranch(0, None, *_izzo(r1, r2, tof, mu, 0, prograde, True))]
    for m in range(1, int(max_revs) + 1):
        try:
            for name in ("low", "high"):
                out.append(
                    LambertBranch(m, name, *_izzo(r1, r2, tof, mu, m, prograde, name == "low"))
                )
        except InvalidInputError:
            log.debug("lambert_all: no %d-revolution solution for tof = %g s", m, tof)
            break
    return out


__all__ = ["lambert", "lambert_all", "LambertBranch", "LambertConvergenceError"]
