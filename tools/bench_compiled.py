#!/usr/bin/env python3
"""The compiled-path candidates for long runs, side by side in one run (a benchmark, not a test).

    PYTHONPATH=. .venv/bin/python tools/bench_compiled.py                  # 300 s at 1 kHz, every candidate
    PYTHONPATH=. .venv/bin/python tools/bench_compiled.py --duration 30 --json
    PYTHONPATH=. .venv/bin/python tools/bench_compiled.py --no-libcosim    # skip the two slow libcosim runs

The Kyiv bench (ADXL335_typical, Kyiv, ArduinoUNO: noise on) on the native FMUs, each
candidate timed over the whole run (instantiation included), one after the other in
one process (libcosim in child processes: it ends its process when an FMU fails):

  chain/plain     harness.chain with the plain engine (fmu.Instance calls): the reference
  chain/python    the same loop as bare ctypes calls into numpy rows
  chain/compiled  the same loop in C (harness/chain_loop.c): no Python call per step
  container/C     fmpy's container FMU holding the three FMUs, stepped by the same C loop
  container/py    the container FMU stepped from Python (bare ctypes, a call per step)
  libcosim/ssp    build/native/KyivBench.ssp in libcosim (a Jacobi master: the ADC converts
                  the accelerometer's previous output, so its samples differ by design)
  libcosim/cont   the container FMU as libcosim's one slave (time-series observer)

Every candidate's samples are compared with chain/plain's, bit for bit.  The floor is
300 000 (duration x rate) fmi2DoSteps of each native FMU timed in a C loop
(tools/bench_native.py's bench_dostep.c); each candidate is reported as a multiple of it.
The container FMU is built here in a temporary directory from the native FMUs: fmpy
0.3.32 writes FMI 2 type names ("Real") for connections in container.json, which its own
runner refuses (it reads FMI 3 names, "Float64"), so the file is corrected on the way.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from harness import chain, ssp_pack, stepping  # noqa: E402
from harness.fmu import Instance, fmu_path  # noqa: E402

PRESETS = ("ADXL335_typical", "Kyiv", "ArduinoUNO")
GUID = "{6d1f4f7e-2b4c-4b8e-9d16-adx1f0c0a016}"


# -- the container FMU ------------------------------------------------------------------------
def build_container(dest: Path, rate: float) -> Path:
    """fmpy's container FMU of the three native FMUs, wired as the SSD says; every parameter,
    unconnected input and output exposed as `component.variable`; internal step 1/rate."""
    from fmpy import read_model_description
    from fmpy.container_fmu import Configuration
    from fmpy.container_fmu.cli import create_container_fmu
    from fmpy.container_fmu.config import Component, Connection
    from fmpy.model_description import CoSimulation, ModelDescription, ModelVariable, Unknown

    comps, mds = {}, {}
    for name, ident in chain.COMPONENTS.items():
        path = fmu_path(ident, True)
        mds[name] = read_model_description(str(path))
        comps[name] = Component(name=name, filename=path, modelDescription=mds[name])
    md = ModelDescription(fmiVersion="2.0", modelName="KyivBenchContainer", instantiationToken=GUID)
    md.coSimulation = CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=1.0 / rate,
                                   canHandleVariableCommunicationStepSize=True)
    # the container's value reference 0 is its time
    md.modelVariables.append(ModelVariable(name="time", type="Real", causality="independent", variability="continuous"))
    conns = ssp_pack.connections()
    connected = {(e, ec) for _, _, e, ec in conns}
    mapping = {}
    for name in chain.COMPONENTS:
        for v in mds[name].modelVariables:
            if v.causality not in ("output", "parameter", "input") or (name, v.name) in connected:
                continue
            cv = ModelVariable(name=f"{name}.{v.name}", type=v.type, causality=v.causality, variability=v.variability)
            if v.causality == "output":
                cv.initial = v.initial
                md.outputs.append(Unknown(variable=cv))
                md.initialUnknowns.append(Unknown(variable=cv))  # every output is calculated
            else:
                cv.start = v.start
                cv.initial = v.initial if v.causality == "parameter" else None
            md.modelVariables.append(cv)
            mapping[cv] = [(comps[name], v)]
    variables = {n: {v.name: v for v in m.modelVariables} for n, m in mds.items()}
    connections = [Connection(comps[s], [variables[s][sc]], comps[e], [variables[e][ec]]) for s, sc, e, ec in conns]
    cfg = Configuration(parallelDoStep=False, modelDescription=md, components=list(comps.values()),
                        connections=connections, variableMappings=mapping)
    with tempfile.TemporaryDirectory(prefix="adxl_container_") as tmp:
        raw, unzip = Path(tmp) / "raw.fmu", Path(tmp) / "unzip"
        unzip.mkdir()  # create_container_fmu empties it first
        create_container_fmu(cfg, unzip, raw)
        fmi3_names = {"Real": "Float64", "Integer": "Int32"}
        with zipfile.ZipFile(raw) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                if item.filename == "Container.zip":  # fmpy zips its own archive into itself
                    continue
                data = zin.read(item)
                if item.filename == "resources/container.json":
                    cj = json.loads(data)
                    for c in cj["connections"]:
                        c["variableType"] = fmi3_names.get(c["variableType"], c["variableType"])
                    data = json.dumps(cj, indent=1).encode()
                zout.writestr(item, data)
    return dest


def container_start() -> dict:
    starts = {"gravity": chain.resolve(PRESETS[1], "GravitySource"),
              "accelerometer": chain.resolve(PRESETS[0], "Accelerometer"),
              "adc": chain.resolve(PRESETS[2], "ArduinoADC")}
    return {f"{c}.{k}": v for c, d in starts.items() for k, v in d.items()}


def container_run(fmu: Path, n: int, rate: float, engine: str) -> dict[str, np.ndarray]:
    """n samples (the initial one first) of the container FMU stepped by a stepping loop."""
    with Instance(fmu, "bench", start=container_start()) as inst:
        outs = [v for v in inst.md.modelVariables if v.causality == "output"]
        reals = [v for v in outs if v.type == "Real"]
        ints = [v for v in outs if v.type == "Integer"]
        functions = {name: inst.c_function(name)[0] for name in ("fmi2DoStep", "fmi2SetReal", "fmi2GetReal", "fmi2GetInteger")}
        spec = stepping.NodeSpec(functions, inst.c_function("fmi2DoStep")[1], [], [], [v.valueReference for v in reals], 0,
                                 [v.valueReference for v in ints], 0)
        loop = stepping.CompiledLoop([spec]) if engine == "compiled" else stepping.PythonLoop([spec])
        real, integer = np.empty((len(reals), n)), np.empty((len(ints), n), dtype=np.int64)
        real[:, 0] = inst.get(*[v.name for v in reals])
        integer[:, 0] = inst.get(*[v.name for v in ints])
        loop.run(0.0, 1.0 / rate, real, integer, 1, n - 1)
    out = {v.name.split(".", 1)[1]: real[j] for j, v in enumerate(reals)}
    out.update({v.name.split(".", 1)[1]: integer[j] for j, v in enumerate(ints)})
    return out


# -- libcosim (child processes) --------------------------------------------------------------
def libcosim_child(kind: str, path: str, n: int, rate: float, out: str) -> None:
    """Run the SSP or the container in libcosim; the time of simulate_until and the samples 1..n-1 to `out`."""
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    step_ns = int(round(1e9 / rate))
    if kind == "ssp":
        ex = CosimExecution.from_ssp_file(path, step_size=step_ns)
        slaves = {name: ex.slave_index_from_instance_name(name) for name in chain.COMPONENTS}
        names = {(name, v.name.decode()): v for name, i in slaves.items() for v in ex.slave_variables(i)}
    else:
        ex = CosimExecution.from_step_size(step_ns)
        i = ex.add_local_slave(CosimLocalSlave(fmu_path=path, instance_name="bench"))
        slaves = {"bench": i}
        variables = {v.name.decode(): v for v in ex.slave_variables(i)}
        setters = {CosimVariableType.REAL.value: (ex.real_initial_value, float),
                   CosimVariableType.INTEGER.value: (ex.integer_initial_value, int),
                   CosimVariableType.BOOLEAN.value: (ex.boolean_initial_value, bool)}
        for k, v in container_start().items():
            fn, cast = setters[variables[k].type]
            fn(i, variables[k].reference, cast(v))
        names = {("bench", k): v for k, v in variables.items()}
    outputs = [(comp, name, v) for (comp, name), v in names.items() if v.causality == CosimVariableCausality.OUTPUT.value]
    obs = CosimObserver.create_time_series(buffer_size=n + 1)
    ex.add_observer(obs)
    for comp, name, v in outputs:
        obs.start_time_series(slaves[comp], v.reference, CosimVariableType(v.type))
    t0 = time.perf_counter()
    if not ex.simulate_until((n - 1) * step_ns):
        raise RuntimeError("libcosim stopped early")
    seconds = time.perf_counter() - t0
    series = {}
    for comp, name, v in outputs:
        read = obs.time_series_integer_samples if v.type == CosimVariableType.INTEGER.value else obs.time_series_real_samples
        _, _, vals = read(slaves[comp], v.reference, from_step=1, sample_count=n - 1)
        series[name.split(".", 1)[-1]] = np.asarray(vals)
    np.savez(out, seconds=seconds, **series)


def libcosim_run(kind: str, path: Path, n: int, rate: float) -> tuple[float, dict]:
    with tempfile.TemporaryDirectory(prefix="adxl_lc_") as tmp:
        out = Path(tmp) / "out.npz"
        proc = subprocess.run([sys.executable, __file__, "--libcosim-child", kind, str(path), str(n), repr(rate), str(out)],
                              capture_output=True, text=True, cwd=ROOT)
        if proc.returncode != 0:
            raise RuntimeError(f"libcosim {kind}: {proc.stderr.strip()[-400:]}")
        with np.load(out) as d:
            return float(d["seconds"]), {k: d[k] for k in d.files if k != "seconds"}


# -- the comparison ----------------------------------------------------------------------------
def same(a: dict, ref: dict, first: int = 0) -> bool:
    """Every output of `a` equal to the reference's samples first.. (bit for bit)."""
    keys = [k for k in ref if k != "time"]
    return all(k in a and np.array_equal(np.asarray(a[k], dtype=float), np.asarray(ref[k][first:first + len(a[k])], dtype=float))
               for k in keys)


