"""The single-pole output filter: time constant, gain and phase at the bandwidth, step-size independence."""
from __future__ import annotations

import math

import numpy as np
import pytest

from accel_helpers import G_N, run, typical


def test_step_reaches_1_minus_1_over_e_after_tau(accelerometer):
    bw = 50.0
    tau = 1 / (2 * math.pi * bw)
    inst = accelerometer(**typical(), noise_enabled=False)  # settled at 0 g
    inst.set(az_in=G_N)
    n = 100
    out = run(inst, n, tau / n, ["az_out"])[:, 0]
    assert out[-1] == pytest.approx(1 - math.exp(-1), rel=1e-12)
    assert np.all(np.diff(out) > 0)  # monotonic, no overshoot


@pytest.mark.parametrize("axis,bw", [("x", 50.0), ("z", 550.0)])
def test_sine_at_bandwidth_is_3db_down_and_45_degrees_late(accelerometer, axis, bw):
    """Input held over each step at the step's midpoint value (so ZOH adds no delay)."""
    p = typical() | {f"bandwidth_{axis}": bw}
    inst = accelerometer(**p, noise_enabled=False)
    periods, per_period = 12, 400
    h = 1 / (bw * per_period)
    name = f"a{axis}_in"
    out_name = f"a{axis}_out"
    setter = inst.setter([name])
    getter = inst.getter([out_name])
    step = inst.raw.doStep
    ys, ts = [], []
    t = 0.0
    for k in range(periods * per_period):
        setter([0.5 * G_N * math.sin(2 * math.pi * bw * (t + h / 2))])
        step(t, h)
        t += h
        ys.append(getter()[0])
        ts.append(t)
    ts, ys = np.array(ts), np.array(ys)
    keep = ts > 4 / bw  # after the transient (exp(-4*2pi) ~ 1e-11)
    w = 2 * math.pi * bw
    # least-squares fit y = A sin(wt) + B cos(wt)
    M = np.column_stack([np.sin(w * ts[keep]), np.cos(w * ts[keep])])
    (A, B), *_ = np.linalg.lstsq(M, ys[keep], rcond=None)
    gain = math.hypot(A, B) / 0.5
    phase = math.degrees(math.atan2(B, A))
    assert gain == pytest.approx(1 / math.sqrt(2), rel=2e-3)
    assert phase == pytest.approx(-45.0, abs=0.2)


def test_result_independent_of_communication_step(accelerometer):
    """The filter and noise updates are exact for any h: same value at t = 0.1 s."""
    values = {}
    for h in (1e-4, 5e-4, 1e-3, 2e-3, 1e-2, 2.5e-2, 5e-2):
        inst = accelerometer(name=f"h{h}", **typical(), noise_enabled=False)
        inst.set(ax_in=0.3 * G_N, az_in=G_N)
        steps = round(0.1 / h)
        values[h] = run(inst, steps, h)[-1]
    ref = values[1e-4]
    for h, v in values.items():
        assert v == pytest.approx(ref, rel=1e-9), h


def test_variable_step_sizes_in_one_run(accelerometer):
    """Mixing step sizes gives the same state as uniform steps to the same time."""
    a = accelerometer(name="a", **typical(), noise_enabled=False)
    b = accelerometer(name="b", **typical(), noise_enabled=False)
    for inst in (a, b):
        inst.set(ay_in=-G_N)
    ya = run(a, 40, 0.005)[-1]
    for h in (0.05, 0.025, 0.05, 0.075):
        yb = run(b, 1, h)[-1]
    assert yb == pytest.approx(ya, rel=1e-9)
