"""Case runners: the small protocol between a study and an application.

A case runner is a picklable callable

    run(params: dict[str, float], warm: object | None) -> (figures: dict, warm_out: object | None)

``params`` holds the case's inputs in SI (the base case merged with the swept
parameters), ``warm`` the state returned by the previously solved neighbour of
the same continuation chain (``None`` for a cold start).  ``figures`` maps figure
names (with their unit in the name: ``final_mass_kg``) to numbers; it may hold
``"success"`` (bool, default True) and ``"message"``.  ``warm_out`` is what the
next case of the chain receives; it must be picklable.  An exception raised by a
runner marks that case failed; the study goes on.

Each runner declares ``parameters``: input name -> SI unit, so that a study can
check and convert the units its parameters are written in.
"""

from __future__ import annotations

import inspect
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from lawden.constants import G0_STANDARD, MU_EARTH_CERF, R_EARTH_CERF
from lawden.errors import InvalidInputError
from lawden.study.impulsive import optimal_plane_split

log = logging.getLogger(__name__)


@runtime_checkable
class CaseRunner(Protocol):
    """What a study needs from an application (see the module docstring)."""

    parameters: Mapping[str, str]

    def __call__(self, params: dict[str, float], warm: Any | None) -> tuple[dict[str, Any], Any | None]: ...


def _require(params: Mapping[str, Any], names: Mapping[str, str], runner: str) -> None:
    for k in params:
        if k not in names:
            raise InvalidInputError(k, params[k], f"an input of the {runner} runner: " + ", ".join(names))
    for k in names:
        if k not in params:
            raise InvalidInputError(k, None, f"a value in {names[k] or 'no unit'} (input of the {runner} runner)")


@dataclass(frozen=True)
class ImpulsiveTransferRunner:
    """Hohmann transfer with an optimal plane-change split, and its Tsiolkovsky final mass.

    Inputs (SI): ``m0`` [kg], ``isp`` [s], ``altitude1``, ``altitude2`` [m] of the
    circular orbits above ``r_earth``, ``dinc`` [rad].  Figures: ``dv_total_m_s``,
    ``dv1_m_s``, ``dv2_m_s``, ``split_deg`` (plane change at the first burn),
    ``tof_s``, ``final_mass_kg``, ``propellant_kg``, ``iterations``.  The warm state
    is the split fraction ``alpha / dinc`` of the solved neighbour.
    """

    mu: float = MU_EARTH_CERF
    r_earth: float = R_EARTH_CERF
    parameters: Mapping[str, str] = field(
        default_factory=lambda: {"m0": "kg", "isp": "s", "altitude1": "m", "altitude2": "m", "dinc": "rad"}
    )

    def __call__(self, params: dict[str, float], warm: Any | None = None) -> tuple[dict[str, Any], Any]:
        _require(params, self.parameters, "impulsive")
        dinc = float(params["dinc"])
        alpha0 = None if warm is None else float(warm) * dinc
        sol = optimal_plane_split(self.r_earth + params["altitude1"], self.r_earth + params["altitude2"],
                                  dinc, self.mu, alpha0=alpha0)
        v_e = float(params["isp"]) * G0_STANDARD
        mf = float(params["m0"]) * math.exp(-sol.dv / v_e)  # Tsiolkovsky
        figures = {
            "success": sol.converged,
            "dv_total_m_s": sol.dv,
            "dv1_m_s": sol.dv1,
            "dv2_m_s": sol.dv2,
            "split_deg": math.degrees(sol.alpha),
            "tof_s": sol.tof,
            "final_mass_kg": mf,
            "propellant_kg": float(params["m0"]) - mf,
            "iterations": sol.iterations,
        }
        warm_out = sol.alpha / dinc if dinc > 0 else warm
        return figures, warm_out


def ascent_solver_available() -> bool:
    """True when ``lawden.ascent.solve.solve`` can be imported."""
    try:
        from lawden.ascent.solve import solve  # noqa: F401
    except ImportError:
        return False
    return True


#: keywords of ``lawden.ascent.solve.solve`` that receive a warm state, first match wins
WARM_KEYWORDS = ("warm_start", "warm", "guess")


