"""Orbital-mechanics core: pure functions on floats and numpy arrays, SI units."""

from lawden.orbits.j2 import argp_rate, mean_anomaly_rate, raan_rate
from lawden.orbits.maneuvers import (
    combined_burn_dv,
    hohmann,
    plane_change_dv,
    tsiolkovsky_dv,
    tsiolkovsky_mass_ratio,
    vis_viva,
)

__all__ = [
    "raan_rate",
    "argp_rate",
    "mean_anomaly_rate",
    "vis_viva",
    "tsiolkovsky_dv",
    "tsiolkovsky_mass_ratio",
    "hohmann",
    "combined_burn_dv",
    "plane_change_dv",
]
