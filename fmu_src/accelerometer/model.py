"""The Accelerometer's equations (MODEL.md, eqs. 1-9), in plain Python floats.

No FMI here: `configure` takes the parameter values by name, `initialize` and
`step` take the inputs in the definition's order and return the outputs in
the definition's order.  The native model.c evaluates the same expressions in
the same order, so the two agree to the last bit; keep them in step.
"""
from __future__ import annotations

import math
from typing import Optional

from ..common.rng import Generator
from ..common.variables import G_N
from .definition import AXES

_HALF_PI = math.pi / 2.0
_TWO_PI = 2.0 * math.pi


class AccelerometerModel:
    """State: the filter states s_i, the noise states n_i and the generator."""

    def __init__(self) -> None:
        self.s = [0.0, 0.0, 0.0]
        self.n = [0.0, 0.0, 0.0]
        self.rng: Optional[Generator] = None
        self._h = -1.0  # step size the decay factors below were computed for
        self._decay: list[tuple[float, float]] = []

    # -- parameters ---------------------------------------------------------
    def configure(self, p: dict) -> None:
        """Copy the parameters into per-axis tuples (done when they change)."""
        self.channels = int(p["channels"])
        self.vs_ref = p["supply_reference"]
        self.sens_nominal = p["sensitivity_nominal"]
        self.swing_low = p["swing_low"]
        self.swing_margin = p["swing_high_margin"]
        self.noise_on = bool(p["noise_enabled"])
        fs = p["full_scale"]
        axes = []
        for i in range(self.channels):
            a = AXES[i]
            j, k = [m for m in range(3) if m != i]  # the two other axes, ascending
            cj = p[f"misalignment_{a}{AXES[j]}"] + p[f"cross_axis_{a}{AXES[j]}"]
            ck = p[f"misalignment_{a}{AXES[k]}"] + p[f"cross_axis_{a}{AXES[k]}"]
            bw = p[f"bandwidth_{a}"]
            axes.append(
                (
                    i, j, k, cj, ck,
                    p[f"nonlinearity_{a}"] / fs,
                    p[f"bias_{a}"], p[f"tc_bias_{a}"], p[f"self_test_{a}"],
                    p[f"sensitivity_{a}"], p[f"tc_sensitivity_{a}"],
                    p[f"noise_density_{a}"] * math.sqrt(_HALF_PI * bw),  # sigma at Vs_ref
                    1.0 / (_TWO_PI * bw),  # tau
                )
            )
        self.axes = axes
        self._h = -1.0

    def seed(self, seed: int) -> None:
        self.rng = Generator(seed)

    # -- equations ----------------------------------------------------------
    def _inputs(self, ax, ay, az, T, Vs, st) -> list[float]:
        """Eqs. 1-4: the filter input x_i of every present axis."""
        u = (ax / G_N, ay / G_N, az / G_N)
        dT = T - 25.0
        r = Vs / self.vs_ref
        xs = []
        for i, j, k, cj, ck, nl, bias, tcb, stg, _s, _t, _n, _tau in self.axes:
            w = u[i] + cj * u[j] + ck * u[k]
            w = w + nl * w * w
            x = w + bias + tcb * dT
            if st:
                x = x + stg * r * r
            xs.append(x)
        return xs

    def _outputs(self, T, Vs) -> tuple:
        """Eqs. 7-9 from the present state: (a_x, a_y, a_z, v_x, v_y, v_z)."""
        out = [0.0] * 6
        half = Vs / 2.0
        r = Vs / self.vs_ref
        lo = self.swing_low
        hi = Vs - self.swing_margin
        scale = self.sens_nominal * Vs / self.vs_ref
        dT = T - 25.0
        s, n = self.s, self.n
        for ax in self.axes:
            i = ax[0]
            S = ax[9] * r * (1.0 + ax[10] * dT)
            v = half + S * (s[i] + n[i])
            if v < lo:
                v = lo
            if v > hi:
                v = hi
            out[i] = (v - half) / scale
            out[3 + i] = v
        return tuple(out)

    @staticmethod
    def inputs_ok(ax, ay, az, T, Vs, st) -> bool:
        """Fast test that every input is finite and the supply positive."""
        t = ax + ay + az + T + Vs
        return t - t == 0.0 and Vs > 0.0 and T > -273.15

    def outputs(self, t, ax, ay, az, T, Vs, st) -> tuple:
        return self._outputs(T, Vs)

    def check_inputs(self, ax, ay, az, T, Vs, st) -> Optional[str]:
        """Conditions that involve both inputs and parameters."""
        if self.swing_low >= Vs - self.swing_margin:
            return (
                f"swing_low = {self.swing_low!r} V is not below supply_voltage - swing_high_margin = "
                f"{Vs - self.swing_margin!r} V: the output swing is empty"
            )
        return None

    def initialize(self, t, ax, ay, az, T, Vs, st) -> tuple:
        """Filter settled on the start inputs, noise drawn from its stationary law."""
        xs = self._inputs(ax, ay, az, T, Vs, st)
        self.s = [0.0, 0.0, 0.0]
        self.n = [0.0, 0.0, 0.0]
        noise = self.noise_on
        g = self.rng
        for ax_, x in zip(self.axes, xs):
            i = ax_[0]
            self.s[i] = x
            if noise:
                self.n[i] = ax_[11] * (self.vs_ref / Vs) * g.normal()
        return self._outputs(T, Vs)

    def step(self, t, h, ax, ay, az, T, Vs, st) -> tuple:
        """Eqs. 1-9 over one communication step of length h (inputs held)."""
        if h != self._h:
            # sqrt(1 - exp(-2h/tau)) as sqrt(-expm1(-2h/tau)): the same number, without the
            # cancellation that freezes the noise for tiny h (1 - exp(-1e-300) is 0)
            self._decay = [
                (math.exp(-h / a[12]), math.sqrt(-math.expm1(-2.0 * h / a[12]))) for a in self.axes
            ]
            self._h = h
        xs = self._inputs(ax, ay, az, T, Vs, st)
        s, n = self.s, self.n
        noise = self.noise_on
        g = self.rng
        vr = self.vs_ref / Vs
        for a, x, (e, q) in zip(self.axes, xs, self._decay):
            i = a[0]
            s[i] = x + (s[i] - x) * e
            if noise:
                n[i] = n[i] * e + a[11] * vr * q * g.normal()
        return self._outputs(T, Vs)

    # -- state --------------------------------------------------------------
    def get_state(self) -> list:
        return [list(self.s), list(self.n), self.rng.get_state() if self.rng else None]

    def set_state(self, state) -> None:
        s, n, g = state
        self.s = [float(x) for x in s]
        self.n = [float(x) for x in n]
        if g is not None:
            if self.rng is None:
                self.rng = Generator(0)
            self.rng.set_state(g)
        self._h = -1.0