def run(duration: float, rate: float, libcosim: bool) -> dict:
    import bench_native  # tools/, beside this file

    n = int(round(duration * rate))
    floor = bench_native.c_loop_costs(n)
    floor_s = n * sum(c["doStep_ns"] for c in floor.values()) * 1e-9
    result = {"duration_s": duration, "rate_hz": rate, "steps": n, "c_loop_doStep_ns": floor,
              "floor_s": floor_s, "candidates": {}}

    def add(name, seconds, samples, ref, first=0, note=""):
        result["candidates"][name] = {"seconds": seconds, "us_per_step": 1e6 * seconds / n, "vs_floor": seconds / floor_s,
                                      "identical_to_plain": None if ref is None else bool(same(samples, ref, first)),
                                      "note": note}
        print(f"  {name}: {seconds:.3f} s", file=sys.stderr, flush=True)

    samples = {}
    for engine in ("plain", "python", "compiled"):
        t0 = time.perf_counter()
        samples[engine] = chain.simulate(*PRESETS, duration, rate, native=True, engine=engine)
        add(f"chain/{engine}", time.perf_counter() - t0, samples[engine], None if engine == "plain" else samples["plain"])
    ref = samples["plain"]
    with tempfile.TemporaryDirectory(prefix="adxl_container_") as tmp:
        fmu = build_container(Path(tmp) / "KyivBenchContainer.fmu", rate)
        for engine, label in (("compiled", "container/C"), ("python", "container/py")):
            t0 = time.perf_counter()
            out = container_run(fmu, n, rate, engine)
            add(label, time.perf_counter() - t0, out, ref)
        if libcosim:
            seconds, out = libcosim_run("ssp", ROOT / "build" / "native" / "KyivBench.ssp", n, rate)
            add("libcosim/ssp", seconds, out, ref, first=1,
                note="Jacobi master: the ADC converts the accelerometer's previous output")
            seconds, out = libcosim_run("container", fmu, n, rate)
            add("libcosim/cont", seconds, out, ref, first=1, note="simulate_until alone")
    result["machine"] = {"platform": platform.platform(), "cpus": os.cpu_count(), "load_average": list(os.getloadavg())}
    return result


