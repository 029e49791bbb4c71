"""Classical Keplerian elements (a, ecc, inc, raan, argp, nu), Gauss' planetary equations.

RTN form (e.g. Battin 1999, §10.5; Vallado 2013, eq. 9-24) with the true anomaly as the
fast variable.  Singular for ecc = 0 and inc = 0 (use MEE there).
"""

from __future__ import annotations

import heyoka as hy

from lawden.lowthrust.elements.base import ElementSet, numeric_pair
from lawden.orbits import elements as oe

__all__ = ["KEPLERIAN"]


def _common(s, mu, cos, sin, sqrt):
    a, e, i, raan, argp, nu = s
    p = a * (1.0 - e**2)
    h = sqrt(mu * p)
    r = p / (1.0 + e * cos(nu))
    return a, e, i, raan, argp, nu, p, h, r


def _drift(s, mu):
    *_, p, h, r = _common(s, mu, hy.cos, hy.sin, hy.sqrt)
    z = hy.expression(0.0)
    return [z, z, z, z, z, h / r**2]


def _control(s, mu):
    a, e, i, raan, argp, nu, p, h, r = _common(s, mu, hy.cos, hy.sin, hy.sqrt)
    cn, sn = hy.cos(nu), hy.sin(nu)
    u = argp + nu
    cu, su = hy.cos(u), hy.sin(u)
    z = hy.expression(0.0)
    return [
        [2.0 * a**2 / h * e * sn, 2.0 * a**2 / h * p / r, z],
        [p * sn / h, ((p + r) * cn + r * e) / h, z],
        [z, z, r * cu / h],
        [z, z, r * su / (h * hy.sin(i))],
        [-p * cn / (h * e), (p + r) * sn / (h * e), -r * su * hy.cos(i) / (h * hy.sin(i))],
        [p * cn / (h * e), -(p + r) * sn / (h * e), z],
    ]


def _rv(s, mu):
    a, e, i, raan, argp, nu, p, h, r = _common(s, mu, hy.cos, hy.sin, hy.sqrt)
    cO, sO, ci, si = hy.cos(raan), hy.sin(raan), hy.cos(i), hy.sin(i)
    u = argp + nu
    cu, su = hy.cos(u), hy.sin(u)
    rv = [r * (cO * cu - sO * su * ci), r * (sO * cu + cO * su * ci), r * su * si]
    c = hy.sqrt(mu / p)
    ce, se = e * hy.cos(argp), e * hy.sin(argp)
    vv = [
        -c * (cO * (su + se) + sO * (cu + ce) * ci),
        -c * (sO * (su + se) - cO * (cu + ce) * ci),
        c * (cu + ce) * si,
    ]
    return rv, vv


# Numeric conversions: lawden.orbits.elements (angles in [0, 2 pi)).
_to_cartesian, _from_cartesian = numeric_pair(oe.keplerian_to_cartesian, oe.cartesian_to_keplerian)

KEPLERIAN = ElementSet(
    name="keplerian",
    names=("a", "ecc", "inc", "raan", "argp", "nu"),
    frame="rtn",
    drift=_drift,
    control=_control,
    position_velocity=_rv,
    to_cartesian=_to_cartesian,
    from_cartesian=_from_cartesian,
    angle=5,
    angles=(3, 4, 5),
)
