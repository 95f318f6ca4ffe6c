"""Normal gravity (GRS 1980, the paper's formula) for the report's arithmetic.

    g = g0 (1 + b1 sin^2(phi) - b2 sin^2(2 phi)) - K_H H

The GravitySource FMU evaluates the same formula; this module is only where
the harness does the arithmetic by hand to check the FMU and the paper.
"""
from __future__ import annotations

import math

GAMMA_EQUATOR = 9.780327  # m/s^2, GRS 1980
BETA1 = 0.0053024
BETA2 = 5.8e-6
FREE_AIR_GRADIENT = 3.086e-6  # 1/s^2


def normal_gravity(
    latitude: float,
    height: float = 0.0,
    gamma_equator: float = GAMMA_EQUATOR,
    beta1: float = BETA1,
    beta2: float = BETA2,
    free_air_gradient: float = FREE_AIR_GRADIENT,
) -> float:
    """Gravity in m/s^2 at `latitude` (deg) and `height` (m) above the ellipsoid."""
    phi = math.radians(latitude)
    return gamma_equator * (1.0 + beta1 * math.sin(phi) ** 2 - beta2 * math.sin(2.0 * phi) ** 2) - free_air_gradient * height