def render(r: dict) -> str:
    lines = [f"Kyiv bench on the native FMUs, {r['duration_s']:g} s at {r['rate_hz']:g} Hz = {r['steps']} steps; "
             f"floor: {r['steps']} doSteps of the three FMUs in a C loop = {r['floor_s'] * 1e3:.1f} ms "
             "(" + ", ".join(f"{k} {v['doStep_ns']:.0f} ns" for k, v in r["c_loop_doStep_ns"].items()) + ")",
             f"{'candidate':<15} {'seconds':>9} {'us/step':>9} {'x floor':>9}  same samples as chain/plain"]
    for name, c in r["candidates"].items():
        same_ = {None: "(reference)", True: "yes", False: "NO"}[c["identical_to_plain"]]
        lines.append(f"{name:<15} {c['seconds']:>9.3f} {c['us_per_step']:>9.3f} {c['vs_floor']:>9.1f}  {same_}"
                     + (f"  ({c['note']})" if c["note"] else ""))
    m = r["machine"]
    lines.append(f"{m['platform']}, {m['cpus']} CPUs, load average {' '.join(f'{x:.2f}' for x in m['load_average'])}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=300.0, help="simulated seconds (default 300)")
    ap.add_argument("--rate", type=float, default=1000.0, help="communication rate in Hz (default 1000)")
    ap.add_argument("--no-libcosim", action="store_true", help="skip the libcosim candidates")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ap.add_argument("--libcosim-child", nargs=5, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.libcosim_child:
        kind, path, n, rate, out = a.libcosim_child
        libcosim_child(kind, path, int(n), float(rate), out)
        return 0
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    r = run(a.duration, a.rate, not a.no_libcosim)
    print(json.dumps(r, indent=1) if a.json else render(r))
    ok = all(c["identical_to_plain"] is not False for name, c in r["candidates"].items() if name != "libcosim/ssp")
    return 0 if ok else 1


if __name__ == "__main__":
    shutil.which("gcc") or sys.exit("gcc is needed for the C loop floor (tools/bench_dostep.c)")
    sys.exit(main())
