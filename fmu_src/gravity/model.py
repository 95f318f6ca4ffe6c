"""The GravitySource's equations in plain Python floats, in a fixed order.

No FMI here.  A native twin evaluates the same expressions in the same order
(IEEE double, the same libm), so the two agree to the last bit:

configure (when parameters change):
    (s1, c1) = sincos_deg(latitude)
    (s2, c2) = sincos_deg(2.0 * latitude)
    g        = gamma_equator * (1.0 + beta1 * (s1 * s1) - beta2 * (s2 * s2))
               - free_air_gradient * height                       (left to right)
    (sr, cr) = sincos_deg(roll);  (sp, cp) = sincos_deg(pitch)
    gc = g * cp
    f  = (0.0 - g * sp, gc * sr, gc * cr)     # R^T (0, 0, g), R = Rz(yaw) Ry(pitch) Rx(roll)
               # (0.0 - x, not -x: no negative zero at pitch 0)
    w  = (2.0 * pi) * vibration_frequency
outputs at time t:
    if any vibration amplitude != 0:  v = sin(w * t);  a_i = f_i + A_i * v
    else:                             a_i = f_i
    g_local = g
step(t, h) returns the outputs at the float t + h.

`sincos_deg(d)` is exact at multiples of 90 degrees (so the named
orientations give exact zeros): if fmod(d, 90) == 0 it takes
k = int(fmod(d, 360) / 90) mod 4 (non-negative) and returns
(0, 1), (1, 0), (0, -1), (-1, 0) for k = 0..3; otherwise it returns
(sin(r), cos(r)) with r = d * (pi / 180.0).

The world frame has z up; the specific force of a board at rest is the
reaction to gravity, (0, 0, +g) in that frame.  Yaw turns the board about
the vertical and so changes nothing here; it is kept so that an orientation
is complete.
"""
from __future__ import annotations

import math
from typing import Optional

_TWO_PI = 2.0 * math.pi
_DEG = math.pi / 180.0
_QUADRANTS = ((0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0))


def sincos_deg(d: float) -> tuple[float, float]:
    """(sin, cos) of an angle in degrees, exact at multiples of 90 degrees."""
    if math.fmod(d, 90.0) == 0.0:
        k = int(math.fmod(d, 360.0) / 90.0) % 4
        return _QUADRANTS[k]
    r = d * _DEG
    return math.sin(r), math.cos(r)


def normal_gravity(latitude: float, height: float, gamma_equator: float, beta1: float, beta2: float, free_air_gradient: float) -> float:
    """GRS 1980 normal gravity with the free-air term (m/s^2), in the documented order."""
    s1, _ = sincos_deg(latitude)
    s2, _ = sincos_deg(2.0 * latitude)
    return gamma_equator * (1.0 + beta1 * (s1 * s1) - beta2 * (s2 * s2)) - free_air_gradient * height


def specific_force(g: float, roll: float, pitch: float) -> tuple[float, float, float]:
    """The static specific force (0, 0, g) of the world frame seen in the sensor frame."""
    sr, cr = sincos_deg(roll)
    sp, cp = sincos_deg(pitch)
    gc = g * cp
    return 0.0 - g * sp, gc * sr, gc * cr


class GravityModel:
    """No state: the outputs are a function of the parameters and the time."""

    def __init__(self) -> None:
        self.g = 0.0
        self.f = (0.0, 0.0, 0.0)
        self.amp = (0.0, 0.0, 0.0)
        self.w = 0.0
        self.vibrating = False

    def configure(self, p: dict) -> None:
        """Everything that does not depend on time, computed when parameters change."""
        self.g = normal_gravity(
            p["latitude"], p["height"], p["gamma_equator"], p["beta1"], p["beta2"], p["free_air_gradient"]
        )
        self.f = specific_force(self.g, p["roll"], p["pitch"])
        self.amp = (p["vibration_amplitude_x"], p["vibration_amplitude_y"], p["vibration_amplitude_z"])
        self.w = _TWO_PI * p["vibration_frequency"]
        self.vibrating = self.amp != (0.0, 0.0, 0.0)

    @staticmethod
    def inputs_ok() -> bool:
        return True  # no inputs

    @staticmethod
    def check_inputs() -> Optional[str]:
        return None

    def outputs(self, t: float) -> tuple:
        """(ax, ay, az, g_local) at time t."""
        fx, fy, fz = self.f
        if self.vibrating:
            v = math.sin(self.w * t)
            ax, ay, az = self.amp
            return fx + ax * v, fy + ay * v, fz + az * v, self.g
        return fx, fy, fz, self.g

    def initialize(self, t: float) -> tuple:
        return self.outputs(t)

    def step(self, t: float, h: float) -> tuple:
        return self.outputs(t + h)

    def get_state(self) -> list:
        return []

    def set_state(self, state) -> None:
        pass
