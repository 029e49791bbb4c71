"""Modified equinoctial elements (Walker, Ireland and Owens 1985), RTN Gauss form.

s = (p, f, g, h, k, L): p semi-latus rectum, (f, g) eccentricity vector in the
equinoctial frame, (h, k) = tan(i/2) (cos raan, sin raan), L true longitude.
Retrograde factor +1 (prograde orbits).
"""

from __future__ import annotations

import heyoka as hy
import numpy as np

from lawden.lowthrust.elements.base import ElementSet

__all__ = ["MEE", "mee_to_cartesian", "cartesian_to_mee"]


def _drift(s, mu):
    p, f, g, h, k, L = s
    q = 1.0 + f * hy.cos(L) + g * hy.sin(L)
    z = hy.expression(0.0)
    return [z, z, z, z, z, hy.sqrt(mu * p) * (q / p) ** 2]


def _control(s, mu):
    p, f, g, h, k, L = s
    cL, sL = hy.cos(L), hy.sin(L)
    q = 1.0 + f * cL + g * sL
    sp = hy.sqrt(p / mu)
    s2 = 1.0 + h**2 + k**2
    hk = h * sL - k * cL
    z = hy.expression(0.0)
    return [
        [z, 2.0 * p / q * sp, z],
        [sp * sL, sp * ((q + 1.0) * cL + f) / q, -sp * g * hk / q],
        [-sp * cL, sp * ((q + 1.0) * sL + g) / q, sp * f * hk / q],
        [z, z, sp * s2 * cL / (2.0 * q)],
        [z, z, sp * s2 * sL / (2.0 * q)],
        [z, z, sp * hk / q],
    ]


def _rv_generic(s, mu, cos, sin, sqrt):
    p, f, g, h, k, L = s
    cL, sL = cos(L), sin(L)
    q = 1.0 + f * cL + g * sL
    a2 = h**2 - k**2
    s2 = 1.0 + h**2 + k**2
    rn = p / q
    r = [
        rn / s2 * (cL + a2 * cL + 2.0 * h * k * sL),
        rn / s2 * (sL - a2 * sL + 2.0 * h * k * cL),
        rn / s2 * 2.0 * (h * sL - k * cL),
    ]
    c = -sqrt(mu / p) / s2
    v = [
        c * (sL + a2 * sL - 2.0 * h * k * cL + g - 2.0 * f * h * k + a2 * g),
        c * (-cL + a2 * cL + 2.0 * h * k * sL - f + 2.0 * g * h * k + a2 * f),
        c * (-2.0) * (h * cL + k * sL + f * h + g * k),
    ]
    return r, v


def _rv(s, mu):
    return _rv_generic(s, mu, hy.cos, hy.sin, hy.sqrt)


def mee_to_cartesian(s, mu):
    """MEE (p [m], f, g, h, k, L [rad]) -> (r (3,) [m], v (3,) [m/s])."""
    r, v = _rv_generic([float(x) for x in s], float(mu), np.cos, np.sin, np.sqrt)
    return np.array(r), np.array(v)


def cartesian_to_mee(r, v, mu):
    """(r (3,), v (3,)) -> MEE (6,); L in (-pi, pi]."""
    r = np.asarray(r, float)
    v = np.asarray(v, float)
    hv = np.cross(r, v)
    hn = np.linalg.norm(hv)
    p = hn**2 / mu
    w = hv / hn
    h = -w[1] / (1.0 + w[2])
    k = w[0] / (1.0 + w[2])
    s2 = 1.0 + h**2 + k**2
    fhat = np.array([1.0 - k**2 + h**2, 2.0 * h * k, -2.0 * k]) / s2
    ghat = np.array([2.0 * h * k, 1.0 + k**2 - h**2, 2.0 * h]) / s2
    e = np.cross(v, hv) / mu - r / np.linalg.norm(r)
    rhat = r / np.linalg.norm(r)
    L = np.arctan2(rhat @ ghat, rhat @ fhat)
    return np.array([p, e @ fhat, e @ ghat, h, k, L])


MEE = ElementSet(
    name="mee",
    names=("p", "f", "g", "h", "k", "L"),
    frame="rtn",
    drift=_drift,
    control=_control,
    position_velocity=_rv,
    to_cartesian=mee_to_cartesian,
    from_cartesian=cartesian_to_mee,
    angle=5,
    angles=(5,),
)
