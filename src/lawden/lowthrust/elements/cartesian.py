"""Cartesian position and velocity: A = (v, -mu r/|r|^3), B = [0; I] (inertial frame)."""

from __future__ import annotations

import heyoka as hy
import numpy as np

from lawden.lowthrust.elements.base import ElementSet

__all__ = ["CARTESIAN"]


def _drift(s, mu):
    x, y, z, vx, vy, vz = s
    r3 = (x**2 + y**2 + z**2) ** 1.5
    return [vx, vy, vz, -mu * x / r3, -mu * y / r3, -mu * z / r3]


def _control(s, mu):
    z, o = hy.expression(0.0), hy.expression(1.0)
    return [[z, z, z], [z, z, z], [z, z, z], [o, z, z], [z, o, z], [z, z, o]]


def _rv(s, mu):
    return list(s[:3]), list(s[3:])


def _to_cart(s, mu):
    s = np.asarray(s, dtype=float)
    return s[:3].copy(), s[3:6].copy()


def _from_cart(r, v, mu):
    return np.concatenate([np.asarray(r, float), np.asarray(v, float)])


CARTESIAN = ElementSet(
    name="cartesian",
    names=("x", "y", "z", "vx", "vy", "vz"),
    frame="inertial",
    drift=_drift,
    control=_control,
    position_velocity=_rv,
    to_cartesian=_to_cart,
    from_cartesian=_from_cart,
    angle=None,
    angles=(),
)
