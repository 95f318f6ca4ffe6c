"""Damaged serialized states are refused, on both builds (issue 14, item 5).

The native build checks a checksum of its serialized state; the pythonfmu build's guard now
does too (before, of 300 single-bit flips 82 were accepted and 38 of those silently changed
the model, one set bias_x to 8 g).  Random single-bit flips, fixed seed: every one refused,
and the instance comes back with the good state afterwards.
"""
from __future__ import annotations

import random

import pytest

from harness.fmu import FmuError, Instance
from native_helpers import native, pythonfmu

BUILDS = {"pythonfmu": pythonfmu, "native": native}
OUT = ["ax_out", "ay_out", "az_out", "vx_out", "vy_out", "vz_out"]


@pytest.mark.parametrize("build", list(BUILDS))
def test_random_single_bit_flips_are_refused(build):
    start = {"az_in": 9.80665, "seed": 7, "bias_x": 0.01}
    with Instance(BUILDS[build]("Accelerometer"), name="flips", start=start) as inst:
        for _ in range(3):
            inst.step(0.01)
        good = inst.get_state()
        blob = inst.serialize(good)
        inst.step(0.01)
        expected = inst.get(*OUT)
        rng = random.Random(14)
        accepted = []
        for _ in range(300):
            bit = rng.randrange(8 * len(blob))
            bad = bytearray(blob)
            bad[bit // 8] ^= 1 << (bit % 8)
            try:
                inst.free_state(inst.deserialize(bytes(bad)))
                accepted.append(bit)
            except FmuError as e:
                assert e.call == "fmi2DeSerializeFMUstate" and e.status == "error" and e.messages
            inst.set_state(good)  # out of the error state
        assert not accepted, f"{len(accepted)} of 300 damaged states accepted (bits {accepted[:10]}...)"
        restored = inst.deserialize(blob)  # the undamaged bytes still load and replay exactly
        inst.set_state(restored)
        inst.time = good.time
        inst.step(0.01)
        assert inst.get(*OUT) == expected


@pytest.mark.parametrize("build", list(BUILDS))
def test_another_models_serialized_state_is_refused(build):
    with Instance(BUILDS[build]("GravitySource"), name="g") as g:
        blob = g.serialize(g.get_state())
    with Instance(BUILDS[build]("Accelerometer"), name="a") as a:
        with pytest.raises(FmuError) as e:
            a.deserialize(blob)
        assert e.value.call == "fmi2DeSerializeFMUstate"
