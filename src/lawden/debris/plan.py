"""Public entry point :func:`plan` and the result shape :class:`DebrisPlan`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lawden.constants import DAY
from lawden.debris.campaign import DebrisCampaign
from lawden.debris.legs import LegModel
from lawden.errors import InvalidInputError
from lawden.results import Result, Status

METHODS = ("thesis", "exact", "beam")


@dataclass
class DebrisPlan(Result):
    """Result of a debris collecting plan (extends :class:`lawden.results.Result`).

    Attributes
    ----------
    method : str
        ``"thesis"``, ``"exact"`` or ``"beam"``.
    path : list of str
        Debris ids in visiting order (the fictitious start node is ``"start"``).
    total_dv_mps, total_duration_days : float
        Mission cost [m/s] (transfers + operations) and duration [days] (drifts + operations).
    certified_optimal : bool
        True only when the exact method proved that no plan of the model is cheaper than
        ``total_dv_mps - gap_mps`` with the gap below its tolerance.
    lower_bound_mps, gap_mps : float
        Proven lower bound [m/s] and gap (exact method; ``nan`` otherwise).
    certificate_tol_mps : float
        The gap tolerance [m/s] the certificate was judged against (exact method; default
        ``max(0.5 m/s, 0.5 % of the total)``; ``nan`` otherwise).
    legs : list of dict
        Per leg: ``from``, ``to``, ``drift_sma_km``, ``drift_alt_km``, ``drift_inc_deg``,
        ``raan_change_deg``, ``dv_mps``, ``duration_days``, ``depart_day``, ``arrive_day``.
    iterations : list of dict
        Thesis method: Table 6 rows (iteration, nodes, path, dv, duration_days).
    initial : dict
        Thesis method: the fixed-duration initial path (Table 5).
    time_s : float
        Wall-clock time of the solve [s].
    """

    method: str = ""
    path: list[str] = field(default_factory=list)
    total_dv_mps: float = math.nan
    total_duration_days: float = math.nan
    certified_optimal: bool = False
    lower_bound_mps: float = math.nan
    gap_mps: float = math.nan
    certificate_tol_mps: float = math.nan
    legs: list[dict[str, Any]] = field(default_factory=list)
    iterations: list[dict[str, Any]] = field(default_factory=list)
    initial: dict[str, Any] = field(default_factory=dict)
    time_s: float = math.nan

    def summary_rows(self) -> list[tuple[str, str]]:
        rows = super().summary_rows()
        rows += [
            ("method", self.method),
            ("path", " -> ".join(self.path)),
            ("total delta-v", f"{self.total_dv_mps:.2f} m/s"),
            ("total duration", f"{self.total_duration_days:.2f} days"),
            ("certified optimal", str(self.certified_optimal)),
        ]
        if math.isfinite(self.gap_mps):
            rows.append(("lower bound / gap", f"{self.lower_bound_mps:.2f} m/s / {self.gap_mps:.2f} m/s"
                         f" (tolerance {self.certificate_tol_mps:.2f} m/s)"))
        rows.append(("time", f"{self.time_s:.2f} s"))
        return rows


def _node_id(campaign: DebrisCampaign, k: int) -> str:
    return campaign.ids[k] if k < campaign.n_candidates else "start"


def legs_table(campaign: DebrisCampaign, model: LegModel, path, split) -> list[dict]:
    """Per-leg rows (SI -> km, deg, days) of a time split dict of :func:`path.evaluate`."""
    rows = []
    for k in range(len(path) - 1):
        i, j = path[k], path[k + 1]
        t = split["t_dep"][k]
        s = int(split["sense"][k])
        g = float(model.gap(i, j, t, s))
        a_d = float(split["a_d"][k])
        rows.append({
            "from": _node_id(campaign, i),
            "to": _node_id(campaign, j),
            "drift_sma_km": a_d / 1e3,
            "drift_alt_km": (a_d - campaign.r_eq) / 1e3,
            "drift_inc_deg": math.degrees(float(split["inc_d"][k])),
            "raan_change_deg": math.degrees(g),
            "dv_mps": float(split["dv"][k]),
            "duration_days": float(split["T"][k]) / DAY,
            "depart_day": float(t) / DAY,
            "arrive_day": float(split["t_arr"][k]) / DAY,
        })
    return rows


def plan(campaign: DebrisCampaign, method: str = "exact", **options) -> DebrisPlan:
    """Plan a multiple-debris collecting mission.

    Parameters
    ----------
    campaign : DebrisCampaign
    method : {"thesis", "exact", "beam"}
        ``thesis``: iterated linearized MILP of Cerf 2012 (eq. 11-17) + post-optimization;
        ``exact``: branch and bound with Lagrangian bounds, certified optimum (small catalogs);
        ``beam``: beam search for large catalogs.
    **options
        Passed to :func:`~lawden.debris.milp.solve_thesis`, :func:`~lawden.debris.exact.solve_exact`
        or :func:`~lawden.debris.beam.solve_beam`.
    """
    if method not in METHODS:
        raise InvalidInputError("method", method, "one of " + ", ".join(METHODS))
    model = LegModel(campaign)
    if method == "thesis":
        from lawden.debris.milp import solve_thesis

        raw = solve_thesis(campaign, model=model, **options)
    elif method == "exact":
        from lawden.debris.exact import solve_exact

        raw = solve_exact(campaign, model=model, **options)
    else:
        from lawden.debris.beam import solve_beam

        raw = solve_beam(campaign, model=model, **options)
    path = raw.get("path")
    split = raw.get("split")
    if path is None or split is None or not np.isfinite(raw.get("total", np.inf)):
        return DebrisPlan(success=False, status=Status.INFEASIBLE, message="no feasible plan under the model",
                          method=method, time_s=float(raw.get("time", math.nan)))
    legs = legs_table(campaign, model, path, split)
    total_T = float(np.sum(split["T"])) + campaign.n_select * campaign.t_deorb
    certified = bool(raw.get("certified", False))
    iters = []
    for row in raw.get("iterations", []):
        r = dict(row)
        r["path"] = [_node_id(campaign, k) for k in row["path"]] if row.get("path") else None
        iters.append(r)
    initial = {}
    if "initial" in raw and raw["initial"]["path"] is not None:
        ini = raw["initial"]
        initial = {"path": [_node_id(campaign, k) for k in ini["path"]], "total_dv_mps": float(ini["total"]),
                   "leg_dv_mps": [float(x) for x in ini["costs"]], "leg_duration_days": ini["T_leg"] / DAY}
    msg = {"exact": "certified optimum under the model" if certified else "best plan found, not certified",
           "thesis": "linearized MILP iterations converged, post-optimized",
           "beam": "beam search plan (no optimality claim)"}[method]
    return DebrisPlan(
        success=True, status=Status.CONVERGED, message=msg, nfev=int(raw.get("nlp", 0)),
        history=iters, method=method, path=[_node_id(campaign, k) for k in path],
        total_dv_mps=float(raw["total"]), total_duration_days=total_T / DAY, certified_optimal=certified,
        lower_bound_mps=float(raw.get("lower_bound", math.nan)), gap_mps=float(raw.get("gap", math.nan)),
        certificate_tol_mps=float(raw.get("tol", math.nan)),
        legs=legs, iterations=iters, initial=initial, time_s=float(raw.get("time", math.nan)),
    )


__all__ = ["DebrisPlan", "plan", "legs_table", "METHODS"]
