"""Sampled extremal: the throttle on the engine's clamped eps-law arcs is eq. 18 of the paper."""

import numpy as np

from lawden.lowthrust.problem import earth_mars
from lawden.lowthrust.shooting import Transcription
from lawden.lowthrust.trajectory import sample

# a point of the Earth -> Mars minimum-energy extremal (engine costate p = -lam, Cartesian)
P0 = np.array([1.13382126, 1.53088608, 0.00156797, 0.71235231, 1.84966948, -0.1383337, -0.58462885])


def test_sampled_throttle_is_the_clipped_eps_law():
    tr = Transcription(earth_mars(), "cartesian", "energy")
    tr.tf = 6.0
    eps = 0.1
    traj = sample(tr, P0, eps=eps, n=200)
    law = np.clip((eps - traj.S) / (2.0 * eps), 0.0, 1.0)  # Gonzalo et al., eq. 18
    assert np.all(np.isfinite(traj.throttle))
    assert np.max(np.abs(traj.throttle - law)) < 1e-9
    # all three regimes are sampled (coast, full thrust, interior)
    assert np.any(traj.throttle == 0.0) and np.any(traj.throttle == 1.0)
    assert np.any((traj.throttle > 0.01) & (traj.throttle < 0.99))
