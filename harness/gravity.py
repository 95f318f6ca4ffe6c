"""Normal gravity (GRS 1980, the paper's formula) for the report's arithmetic.

    g = g0 (1 + b1 sin^2(phi) - b2 sin^2(2 phi)) - K_H H

One source of truth: the formula is the GravitySource's own
(`fmu_src/gravity/model.py`) and the default constants are the start values
of its definition, so the report's hand arithmetic and the FMU cannot drift.
"""
from __future__ import annotations

from fmu_src.gravity.definition import GRAVITY
from fmu_src.gravity.model import normal_gravity as _normal_gravity

CONSTANTS = ("gamma_equator", "beta1", "beta2", "free_air_gradient")
DEFAULTS = GRAVITY.starts("parameter")


def normal_gravity(latitude: float, height: float = 0.0, **constants: float) -> float:
    """Gravity in m/s^2 at `latitude` (deg) and `height` (m); constants default to GRS 1980."""
    unknown = set(constants) - set(CONSTANTS)
    if unknown:
        raise TypeError(f"unknown constants {sorted(unknown)}; expected {CONSTANTS}")
    c = {k: float(constants.get(k, DEFAULTS[k])) for k in CONSTANTS}
    return _normal_gravity(float(latitude), float(height), **c)


def from_values(values: dict) -> float:
    """Gravity for a GravitySource parameter dict (a preset's values); missing keys default."""
    p = {**DEFAULTS, **values}
    return normal_gravity(p["latitude"], p["height"], **{k: p[k] for k in CONSTANTS})
