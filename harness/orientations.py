"""Named board orientations -> the GravitySource's roll, pitch, yaw (degrees).

The GravitySource turns the world's specific force (0, 0, +g), z up, into the
sensor frame with R = Rz(yaw) Ry(pitch) Rx(roll) (sensor to world):
f = g (-sin(pitch), cos(pitch) sin(roll), cos(pitch) cos(roll)).  Each name
says which sensor axis points up, i.e. reads +g:

    z-up   (0, 0, +g)  roll 0,    pitch 0       z-down (0, 0, -g)  roll 180
    x-up   (+g, 0, 0)  pitch -90                x-down (-g, 0, 0)  pitch +90
    y-up   (0, +g, 0)  roll +90                 y-down (0, -g, 0)  roll -90

Yaw is 0 in all of them (it turns the board about the vertical and does not
change a static reading).
"""
from __future__ import annotations

from types import MappingProxyType
from typing import Mapping

from .errors import UserError

_TABLE = {
    "z-up": (0.0, 0.0, 0.0),
    "z-down": (180.0, 0.0, 0.0),
    "x-up": (0.0, -90.0, 0.0),
    "x-down": (0.0, 90.0, 0.0),
    "y-up": (90.0, 0.0, 0.0),
    "y-down": (-90.0, 0.0, 0.0),
}

NAMES: tuple[str, ...] = tuple(_TABLE)

# name -> (index of the axis that reads +-g, its sign)
UP_AXIS: Mapping[str, tuple[int, int]] = MappingProxyType(
    {name: ("xyz".index(name[0]), 1 if name.endswith("-up") else -1) for name in NAMES}
)


def angles(name: str) -> dict[str, float]:
    """{'roll', 'pitch', 'yaw'} in degrees for a named orientation (UserError if unknown)."""
    if name not in _TABLE:
        raise UserError(f"unknown orientation {name!r}; known orientations: {', '.join(NAMES)}")
    roll, pitch, yaw = _TABLE[name]
    return {"roll": roll, "pitch": pitch, "yaw": yaw}


def expected_force(name: str, g: float) -> tuple[float, float, float]:
    """The specific force (m/s^2) an orientation should give for local gravity g."""
    axis, sign = UP_AXIS[name] if name in UP_AXIS else (None, None)
    if axis is None:
        angles(name)  # raises the UserError listing the names
    f = [0.0, 0.0, 0.0]
    f[axis] = sign * g
    return f[0], f[1], f[2]
