"""lowthrust's private conversions agree with lawden.orbits.elements (independent code)."""

import numpy as np
import pytest

from lawden.lowthrust import elements as E

oe = pytest.importorskip("lawden.orbits.elements")

MU = 3.986e14
R = np.array([7.0e6, 1.2e6, 0.6e6])
V = np.array([-0.9e3, 7.1e3, 1.4e3])


@pytest.mark.parametrize("name,fn", [
    ("mee", "cartesian_to_mee"),
    ("keplerian", "cartesian_to_keplerian"),
    ("equinoctial", "cartesian_to_equinoctial"),
])
def test_same_elements_as_orbits(name, fn):
    mine = E.get(name).from_cartesian(R, V, MU)
    theirs = np.array(getattr(oe, fn)(R, V, MU), dtype=float).reshape(-1)
    d = mine - theirs
    for i in E.get(name).angles:
        d[i] = (d[i] + np.pi) % (2 * np.pi) - np.pi
    scale = np.where(np.abs(theirs) > 1.0, np.abs(theirs), 1.0)
    assert np.max(np.abs(d) / scale) < 1e-10
