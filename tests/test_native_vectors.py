"""Bit-identical outputs: the pythonfmu and the native FMUs against the shared vectors.

tests/vectors/<Model>/<scenario>_{in,out}.csv hold the inputs, start values and
the outputs the pythonfmu FMU gave (tools/make_vectors.py).  Both FMUs must
reproduce every output double exactly (compared as repr(), which is exact).
"""
from __future__ import annotations

import math
import re

import pytest

from native_helpers import MODELS, all_vector_ids, compile_variant, native, pythonfmu, vectors

IDS = all_vector_ids()


def _first_difference(got: list[list[str]], want: list[list[str]], outputs: list[str]) -> str:
    if len(got) != len(want):
        return f"{len(got)} rows, expected {len(want)}"
    for i, (g, w) in enumerate(zip(got, want)):
        if g != w:
            cols = [f"{name}: {a} != {b}" for name, a, b in zip(["time", *outputs], g, w) if a != b]
            return f"row {i}: " + "; ".join(cols)
    return ""


@pytest.mark.parametrize("model,scenario", IDS, ids=[f"{m}-{s}" for m, s in IDS])
def test_native_reproduces_vector(model, scenario):
    mv = vectors()
    vec = mv.read(model, scenario)
    got = mv.run(native(model), vec)
    assert got == vec.expected, _first_difference(got, vec.expected, vec.outputs)


@pytest.mark.parametrize("model,scenario", IDS, ids=[f"{m}-{s}" for m, s in IDS])
def test_pythonfmu_reproduces_vector(model, scenario):
    mv = vectors()
    vec = mv.read(model, scenario)
    got = mv.run(pythonfmu(model), vec)
    assert got == vec.expected, _first_difference(got, vec.expected, vec.outputs)


def test_vector_inputs_are_current():
    """The committed inputs are what the scenarios (and today's presets) give: no stale vector."""
    mv = vectors()
    made = {(v.model, v.scenario): v for v in mv.all_vectors()}
    assert set(made) == set(IDS), "run tools/make_vectors.py: scenarios and files differ"
    for key, vec in made.items():
        p_in, _ = vec.paths()
        assert p_in.read_text() == mv.in_csv(vec), f"{p_in.name} is stale: run tools/make_vectors.py"


def test_suite_covers_what_issue_6_asks():
    from harness import presets

    names = {s for m, s in IDS if m == "Accelerometer"}
    for needed in ("static_orientations", "step", "sine_sweep", "variable_steps", "supply_ramp",
                   "temperature_ramp", "self_test", "clipping"):
        assert needed in names
    for model in MODELS:
        for p in presets.for_component(model):
            assert (model, f"preset_{p}") in IDS, f"no vector for preset {p}"


def test_vectors_exercise_what_they_claim():
    """The scenarios are not flat: the clip scenario clips, the sweep passes the corner, steps vary."""
    mv = vectors()
    clip = mv.read("Accelerometer", "clipping")
    v = [float(r[4]) for r in clip.expected]  # vx_out
    assert min(v) == 0.1 and max(v) == 3.0 - 0.2  # swing_low and Vs - swing_high_margin reached
    hs = {row[1] for row in mv.read("Accelerometer", "variable_steps").rows}
    assert len(hs) >= 8 and min(hs) <= 1e-5 and max(hs) >= 0.5
    sweep = mv.read("Accelerometer", "sine_sweep")
    ax = [float(r[1]) for r in sweep.expected]
    early, late = ax[1:101], ax[-100:]  # 5-55 Hz at the start, about 200-250 Hz at the end
    # a single pole at 50 Hz: |H| about 1 below 50 Hz and about 50/225 near the end
    assert max(early) > 0.8 and max(late) < 0.4
    st = mv.read("Accelerometer", "self_test")
    vx = [float(r[4]) for r in st.expected]
    # 50 Hz filter, 1 ms steps: after 100 steps of self-test x is -1.083 g * 0.3 V/g lower
    assert vx[149] - vx[49] == pytest.approx(-0.325, abs=0.01)


@pytest.mark.skipif("fma" not in open("/proc/cpuinfo").read(), reason="the CPU has no FMA")
def test_fused_multiply_add_would_be_caught(tmp_path):
    """The vectors see a single rounding: gcc allowed to fuse (-march=native -ffp-contract=fast)
    breaks them unless model.c's pragma (fp_exact.h) forbids it, and with the pragma they hold."""
    mv = vectors()
    vec = mv.read("Accelerometer", "step")
    flags = ["-march=native", "-ffp-contract=fast"]
    with_pragma = compile_variant("Accelerometer", tmp_path, flags)
    assert mv.run(with_pragma, vec) == vec.expected
    src = (tmp_path / "model.c")
    src.write_text(re.sub(r'#include "fp_exact.h"', "", (mv.ROOT / "fmu_src/accelerometer/model.c").read_text()))
    (tmp_path / "fused").mkdir()
    fused = compile_variant("Accelerometer", tmp_path / "fused", flags, model_c=src)
    got = mv.run(fused, vec)
    assert got != vec.expected
    # ... and the difference is rounding, not a bug: a few ulps
    worst = max(abs(float(a) - float(b)) / max(abs(float(b)), 1e-300)
                for g, w in zip(got, vec.expected) for a, b in zip(g[1:], w[1:]))
    assert 0.0 < worst < 1e-12 and math.isfinite(worst)
