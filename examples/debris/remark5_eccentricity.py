"""Remark 5 of Cerf 2012 Part 2: is the free-eccentricity pre-optimum circular?

For a few Table 4 transfers with T <= 61 days (departure at the mission start), compare the
pre-optimized cost with (a) a circular drift and the rule inclination (lawden's model), (b) a
circular drift with a free inclination, (c) a coaxial elliptical drift with a free inclination
(`lawden.debris.elliptic`).  Run: .venv/bin/python examples/debris/remark5_eccentricity.py
"""

from pathlib import Path

from lawden.constants import DAY
from lawden.debris import LegModel, campaign, read_catalog
from lawden.debris.elliptic import elliptic_pair_optimum
from lawden.debris.preopt import preoptimize

c = campaign(read_catalog(Path(__file__).with_name("cerf2012_11.csv")), n_select=5, duration_days=365.0)
m = LegModel(c)
pre = preoptimize(m, 61 * DAY)
ids = list(c.ids)
print("pair   rule-circular  free-inc circular  elliptic (e, T days)")
for a, b in (("5", "8"), ("8", "2"), ("10", "6")):
    i, j = ids.index(a), ids.index(b)
    r = elliptic_pair_optimum(m, i, j, 61 * DAY)
    print(f"{a:>2}->{b:<2} {pre.dv[i, j]:10.2f} {r['dv_circular']:14.2f} {r['dv']:14.2f} "
          f"({r['ecc']:.4f}, {r['T'] / DAY:.1f})")
