"""Equinoctial elements (Broucke and Cefola 1972): (a, h, k, p, q, lam), lam the mean longitude.

h = ecc sin(argp + raan), k = ecc cos(argp + raan), p = tan(inc/2) sin raan,
q = tan(inc/2) cos raan.  The drift is A0 = (0, 0, 0, 0, 0, n).  The control matrix
is *derived* from its definition, B = (ds/dv)(r(s), v(s)) [i_r i_t i_n], by symbolic
differentiation of the Cartesian -> equinoctial map composed with the equinoctial ->
Cartesian map (heyoka's ``kepF`` solves the eccentric-longitude Kepler equation).
This is also the recipe for any element set that comes as a conversion pair only:
see :func:`lawden.lowthrust.elements.derived_control`.
"""

from __future__ import annotations

import heyoka as hy

from lawden.lowthrust.elements.base import ElementSet, cross, dot, norm, numeric_pair, rtn_basis
from lawden.orbits import elements as oe

__all__ = ["EQUINOCTIAL", "derived_control"]


def _frame(p, q):
    s2 = 1.0 + p**2 + q**2
    fhat = [(1.0 - p**2 + q**2) / s2, 2.0 * p * q / s2, -2.0 * p / s2]
    ghat = [2.0 * p * q / s2, (1.0 + p**2 - q**2) / s2, 2.0 * q / s2]
    return fhat, ghat


def _rv_from_F(a, h, k, p, q, F, mu, cos, sin, sqrt):
    beta = 1.0 / (1.0 + sqrt(1.0 - h**2 - k**2))
    cF, sF = cos(F), sin(F)
    X1 = a * ((1.0 - h**2 * beta) * cF + h * k * beta * sF - k)
    Y1 = a * ((1.0 - k**2 * beta) * sF + h * k * beta * cF - h)
    n = sqrt(mu / a**3)
    rn = a * (1.0 - k * cF - h * sF)
    X1d = a**2 * n / rn * (h * k * beta * cF - (1.0 - h**2 * beta) * sF)
    Y1d = a**2 * n / rn * ((1.0 - k**2 * beta) * cF - h * k * beta * sF)
    fhat, ghat = _frame(p, q)
    r = [X1 * fhat[i] + Y1 * ghat[i] for i in range(3)]
    v = [X1d * fhat[i] + Y1d * ghat[i] for i in range(3)]
    return r, v


def _rv(s, mu):
    a, h, k, p, q, lam = s
    F = hy.kepF(h, k, lam)
    return _rv_from_F(a, h, k, p, q, F, mu, hy.cos, hy.sin, hy.sqrt)


def _elements_of_rv(r, v, mu, cos, sin, sqrt, atan2, crossf, dotf, normf):
    rn = normf(r)
    a = 1.0 / (2.0 / rn - dotf(v, v) / mu)
    hv = crossf(r, v)
    hn = normf(hv)
    w = [x / hn for x in hv]
    p = w[0] / (1.0 + w[2])
    q = -w[1] / (1.0 + w[2])
    fhat, ghat = _frame(p, q)
    vxh = crossf(v, hv)
    ev = [vxh[i] / mu - r[i] / rn for i in range(3)]
    h = dotf(ev, ghat)
    k = dotf(ev, fhat)
    X1 = dotf(r, fhat)
    Y1 = dotf(r, ghat)
    sq = sqrt(1.0 - h**2 - k**2)
    beta = 1.0 / (1.0 + sq)
    cF = k + ((1.0 - k**2 * beta) * X1 - h * k * beta * Y1) / (a * sq)
    sF = h + ((1.0 - h**2 * beta) * Y1 - h * k * beta * X1) / (a * sq)
    F = atan2(sF, cF)
    lam = F + h * cos(F) - k * sin(F)
    return [a, h, k, p, q, lam]


# Numeric conversions: lawden.orbits.elements (lam in [0, 2 pi)); the symbolic maps above
# stay here because B is derived from them.
_to_cartesian, _from_cartesian = numeric_pair(oe.equinoctial_to_cartesian, oe.cartesian_to_equinoctial)


def derived_control(elements_of_rv, position_velocity, frame="rtn"):
    """Build a ``control(s, mu)`` builder from a symbolic Cartesian -> elements map.

    Parameters
    ----------
    elements_of_rv : callable ``(r[3], v[3], mu) -> s[n]`` on heyoka expressions
    position_velocity : callable ``(s, mu) -> (r[3], v[3])`` on heyoka expressions
    frame : {"rtn", "inertial"}

    Returns
    -------
    callable ``(s, mu) -> B[n][3]`` with ``B = ds/dv`` expressed in ``frame``.
    """

    def control(s, mu):
        rv_vars = list(hy.make_vars("_rx", "_ry", "_rz", "_vx", "_vy", "_vz"))
        s_of_rv = elements_of_rv(rv_vars[:3], rv_vars[3:], mu)
        r, v = position_velocity(s, mu)
        sub = {str(var): e for var, e in zip(rv_vars, list(r) + list(v), strict=True)}
        dsdv = [[hy.subs(hy.diff(si, rv_vars[3 + j]), sub) for j in range(3)] for si in s_of_rv]
        if frame == "inertial":
            return dsdv
        M = rtn_basis(r, v)
        return [[hy.sum([row[i] * M[i][j] for i in range(3)]) for j in range(3)] for row in dsdv]

    return control


def _sym_elements(r, v, mu):
    return _elements_of_rv(r, v, mu, hy.cos, hy.sin, hy.sqrt, hy.atan2, cross, dot, norm)


def _drift(s, mu):
    a = s[0]
    z = hy.expression(0.0)
    return [z, z, z, z, z, hy.sqrt(mu / a**3)]


EQUINOCTIAL = ElementSet(
    name="equinoctial",
    names=("a", "h", "k", "p", "q", "lam"),
    frame="rtn",
    drift=_drift,
    control=derived_control(_sym_elements, _rv),
    position_velocity=_rv,
    to_cartesian=_to_cartesian,
    from_cartesian=_from_cartesian,
    angle=5,
    angles=(5,),
)