@dataclass(frozen=True)
class UpperStageRunner:
    """One upper-stage solve per case through ``lawden.ascent.solve.solve(problem, route=...)``.

    Inputs (SI): ``m0`` [kg], ``thrust`` [N], ``isp`` [s], ``ignition_altitude`` [m],
    ``ignition_speed`` [m/s], ``ignition_gamma`` [rad], ``target_altitude`` [m]
    (circular target), optional ``target_apogee_altitude`` [m] (elliptic target,
    injection at perigee) and ``final_time`` [s] (absent: ``"optimal"``).
    Figures: ``final_mass_kg``, ``final_time_s``, ``propellant_kg``, ``nfev``,
    ``nflows``, ``residual_norm``, ``continued`` (1 when solved by the warm resolve).

    Warm start (the warm state is the previous solved case's shooting solution):

    * if ``solve`` accepts one of :data:`WARM_KEYWORDS`, the warm state goes to it;
    * else, for a fixed final time, :func:`lawden.ascent.shooting.resolve` (Newton from
      the neighbour's costate and switching times) and
      :func:`lawden.ascent.verify.verify_solution`; a case that does not converge or
      verify this way is solved cold (figure ``continued`` = 0);
    * else (final time ``"optimal"``, which needs the final-time continuation inside
      ``solve``) every case is solved cold.
    """

    route: str = "auto"
    warm: bool = True
    parameters: Mapping[str, str] = field(
        default_factory=lambda: {
            "m0": "kg", "thrust": "N", "isp": "s", "ignition_altitude": "m", "ignition_speed": "m/s",
            "ignition_gamma": "rad", "target_altitude": "m", "target_apogee_altitude": "m", "final_time": "s",
        }
    )
    optional: tuple[str, ...] = ("target_apogee_altitude", "final_time")

    def problem(self, params: Mapping[str, float]):
        """The :class:`~lawden.ascent.problem.UpperStageProblem` of one case."""
        from lawden.ascent.problem import IgnitionState, Target, UpperStageProblem, Vehicle

        required = {k: u for k, u in self.parameters.items() if k not in self.optional}
        _require({k: v for k, v in params.items() if k not in self.optional}, required, "ascent")
        veh = Vehicle.from_isp(params["m0"], params["thrust"], params["isp"])
        ign = IgnitionState.from_altitude(params["ignition_altitude"], params["ignition_speed"],
                                          math.degrees(params["ignition_gamma"]))
        if "target_apogee_altitude" in params:
            tgt = Target.perigee_apogee(params["target_altitude"], params["target_apogee_altitude"])
        else:
            tgt = Target.circular(params["target_altitude"])
        tf = params.get("final_time", "optimal")
        return UpperStageProblem(vehicle=veh, ignition=ign, target=tgt, final_time=tf)

    def __call__(self, params: dict[str, float], warm: Any | None = None) -> tuple[dict[str, Any], Any]:
        from lawden.ascent.solve import solve  # raises ImportError until the solver exists

        problem = self.problem(params)
        if self.warm and warm is not None:
            accepted = [k for k in WARM_KEYWORDS if k in inspect.signature(solve).parameters]
            if accepted:
                return self._figures(problem, solve(problem, route=self.route, **{accepted[0]: warm}), False)
            if problem.final_time != "optimal":
                out = self._resolve(problem, warm)
                if out is not None:
                    return out
            else:
                log.info("solve() takes no warm state and the final time is optimal: solving cold")
        return self._figures(problem, solve(problem, route=self.route), False)

    @staticmethod
    def _figures(problem, res, continued: bool) -> tuple[dict[str, Any], Any]:
        mf = float(getattr(res, "final_mass_kg", math.nan))
        figures = {
            "success": bool(res.success),
            "message": str(getattr(res, "message", "")),
            "final_mass_kg": mf,
            "final_time_s": float(getattr(res, "final_time_s", math.nan)),
            "propellant_kg": problem.vehicle.m0 - mf,
            "nfev": int(getattr(res, "nfev", 0)),
            "nflows": int(getattr(res, "nflows", 0)),
            "residual_norm": float(getattr(res, "residual_norm", math.nan)),
            "continued": int(continued),
        }
        warm_out = None
        if res.success:
            for name in ("warm_start", "solution"):
                warm_out = getattr(res, name, None)
                if warm_out is not None:
                    break
        return figures, warm_out

    def _resolve(self, problem, warm: Any) -> tuple[dict[str, Any], Any] | None:
        """Fixed final time: Newton from the neighbour's shooting solution, kept only if verified.

        Same problem as the cold solve (fixed t_f, same structure), so the same extremal;
        ``None`` (then a cold solve) if the warm state is not a shooting solution, the
        shooting does not converge, or the verification rejects it.
        """
        from lawden.ascent.shooting import ShootingSolution, resolve
        from lawden.ascent.verify import verify_solution

        if not isinstance(warm, ShootingSolution):
            return None
        try:
            sol = resolve(warm, problem, final_time=float(problem.final_time))
            if not sol.success:
                log.info("warm resolve did not converge (%s): solving cold", sol.message)
                return None
            rep = verify_solution(sol, problem)
        except Exception as exc:  # noqa: BLE001 - a failed continuation step falls back to a cold solve
            log.info("warm resolve failed (%s): solving cold", exc)
            return None
        if not rep.ok:
            log.info("warm resolve rejected by verification (%s): solving cold", rep.message)
            return None
        s = sol.scaled
        mf = float(sol.zf[4] * s.M)  # scaled mass times the mass unit
        figures = {
            "success": True,
            "message": f"{rep.kind} verified (warm resolve)",
            "final_mass_kg": mf,
            "final_time_s": float(sol.structure.tf * s.tau),
            "propellant_kg": problem.vehicle.m0 - mf,
            "nfev": int(sol.nfev),
            "nflows": int(sol.nflows),
            "residual_norm": float(sol.residual_norm),
            "continued": 1,
        }
        return figures, sol


#: application name -> runner factory (keyword options of the ``[runner]`` table)
RUNNERS = {"impulsive": ImpulsiveTransferRunner, "ascent": UpperStageRunner}


def runner_for(application: str, **options: Any) -> CaseRunner:
    """The case runner of an application (``"impulsive"`` or ``"ascent"``)."""
    if application not in RUNNERS:
        raise InvalidInputError("application", application, "one of " + ", ".join(map(repr, RUNNERS)))
    return RUNNERS[application](**options)


__all__ = ["CaseRunner", "ImpulsiveTransferRunner", "UpperStageRunner", "RUNNERS", "runner_for",
           "ascent_solver_available"]
