"""The step-cost benchmark's engine (the `bench` verb): every built FMU timed side by side.

Every FMU is instantiated once and all are measured in the same process, interleaved in
rounds (the order rotates each round), so that a noisy, shared machine slows them alike;
each figure is the median over the rounds of the mean per-call time in a round.  The
FMI calls themselves (fmpy's FMU2Slave and the bare ctypes functions) come from
`harness.fmu`, the one place that talks to FMI; the FMI 3.0 FMUs (build/fmi3/) go
through the same code as the FMI 2.0 ones.
"""
from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path

from fmu_src.models import PRODUCT_FIRST

from .errors import UserError
from .fmu import BUILD, INTEGER_TYPES, REAL_TYPES, Instance

STEP = 0.01  # s, the bench's communication step (100 Hz)
ACCEL_VS_EMPTY_MAX = 2.0  # target: Accelerometer set+step+get within 2x the Empty FMU's
NATIVE_VS_PYTHONFMU_MAX = 0.1  # target: the native Accelerometer's doStep within 1/10 of the pythonfmu one
EMPTY = "Empty"


@dataclass
class Subject:
    name: str
    kind: str  # pythonfmu, native, fmi3, reference
    path: Path
    inst: Instance = None
    real_in: list = field(default_factory=list)
    real_out: list = field(default_factory=list)
    int_out: list = field(default_factory=list)
    in_values: list = field(default_factory=list)
    do_step: list = field(default_factory=list)  # us per call, one per round
    bare_step: list = field(default_factory=list)  # the C function alone, without fmpy's Python wrapper
    set_step_get: list = field(default_factory=list)


def subjects(only=None) -> list[Subject]:
    """Every FMU that build.py made: python ones, the Empty reference, native ones."""
    found = []
    for model in PRODUCT_FIRST:
        ident = model.identifier
        p = BUILD / f"{ident}.fmu"
        if p.exists():
            found.append(Subject(ident, "pythonfmu", p))
    p = BUILD / "bench" / f"{EMPTY}.fmu"
    if p.exists():
        found.append(Subject(EMPTY, "reference", p))
    for p in sorted((BUILD / "native").glob("*.fmu")):
        found.append(Subject(f"native/{p.stem}", "native", p))
    for p in sorted((BUILD / "fmi3").glob("*.fmu")):
        found.append(Subject(f"fmi3/{p.stem}", "fmi3", p))
    if not any(s.name == EMPTY for s in found):
        raise UserError(f"{BUILD / 'bench' / 'Empty.fmu'} does not exist: run `python3 build.py build` first")
    if only:
        known = [s.name for s in found]
        bad = [n for n in only if n not in known]
        if bad:
            raise UserError(f"--only {bad[0]}: no such FMU; built: {', '.join(known)}")
        found = [s for s in found if s.name in only or s.name == EMPTY]
    return found


def _open(s: Subject) -> None:
    s.inst = Instance(s.path, name=s.name.replace("/", "_"))
    vars_ = s.inst.md.modelVariables
    s.real_in = [s.inst.vr(v.name) for v in vars_ if v.causality == "input" and v.type in REAL_TYPES]
    s.real_out = [s.inst.vr(v.name) for v in vars_ if v.causality == "output" and v.type in REAL_TYPES]
    s.int_out = [s.inst.vr(v.name) for v in vars_ if v.causality == "output" and v.type in INTEGER_TYPES]
    s.in_values = list(s.inst.raw.getReal(s.real_in)) if s.real_in else []


def _time_do_step(s: Subject, n: int) -> float:
    step = s.inst.raw.doStep
    t = s.inst.time
    t0 = time.perf_counter()
    for _ in range(n):
        step(t, STEP)
        t += STEP
    dt = time.perf_counter() - t0
    s.inst.time = t
    return dt / n * 1e6


def _time_bare_step(s: Subject, n: int) -> float:
    """fmi2DoStep (fmi3DoStep) through ctypes alone: fmpy's wrapper (status check, call logging)
    costs about a microsecond a call, which hides a native FMU's own cost."""
    fn, c, tail = s.inst.c_do_step()
    t = s.inst.time
    worst = 0
    t0 = time.perf_counter()
    for _ in range(n):
        status = fn(c, t, STEP, *tail)
        if status > worst:
            worst = status
        t += STEP
    dt = time.perf_counter() - t0
    s.inst.time = t
    if worst > 1:  # worse than fmi2Warning
        raise UserError(f"{s.name}: {s.inst.api.c('DoStep')} returned status {worst} during the benchmark: "
                        f"{s.inst.messages[-3:]}")
    return dt / n * 1e6


def _time_set_step_get(s: Subject, n: int) -> float:
    raw = s.inst.raw
    step, set_real, get_real, get_int = raw.doStep, raw.setReal, raw.getReal, raw.getInteger
    rin, vin, rout, iout = s.real_in, s.in_values, s.real_out, s.int_out
    t = s.inst.time
    t0 = time.perf_counter()
    for _ in range(n):
        if rin:
            set_real(rin, vin)
        step(t, STEP)
        t += STEP
        if rout:
            get_real(rout)
        if iout:
            get_int(iout)
    dt = time.perf_counter() - t0
    s.inst.time = t
    return dt / n * 1e6


