"""lawden.debris: multiple space debris collecting mission planner (Cerf 2012, thesis Part 2).

>>> from lawden.debris import read_catalog, campaign, plan
>>> c = campaign(read_catalog("examples/debris/cerf2012_11.csv"), n_select=5, duration_days=365)
>>> result = plan(c, method="exact")          # doctest: +SKIP
>>> result.path, result.total_dv_mps, result.certified_optimal   # doctest: +SKIP
(['5', '8', '2', '6', '10'], 499.05..., True)
"""

from lawden.debris.campaign import Debris, DebrisCampaign, campaign
from lawden.debris.catalog import read_catalog, read_csv, read_gtoc9, read_tle, read_toml
from lawden.debris.legs import LegModel
from lawden.debris.plan import METHODS, DebrisPlan, plan

__all__ = [
    "Debris",
    "DebrisCampaign",
    "campaign",
    "read_catalog",
    "read_csv",
    "read_toml",
    "read_gtoc9",
    "read_tle",
    "LegModel",
    "DebrisPlan",
    "plan",
    "METHODS",
]
