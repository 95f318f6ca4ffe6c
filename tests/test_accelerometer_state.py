"""FMU state: get/set and serialize/deserialize replay bit for bit; instances stay independent."""
from __future__ import annotations

import numpy as np

from accel_helpers import G_N, run, typical


def test_get_set_state_replays_bit_identically(accelerometer):
    inst = accelerometer(az_in=G_N, seed=3)
    run(inst, 37, 0.01)  # odd number of normals drawn: the Box-Muller spare is pending
    state = inst.get_state()
    t0 = inst.time
    first = run(inst, 200, 0.004)
    inst.set_state(state)
    inst.time = t0
    again = run(inst, 200, 0.004)
    assert np.array_equal(first, again)


def test_serialized_state_replays_in_another_instance(accelerometer):
    a = accelerometer(name="a", ax_in=0.5 * G_N, seed=9, bias_y=0.1)
    run(a, 25, 0.01)
    blob = a.serialize(a.get_state())
    expected = run(a, 100, 0.01)
    b = accelerometer(name="b", seed=1)  # other seed, other parameters: all restored from the blob
    b.set_state(b.deserialize(blob))
    b.time = a.time - 1.0
    assert np.array_equal(run(b, 100, 0.01), expected)


def test_state_carries_tunable_parameters_and_inputs(accelerometer):
    inst = accelerometer(**typical(), noise_enabled=False)
    state = inst.get_state()
    inst.set(bias_x=0.25, ax_in=G_N)
    changed = run(inst, 20, 0.01)[-1]
    inst.set_state(state)
    restored = run(inst, 20, 0.01)[-1]
    assert changed[0] > 1.0 and restored[0] == 0.0


def test_a_second_instance_is_unaffected(accelerometer):
    solo = run(accelerometer(name="solo", seed=4, az_in=G_N), 300, 0.01)
    a = accelerometer(name="a", seed=4, az_in=G_N)
    b = accelerometer(name="b", seed=99, ax_in=-G_N, bandwidth_x=5.0)
    got = []
    for _ in range(300):  # interleaved, b doing different things
        got.append(run(a, 1, 0.01)[0])
        run(b, 1, 0.003)
    assert np.array_equal(np.array(got), solo)