def _time_call_floor(s: Subject, n: int) -> float:
    """A ctypes call into the FMU that does no work (fmi2GetTypesPlatform returns a constant):
    the floor under every bare call."""
    fn, _ = s.inst.c_function("fmi2GetTypesPlatform")
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def measure(subs: list[Subject], rounds: int, steps: int, progress=None) -> list[float]:
    """Fill each subject's per-round figures; returns the call floor per round (us)."""
    floor = []
    for s in subs:
        _open(s)
    try:
        for s in subs:  # warm-up: first calls load code and fill caches
            _time_do_step(s, min(steps, 200))
            _time_bare_step(s, min(steps, 200))
            _time_set_step_get(s, min(steps, 200))
        for r in range(rounds):
            order = subs[r % len(subs):] + subs[: r % len(subs)]
            for s in order:
                modes = [(s.do_step, _time_do_step), (s.bare_step, _time_bare_step), (s.set_step_get, _time_set_step_get)]
                for store, fn in (modes if r % 2 == 0 else modes[::-1]):
                    store.append(fn(s, steps))
            floor.append(_time_call_floor(subs[0], steps))
            if progress:
                progress(r + 1, rounds)
    finally:
        for s in reversed(subs):
            s.inst.close()
    return floor


def report(subs: list[Subject], rounds: int, steps: int, floor: list[float]) -> dict:
    med = {s.name: (statistics.median(s.do_step), statistics.median(s.set_step_get), statistics.median(s.bare_step))
           for s in subs}
    empty = med[EMPTY]
    fmus = []
    for s in subs:
        d, g, b = med[s.name]
        fmus.append({
            "name": s.name, "kind": s.kind, "path": str(s.path),
            "real_inputs": len(s.real_in), "outputs": len(s.real_out) + len(s.int_out),
            "do_step_us": d, "set_step_get_us": g, "do_step_bare_us": b,
            "do_step_vs_empty": d / empty[0], "set_step_get_vs_empty": g / empty[1], "do_step_bare_vs_empty": b / empty[2],
            "do_step_us_rounds": s.do_step, "set_step_get_us_rounds": s.set_step_get, "do_step_bare_us_rounds": s.bare_step,
        })
    def ratios(kind: str, base: str) -> dict:
        """identifier -> this kind's medians over the base's (base "": the pythonfmu FMU)."""
        out = {}
        for s in subs:
            if s.kind == kind:
                ident = s.name.split("/", 1)[1]
                ref = f"{base}/{ident}" if base else ident
                if ref in med:
                    out[ident] = {"do_step": med[s.name][0] / med[ref][0], "set_step_get": med[s.name][1] / med[ref][1],
                                  "do_step_bare": med[s.name][2] / med[ref][2]}
        return out

    native = ratios("native", "")
    acc = med.get("Accelerometer")
    acc_vs_empty = acc[1] / empty[1] if acc else None
    native_fmpy = {k: v["do_step"] for k, v in native.items()}
    native_bare = {k: v["do_step_bare"] for k, v in native.items()}
    return {
        "ok": True,
        "rounds": rounds,
        "steps_per_measurement": steps,
        "step_size_s": STEP,
        "statistic": "median over rounds of the mean per-call time in a round, microseconds",
        "call_floor_us": statistics.median(floor) if floor else None,
        "machine": {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count(),
                    "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None},
        "fmus": fmus,
        "ratios": {
            "accelerometer_vs_empty_set_step_get": acc_vs_empty,
            "accelerometer_vs_empty_do_step": acc[0] / empty[0] if acc else None,
            "native_vs_pythonfmu": native,
            "fmi3_vs_native": ratios("fmi3", "native"),  # the FMI 3.0 front against the FMI 2.0 one, same C model
        },
        "targets": {
            "accelerometer_vs_empty_set_step_get_max": ACCEL_VS_EMPTY_MAX,
            "native_vs_pythonfmu_do_step_max": NATIVE_VS_PYTHONFMU_MAX,
        },
        # the native target is the Accelerometer's (the product); the two bench FMUs cost
        # 2-4 us in pythonfmu, within a few ctypes calls of the floor, so theirs are shown only
        "met": {
            "accelerometer_vs_empty_within_2x": None if acc_vs_empty is None else acc_vs_empty <= ACCEL_VS_EMPTY_MAX,
            # the FMU's own doStep is the bare call; fmpy's Python wrapper costs ~0.7 us
            # per call whatever the FMU does, so it is reported but not the target
            "native_do_step_within_tenth": None if "Accelerometer" not in native_bare
            else native_bare["Accelerometer"] <= NATIVE_VS_PYTHONFMU_MAX,
            "native_do_step_through_fmpy_within_tenth": None if "Accelerometer" not in native_fmpy
            else native_fmpy["Accelerometer"] <= NATIVE_VS_PYTHONFMU_MAX,
            "native_do_step_through_fmpy_within_tenth_per_fmu": {k: v <= NATIVE_VS_PYTHONFMU_MAX
                                                                 for k, v in native_fmpy.items()} or None,
        },
    }


