"""Continuation drivers over warm starts.

* :func:`continuation`: discrete steps on a scalar parameter from ``p0`` to
  ``p1``, halving the step on failure and growing it on success (Cerf 2012,
  Part 1 §4.6); each step is a full solve warm-started from the last good one.
* :func:`pc_continuation`: predictor-corrector along the zero path of
  ``F(y, p) = 0`` (pseudo-arclength): the tangent of ``[F_y F_p]`` predicts, a
  Newton corrector on ``[F; t.(w - w_pred)] = 0`` corrects.  It follows the path
  through its corners (where the arc structure changes and the Jacobian jumps),
  as in the thesis' Fig. 7.

Both record one history row per attempted step and stop with the last good
solution and a clear status when they cannot go on.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lawden.errors import InvalidInputError, check_finite
from lawden.results import Result, Status

__all__ = ["ContinuationResult", "continuation", "pc_continuation"]

log = logging.getLogger(__name__)


@dataclass
class ContinuationResult(Result):
    """Result of a continuation.

    Attributes
    ----------
    x : ndarray
        Unknowns at the last good parameter value.
    param : float
        Last parameter value reached with a converged solution.
    solutions : Any
        The last good inner :class:`~lawden.results.Result` (discrete driver)
        or None (predictor-corrector).
    n_steps : int
        Accepted steps.
    """

    x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    param: float = float("nan")
    solutions: Any = None
    n_steps: int = 0

    def summary_rows(self) -> list[tuple[str, str]]:
        rows = super().summary_rows()
        rows.append(("parameter reached", f"{self.param:.10g}"))
        rows.append(("steps", f"{self.n_steps} accepted, {len(self.history)} attempted"))
        return rows


def _extra(record: Callable | None, *args: Any) -> dict[str, Any]:
    if record is None:
        return {}
    out = record(*args)
    return dict(out) if out else {}


def continuation(
    solve: Callable[[float, np.ndarray], Result],
    y0: Any,
    p0: float,
    p1: float,
    step: float = 0.1,
    step_min: float = 1e-4,
    step_max: float | None = None,
    grow: float = 2.0,
    record: Callable[[Result, float], dict] | None = None,
    callback: Callable[[dict], bool] | None = None,
    predictor: str = "constant",
    max_steps: int = 10000,
) -> ContinuationResult:
    """Discrete continuation from ``p0`` to ``p1``.

    Parameters
    ----------
    solve : callable
        ``solve(p, y_guess) -> Result`` with ``.success`` and ``.x``.
    y0 : array_like
        Guess (or solution) at ``p0``; ``solve(p0, y0)`` is called first.
    p0, p1 : float
        Start and target parameter values.
    step, step_min, step_max : float
        Initial, minimum and maximum step, **in the parameter's units**
        (``step_max=None``: ``|p1 - p0|``).
    grow : float
        Step factor after a success (halved after a failure).
    record : callable, optional
        ``record(res, p) -> dict`` of extra history columns (e.g. objective, arc structure).
        A result with a non-empty ``structure`` attribute gets a ``"structure"`` column anyway.
    callback : callable, optional
        ``callback(row) -> bool``; True stops the run (status USER_STOP).
    predictor : {"constant", "secant"}
        Warm start from the last solution, or the secant extrapolation of the last two.
    max_steps : int
        Limit on attempted steps.
    """
    p0 = check_finite("p0", p0)
    p1 = check_finite("p1", p1)
    if not (step > 0 and step_min > 0 and grow >= 1.0):
        raise InvalidInputError("step", (step, step_min, grow), "step > 0, step_min > 0, grow >= 1")
    if predictor not in ("constant", "secant"):
        raise InvalidInputError("predictor", predictor, '"constant" or "secant"')
    step_max = abs(p1 - p0) if step_max is None else float(step_max)
    direction = 1.0 if p1 >= p0 else -1.0
    history: list[dict[str, Any]] = []
    totals = {"nfev": 0, "njev": 0, "nflows": 0}

    def attempt(p: float, guess: np.ndarray, h: float) -> Result:
        r = solve(p, guess)
        for k in totals:
            totals[k] += int(getattr(r, k, 0) or 0)
        row = {"param": p, "step": h, "success": bool(r.success),
               "residual_norm": float(getattr(r, "residual_norm", float("nan"))),
               "nfev": int(getattr(r, "nfev", 0) or 0)}
        if getattr(r, "structure", ""):
            row["structure"] = r.structure  # e.g. ShootingFunction.solve results
        row.update(_extra(record, r, p))
        history.append(row)
        return r

    def finish(ok: bool, status: Status, msg: str, y: np.ndarray, p: float, last: Result | None, n: int) -> ContinuationResult:
        log.info("continuation: %s", msg)
        return ContinuationResult(success=ok, status=int(status), message=msg, x=np.asarray(y), param=p,
                                  solutions=last, n_steps=n, history=history,
                                  residual_norm=float(getattr(last, "residual_norm", float("nan"))) if last else float("nan"),
                                  **totals)

    y0 = np.asarray(y0, dtype=float)
    r = attempt(p0, y0, 0.0)
    if not r.success:
        return finish(False, Status.CONTINUATION_STOPPED, f"no solution at the start p0 = {p0}: {r.message}", y0, float("nan"), None, 0)
    if callback is not None and callback(history[-1]):
        return finish(False, Status.USER_STOP, "stopped by callback", r.x, p0, r, 0)
    p, y, last = p0, np.asarray(r.x, dtype=float), r
    prev: tuple[float, np.ndarray] | None = None
    h = min(step, step_max)
    n_ok = 0
    while p != p1:
        if len(history) >= max_steps:
            return finish(False, Status.CONTINUATION_STOPPED, f"step limit {max_steps} reached at p = {p}", y, p, last, n_ok)
        pn = p + direction * h
        if (pn - p1) * direction >= 0.0:
            pn = p1
        guess = y
        if predictor == "secant" and prev is not None and prev[0] != p:
            guess = y + (y - prev[1]) * (pn - p) / (p - prev[0])
        r = attempt(pn, guess, abs(pn - p))
        if r.success:
            prev = (p, y)
            p, y, last = pn, np.asarray(r.x, dtype=float), r
            n_ok += 1
            h = min(h * grow, step_max)
        else:
            # halve the step actually attempted (it may have been clipped at p1)
            h = 0.5 * abs(pn - p)
            if h < step_min:
                return finish(False, Status.CONTINUATION_STOPPED,
                              f"step below step_min = {step_min} at p = {p} (last failure: {r.message})",
                              y, p, last, n_ok)
        if callback is not None and callback(history[-1]):
            return finish(False, Status.USER_STOP, f"stopped by callback at p = {p}", y, p, last, n_ok)
    return finish(True, Status.CONVERGED, f"reached p1 = {p1} in {n_ok} steps", y, p, last, n_ok)


def _tangent(Jy: np.ndarray, Jp: np.ndarray, t_prev: np.ndarray | None, direction: float) -> np.ndarray:
    """Unit null vector of ``[Jy Jp]`` oriented along ``t_prev`` (or towards increasing p*direction)."""
    A = np.column_stack([Jy, Jp])
    _, _, Vt = np.linalg.svd(A)
    t = Vt[-1]
    if t_prev is not None:
        if t @ t_prev < 0:
            t = -t
    elif t[-1] * direction < 0:
        t = -t
    return t / np.linalg.norm(t)


def _newton_fixed_p(F: Callable, y: np.ndarray, p: float, tol: float, max_iter: int) -> tuple[bool, np.ndarray, float, int]:
    nf = 0
    for _ in range(max_iter):
        Fv, Jy, _ = F(y, p)
        nf += 1
        Fv = np.asarray(Fv, dtype=float)
        rn = float(np.linalg.norm(Fv))
        if not np.isfinite(rn):
            return False, y, rn, nf
        if rn <= tol:
            return True, y, rn, nf
        try:
            y = y - np.linalg.lstsq(np.asarray(Jy, dtype=float), Fv, rcond=None)[0]
        except np.linalg.LinAlgError:
            return False, y, rn, nf
    Fv, _, _ = F(y, p)
    nf += 1
    rn = float(np.linalg.norm(Fv))
    return rn <= tol, y, rn, nf


def pc_continuation(
    F: Callable[[np.ndarray, float], tuple[np.ndarray, np.ndarray, np.ndarray]],
    y0: Any,
    p0: float,
    p1: float,
    step: float = 0.1,
    step_min: float = 1e-6,
    step_max: float | None = None,
    grow: float = 1.5,
    tol: float = 1e-10,
    max_newton: int = 10,
    record: Callable[[np.ndarray, float], dict] | None = None,
    callback: Callable[[dict], bool] | None = None,
    max_steps: int = 10000,
) -> ContinuationResult:
    """Pseudo-arclength predictor-corrector on ``F(y, p) = 0`` from ``p0`` to ``p1``.

    Parameters
    ----------
    F : callable
        ``F(y, p) -> (F (m,), J_y (m, n), J_p (m,))`` with ``m = n``.
    y0 : array_like (n,)
        Guess at ``p0`` (corrected by Newton at fixed ``p0`` first).
    step, step_min, step_max : float
        Arclength steps in the ``(y, p)`` space (``step_max=None``: ``10 step``).
    grow : float
        Step growth after a corrector that converged in <= 3 iterations.
    tol : float
        Residual norm accepted by the corrector.
    record : callable, optional
        ``record(y, p) -> dict`` of extra history columns (e.g. arc structure).
    callback : callable, optional
        ``callback(row) -> bool``; True stops (USER_STOP).

    Notes
    -----
    The last step is cut at ``p1``: when the corrected point passes ``p1`` a
    Newton solve at fixed ``p = p1`` from the interpolated point finishes.
    """
    p0 = check_finite("p0", p0)
    p1 = check_finite("p1", p1)
    step_max = 10.0 * step if step_max is None else float(step_max)
    direction = 1.0 if p1 >= p0 else -1.0
    history: list[dict[str, Any]] = []
    nfev = 0

    def finish(ok: bool, status: Status, msg: str, y: np.ndarray, p: float, rn: float, n: int) -> ContinuationResult:
        log.info("pc_continuation: %s", msg)
        return ContinuationResult(success=ok, status=int(status), message=msg, x=np.asarray(y), param=p,
                                  n_steps=n, history=history, nfev=nfev, njev=nfev, nflows=nfev, residual_norm=rn)

    def row(p: float, y: np.ndarray, h: float, ok: bool, rn: float, it: int) -> dict[str, Any]:
        r = {"param": p, "step": h, "success": ok, "residual_norm": rn, "nfev": it}
        if ok:
            r.update(_extra(record, y, p))
        history.append(r)
        return r

    ok, y, rn, it = _newton_fixed_p(F, np.asarray(y0, dtype=float), p0, tol, max_newton)
    nfev += it
    row(p0, y, 0.0, ok, rn, it)
    if not ok:
        return finish(False, Status.CONTINUATION_STOPPED, f"no solution at the start p0 = {p0} (||F|| = {rn:.3e})", y, float("nan"), rn, 0)
    p = p0
    _, Jy, Jp = F(y, p)
    nfev += 1
    t = _tangent(np.asarray(Jy), np.asarray(Jp).reshape(-1), None, direction)
    h = step
    n_ok = 0
    while True:
        if len(history) >= max_steps:
            return finish(False, Status.CONTINUATION_STOPPED, f"step limit at p = {p}", y, p, rn, n_ok)
        w = np.append(y, p)
        w_pred = w + h * t
        wk = w_pred.copy()
        conv = False
        rk = math.inf
        k = 0
        Jy_k = Jp_k = None
        for k in range(1, max_newton + 1):  # noqa: B007 - k is the iteration count used below
            Fv, Jy_k, Jp_k = F(wk[:-1], wk[-1])
            nfev += 1
            Fv = np.asarray(Fv, dtype=float)
            rk = float(np.linalg.norm(Fv))
            if not np.isfinite(rk):
                break
            if rk <= tol:
                conv = True
                break
            A = np.vstack([np.column_stack([Jy_k, np.asarray(Jp_k).reshape(-1)]), t])
            b = np.append(Fv, t @ (wk - w_pred))
            try:
                dw = np.linalg.solve(A, b)
            except np.linalg.LinAlgError:
                break
            wk = wk - dw
        if not conv:
            row(float(w_pred[-1]), w_pred[:-1], h, False, rk, k)
            h *= 0.5
            if h < step_min:
                return finish(False, Status.CONTINUATION_STOPPED,
                              f"arclength step below step_min = {step_min} at p = {p}", y, p, rn, n_ok)
            continue
        y_new, p_new = wk[:-1], float(wk[-1])
        if (p_new - p1) * direction >= 0.0:
            # passed the target: finish with Newton at p = p1 from the interpolated point
            s = (p1 - p) / (p_new - p) if p_new != p else 1.0
            ok, y_end, rn_end, it = _newton_fixed_p(F, y + s * (y_new - y), p1, tol, max_newton)
            nfev += it
            r = row(p1, y_end, h, ok, rn_end, it)
            if ok:
                n_ok += 1
                if callback is not None and callback(r):
                    return finish(False, Status.USER_STOP, f"stopped by callback at p = {p1}", y_end, p1, rn_end, n_ok)
                return finish(True, Status.CONVERGED, f"reached p1 = {p1} in {n_ok} steps", y_end, p1, rn_end, n_ok)
            h *= 0.5
            if h < step_min:
                return finish(False, Status.CONTINUATION_STOPPED, f"final Newton at p1 = {p1} failed", y, p, rn, n_ok)
            continue
        r = row(p_new, y_new, h, True, rk, k)
        y, p, rn = y_new, p_new, rk
        n_ok += 1
        t = _tangent(np.asarray(Jy_k), np.asarray(Jp_k).reshape(-1), t, direction)
        if k <= 3:
            h = min(h * grow, step_max)
        if callback is not None and callback(r):
            return finish(False, Status.USER_STOP, f"stopped by callback at p = {p}", y, p, rn, n_ok)
