"""Classical Keplerian elements (a, ecc, inc, raan, argp, nu), Gauss' planetary equations.

RTN form (e.g. Battin 1999, §10.5; Vallado 2013, eq. 9-24) with the true anomaly as the
fast variable.  Singular for ecc = 0 and inc = 0 (use MEE there).
"""

from __future__ import annotations

import heyoka as hy
import numpy as np

from lawden.lowthrust.elements.base import ElementSet

__all__ = ["KEPLERIAN", "keplerian_to_cartesian", "cartesian_to_keplerian"]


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


def _rv_generic(s, mu, cos, sin, sqrt):
    a, e, i, raan, argp, nu, p, h, r = _common(s, mu, cos, sin, sqrt)
    cO, sO, ci, si = cos(raan), sin(raan), cos(i), sin(i)
    u = argp + nu
    cu, su = cos(u), sin(u)
    rv = [r * (cO * cu - sO * su * ci), r * (sO * cu + cO * su * ci), r * su * si]
    c = sqrt(mu / p)
    ce, se = e * cos(argp), e * sin(argp)
    vv = [
        -c * (cO * (su + se) + sO * (cu + ce) * ci),
        -c * (sO * (su + se) - cO * (cu + ce) * ci),
        c * (cu + ce) * si,
    ]
    return rv, vv


def _rv(s, mu):
    return _rv_generic(s, mu, hy.cos, hy.sin, hy.sqrt)


def keplerian_to_cartesian(s, mu):
    """(a [m], ecc, inc, raan, argp, nu [rad]) -> (r (3,), v (3,))."""
    r, v = _rv_generic([float(x) for x in s], float(mu), np.cos, np.sin, np.sqrt)
    return np.array(r), np.array(v)


def cartesian_to_keplerian(r, v, mu):
    """(r (3,), v (3,)) -> (a, ecc, inc, raan, argp, nu); elliptic, non-circular, non-equatorial."""
    r = np.asarray(r, float)
    v = np.asarray(v, float)
    rn = np.linalg.norm(r)
    hv = np.cross(r, v)
    hn = np.linalg.norm(hv)
    a = 1.0 / (2.0 / rn - v @ v / mu)
    ev = np.cross(v, hv) / mu - r / rn
    e = np.linalg.norm(ev)
    inc = np.arccos(np.clip(hv[2] / hn, -1.0, 1.0))
    nv = np.array([-hv[1], hv[0], 0.0])
    nn = np.linalg.norm(nv)
    raan = np.arctan2(nv[1], nv[0])
    argp = np.arctan2((np.cross(nv, ev) @ hv) / hn, nv @ ev)
    nu = np.arctan2((np.cross(ev, r) @ hv) / hn, ev @ r)
    del nn
    return np.array([a, e, inc, raan, argp, nu])


KEPLERIAN = ElementSet(
    name="keplerian",
    names=("a", "ecc", "inc", "raan", "argp", "nu"),
    frame="rtn",
    drift=_drift,
    control=_control,
    position_velocity=_rv,
    to_cartesian=keplerian_to_cartesian,
    from_cartesian=cartesian_to_keplerian,
    angle=5,
    angles=(3, 4, 5),
)
