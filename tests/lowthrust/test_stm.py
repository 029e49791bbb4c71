"""STM of the shooting flows against central finite differences (1e-6 relative).

Covers the smooth eps-law flow (regime changes located by events), the bang-bang flow
(engine, saltation jumps at the switches) and minimum time, for the element sets.
"""

import numpy as np
import pytest

from lawden.lowthrust import elements as E
from lawden.lowthrust.mapping import map_costate
from lawden.lowthrust.problem import earth_mars
from lawden.lowthrust.shooting import Transcription

# a point of the Earth -> Mars minimum-energy extremal (engine costate p = -lam, Cartesian)
P0 = np.array([1.13382126, 1.53088608, 0.00156797, 0.71235231, 1.84966948, -0.1383337, -0.58462885])


def _fd_check(tr, p0, eps, tf):
    pars = tr.params(eps)
    z0 = tr.z0(p0)
    res = tr.flow(0.0, z0, tf, pars)
    Phi = res.stm
    d = z0.size
    Pfd = np.empty((d, d))
    for j in range(d):
        h = 1e-6 * max(1.0, abs(z0[j]))
        e = np.zeros(d)
        e[j] = h
        Pfd[:, j] = (tr.plain(0.0, z0 + e, tf, pars).zf - tr.plain(0.0, z0 - e, tf, pars).zf) / (2 * h)
    err = np.max(np.abs(Phi - Pfd)) / np.max(np.abs(Pfd))
    return err, res


def _p0_in(name, pb):
    sc = pb.scaling
    r0, v0 = np.array(pb.r0) / sc.length, np.array(pb.v0) / sc.velocity
    return map_costate(P0, "cartesian", name, r0, v0)


CASES = [
    ("cartesian", "energy", False, 0.1),
    ("cartesian", "fuel", True, 0.0),
    ("cartesian", "time", False, 1.0),
    pytest.param("mee", "time", False, 1.0, marks=pytest.mark.slow),
    # heyoka compiles these variational systems slowly (minutes): long-run tier
    pytest.param("mee", "energy", False, 0.1, marks=pytest.mark.reference),
    pytest.param("mee", "fuel", True, 0.0, marks=pytest.mark.reference),
    pytest.param("equinoctial", "time", False, 1.0, marks=pytest.mark.reference),
    pytest.param("keplerian", "time", False, 1.0, marks=pytest.mark.reference),
]


@pytest.mark.parametrize("name,objective,bb,eps", CASES)
def test_stm_equals_finite_differences(name, objective, bb, eps):
    pb = earth_mars()
    if objective == "time":
        pb = pb.with_tof(None)
    tr = Transcription(pb, name, objective, bb)
    p0 = _p0_in(name, pb) if name != "cartesian" else P0
    err, res = _fd_check(tr, p0, eps, 6.0)
    assert err < 1e-6
    if objective != "time":
        assert len(res.switch_times) >= 2  # the jumps (or regime changes) are exercised


def test_element_sets_agree_on_the_flow():
    """Same extremal propagated in Cartesian and MEE: same final position and mass."""
    pb = earth_mars()
    out = {}
    for name in ("cartesian", "mee"):
        tr = Transcription(pb, name, "energy")
        p0 = _p0_in(name, pb) if name != "cartesian" else P0
        zf = tr.plain(0.0, tr.z0(p0), 6.0, tr.params(0.1)).zf
        r, _ = E.get(name).to_cartesian(zf[:6], 1.0)
        out[name] = (r, zf[6])
    assert np.allclose(out["cartesian"][0], out["mee"][0], atol=1e-8)
    assert abs(out["cartesian"][1] - out["mee"][1]) < 1e-9
