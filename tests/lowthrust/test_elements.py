"""Element sets: conversions, B = ds/dv (RTN or inertial) and A = ds/dt along Kepler + J2."""

import heyoka as hy
import numpy as np
import pytest

from lawden.errors import InvalidInputError
from lawden.lowthrust import elements as E
from lawden.lowthrust.perturbations import J2

MU = 1.0
R = np.array([1.0, 0.2, 0.1])
V = np.array([-0.1, 0.9, 0.2])
NAMES = ("cartesian", "keplerian", "equinoctial", "mee")


def _rtn(r, v):
    ir = r / np.linalg.norm(r)
    ih = np.cross(r, v)
    ih /= np.linalg.norm(ih)
    return np.column_stack([ir, np.cross(ih, ir), ih])


@pytest.mark.parametrize("name", NAMES)
def test_round_trip(name):
    es = E.get(name)
    s = es.from_cartesian(R, V, MU)
    r, v = es.to_cartesian(s, MU)
    assert np.allclose(r, R, atol=1e-14) and np.allclose(v, V, atol=1e-14)


@pytest.mark.parametrize("name", NAMES)
def test_B_and_A_against_finite_differences(name):
    """B = ds/dv [frame] and A = ds/dr v + ds/dv a (Kepler + J2), central differences."""
    es = E.get(name)
    j2 = J2(1e-3, 0.5, MU)
    s = es.from_cartesian(R, V, MU)
    sv = es.variables()
    A, B = es.dynamics(sv, MU, (j2,))
    cf = hy.cfunc([b for row in B for b in row] + A, sv)
    out = cf(s)
    Bn, An = out[:18].reshape(6, 3), out[18:]
    M = np.eye(3) if es.frame == "inertial" else _rtn(R, V)
    d = 1e-6
    Bfd = np.column_stack([
        (es.from_cartesian(R, V + M[:, j] * d, MU) - es.from_cartesian(R, V - M[:, j] * d, MU)) / (2 * d)
        for j in range(3)
    ])
    a = -MU * R / np.linalg.norm(R) ** 3 + j2.numeric(R)
    Afd = (es.from_cartesian(R + V * d, V + a * d, MU) - es.from_cartesian(R - V * d, V - a * d, MU)) / (2 * d)
    assert np.allclose(Bn, Bfd, rtol=1e-6, atol=1e-8)
    assert np.allclose(An, Afd, rtol=1e-6, atol=1e-8)


def test_registry_and_user_element_set():
    assert set(NAMES) <= set(E.available())
    with pytest.raises(InvalidInputError, match="elements"):
        E.get("delaunay")
    # a user element set: Cartesian with the velocity scaled by 2 (A, B and conversions given)
    base = E.CARTESIAN

    def drift(s, mu):
        x, y, z, u, v, w = s
        r3 = (x**2 + y**2 + z**2) ** 1.5
        return [u / 2, v / 2, w / 2, -2 * mu * x / r3, -2 * mu * y / r3, -2 * mu * z / r3]

    def control(s, mu):
        z, two = hy.expression(0.0), hy.expression(2.0)
        return [[z, z, z]] * 3 + [[two, z, z], [z, two, z], [z, z, two]]

    user = E.ElementSet(
        name="cartesian2", names=("x", "y", "z", "u", "v", "w"), frame="inertial",
        drift=drift, control=control,
        position_velocity=lambda s, mu: (list(s[:3]), [c / 2 for c in s[3:]]),
        to_cartesian=lambda s, mu: (np.asarray(s[:3]), np.asarray(s[3:]) / 2),
        from_cartesian=lambda r, v, mu: np.r_[r, 2 * np.asarray(v)],
    )
    E.register(user, replace=True)
    assert E.get("cartesian2") is user
    with pytest.raises(InvalidInputError):
        E.register(user)
    del base
