"""Reference results of the native Accelerometer in the FMI Cross-Check layout, for linux64 and win64.

    PYTHONPATH=. .venv/bin/python crosscheck/make_crosscheck.py          # rewrite the files
    PYTHONPATH=. .venv/bin/python crosscheck/make_crosscheck.py --check  # compare only
    ... --platform linux64                                              # one platform only

Writes crosscheck/fmus/2.0/cs/<platform>/adxl-fmu/<version>/Accelerometer/ with
Accelerometer_in.csv (the inputs; Boolean columns as 0/1, which the reference
importers' CSV readers require), Accelerometer_ref.csv (the outputs),
Accelerometer_ref.opt (start, stop, step, tolerance) and ReadMe.md, as the
FMI Cross-Check rules (github.com/modelica/fmi-cross-check) ask, and copies
build/native/Accelerometer.fmu beside them (the FMU is a build product and is
not committed: run `python3 build.py build` first).  The linux64 reference comes
from fmpy's simulate_fmu, i.e. the way an importing tool runs the FMU: fixed
communication steps, inputs sampled from the _in.csv at each communication
point, every parameter at its start value.  The win64 reference is the win64 DLL
run under Wine by the C driver of tests/c/, replaying exactly the calls fmpy made
for linux64 (recorded: every input value and every step), so the two folders hold
the same experiment on the two platforms.
"""
from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from fmu_src.accelerometer.definition import ACCELEROMETER  # noqa: E402
from fmu_src.common.variables import G_N  # noqa: E402

MODEL = ACCELEROMETER.name
PLATFORMS = ("linux64", "win64")


def platform_dir(platform: str) -> Path:
    """crosscheck/fmus/2.0/cs/<platform>/adxl-fmu/<version>/Accelerometer/."""
    return ROOT / "crosscheck" / "fmus" / "2.0" / "cs" / platform / "adxl-fmu" / ACCELEROMETER.version / MODEL


MODEL_DIR = platform_dir("linux64")
NATIVE_FMU = ROOT / "build" / "native" / f"{MODEL}.fmu"
START, STOP, STEP, REL_TOL = 0.0, 1.0, 0.001, 1e-4
INPUTS = ["ax_in", "ay_in", "az_in", "temperature", "supply_voltage", "self_test"]
G_KYIV = 9.8106  # m/s^2, the paper's local gravity


def inputs() -> list[list[float]]:
    """Rows of (time, ax_in, ay_in, az_in, temperature, supply_voltage, self_test), one per communication point.

    A 5 Hz 0.5 g shake along x (well inside the 50 Hz bandwidth), a 60 Hz
    0.2 g one along y (above it), gravity on z, the die warming by 10 K and the
    supply sagging from 3.0 to 2.9 V: every input path of the model moves but
    self_test, which stays 0 (a Boolean would be sampled, not interpolated,
    and importers differ on which side of a switch they take).
    """
    rows = []
    n = round((STOP - START) / STEP)
    for k in range(n + 1):
        t = START + k * STEP  # the points fmpy and other importers step to
        rows.append([
            t,
            0.5 * G_N * math.sin(2.0 * math.pi * 5.0 * t),
            0.2 * G_N * math.sin(2.0 * math.pi * 60.0 * t),
            G_KYIV,
            25.0 + 10.0 * k / n,
            3.0 - 0.1 * k / n,
            0.0,
        ])
    return rows


def _cell(name: str, x) -> str:
    """One value: repr() of the double (exact); Booleans as 0/1 (fmusim and the Compliance Checker read no 0.0)."""
    if name != "time" and ACCELEROMETER.var(name).type == "Boolean":
        return "1" if x else "0"
    return repr(float(x))


def _csv(names: list[str], rows) -> str:
    """Cross-check CSV: quoted names, then one row per time."""
    lines = [",".join(f'"{n}"' for n in names)]
    lines += [",".join(_cell(n, x) for n, x in zip(names, row)) for row in rows]
    return "\n".join(lines) + "\n"


def in_csv() -> str:
    return _csv(["time", *INPUTS], inputs())


def opt_text() -> str:
    return f"StartTime, {START!r}\nStopTime, {STOP!r}\nStepSize, {STEP!r}\nRelTol, {REL_TOL!r}\n"


def simulate(fmu: Path, in_path: Path) -> str:
    """The reference CSV text: the FMU run by fmpy from the _in.csv and the _ref.opt."""
    from fmpy import simulate_fmu
    from fmpy.util import read_csv

    outputs = ACCELEROMETER.names("output")
    result = simulate_fmu(
        str(fmu), start_time=START, stop_time=STOP, output_interval=STEP, relative_tolerance=REL_TOL,
        input=read_csv(str(in_path)), output=outputs,
    )
    return _csv(["time", *outputs], ([row[n] for n in ["time", *outputs]] for row in result))


README = """# Accelerometer (adxl-fmu {version}, native C, FMI 2.0 co-simulation, {platform})

A MEMS accelerometer model (ADXL335 typical values by default): three axes with
misalignment and cross-axis coupling, nonlinearity, offset, temperature
coefficients, self-test, ratiometric supply, a single-pole 50 Hz output filter,
Ornstein-Uhlenbeck noise from a seeded xoshiro256** generator, and output
clipping.  Inputs `ax_in`, `ay_in`, `az_in` (m/s2), `temperature` (degC),
`supply_voltage` (V), `self_test`; outputs `ax_out`.. (g) and `vx_out`.. (V).

## The reference

- `Accelerometer_in.csv`: a 5 Hz 0.5 g shake along x, a 60 Hz 0.2 g shake along
  y, 9.8106 m/s2 along z, the temperature rising 25 -> 35 degC and the supply
  falling 3.0 -> 2.9 V, `self_test` 0 (false) throughout, one row per
  communication point.
- `Accelerometer_ref.csv`: all six outputs at every communication point, {how}
  (co-simulation, fixed communication step `StepSize`, inputs set at each
  communication point, every parameter at its start value: ADXL335 typical,
  noise on, `seed` = 1).
- `Accelerometer_ref.opt`: start {start} s, stop {stop} s, step {step} s, relative tolerance {tol}.

The noise is deterministic: the same sequence of step sizes gives the same
samples bit for bit ({where}),
so a tool that steps at exactly `StepSize` from `StartTime` reproduces the
reference to the last digit; one that steps differently sees the same
statistics but other samples.  The noise is small (about 1.3 mg rms on x and y,
2.7 mg on z, against signals of 0.2 to 1 g), so the usual tolerance band holds
for the filter's response.

The C sources are inside the FMU (`sources/`, listed under `SourceFiles`), so
the FMU can be compiled for other platforms (`fmpy compile Accelerometer.fmu`).

Generated by `crosscheck/make_crosscheck.py` of the adxl-fmu repository, which
also checks (tests/test_native_crosscheck.py) that a fresh simulation still
gives these numbers.  License: MIT.
"""


def readme(platform: str = "linux64") -> str:
    import fmpy

    how = {
        "linux64": f"as\n  FMPy {fmpy.__version__} `simulate_fmu` produced them",
        "win64": f"as the\n  win64 DLL gave them under Wine (the C driver of the adxl-fmu repository,\n"
                 f"  replaying the calls FMPy {fmpy.__version__} `simulate_fmu` makes for linux64)",
    }[platform]
    where = {
        "linux64": "on Linux x86_64 with glibc, the reference's platform",
        "win64": "under Wine here, the same as linux64; Microsoft's own C runtime was not run",
    }[platform]
    return README.format(version=ACCELEROMETER.version, platform=platform, how=how, where=where,
                         start=START, stop=STOP, step=STEP, tol=REL_TOL)


# -- win64: the calls fmpy makes, replayed by the C driver under Wine ------------------------
def fmpy_trace(fmu: Path, in_path: Path) -> tuple[str, str]:
    """The calls simulate_fmu makes, as a vector of tests/vectors/ (in and out CSV for the C driver).

    Every fmi2SetReal/fmi2SetBoolean before each fmi2DoStep (and in initialization mode) and
    every step's t and h are recorded from a real fmpy run of `fmu`; the out CSV is the
    outputs that run recorded (the linux64 reference).
    """
    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.fmi2 import FMU2Slave
    from fmpy.util import read_csv

    md = read_model_description(str(fmu))
    name_of = {v.valueReference: v.name for v in md.modelVariables}
    rows: list[tuple[float, float, dict]] = []
    pending: dict[str, float] = {}

    class FMU2Recording(FMU2Slave):  # fmpy finds its C functions by the class name prefix "FMU2"
        def _call(self, fname, *args):  # every FMI call goes through here (fmpy's Input calls the C setters)
            if fname in ("fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean"):
                _, vr, nvr, value = args
                pending.update({name_of[vr[i]]: float(value[i]) for i in range(nvr)})
            elif fname == "fmi2DoStep":
                rows.append((float(args[1]), float(args[2]), dict(pending)))
            return super()._call(fname, *args)

    unzipped = extract(str(fmu))
    slave = FMU2Recording(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="trace")
    slave.instantiate()
    outputs = ACCELEROMETER.names("output")
    result = simulate_fmu(
        str(fmu), start_time=START, stop_time=STOP, output_interval=STEP, relative_tolerance=REL_TOL,
        input=read_csv(str(in_path)), output=outputs, fmu_instance=slave, fmi_type="CoSimulation",
    )
    slave.freeInstance()
    shutil.rmtree(unzipped, ignore_errors=True)
    names = list(rows[0][2])
    if sorted(names) != sorted(INPUTS) or any(list(values) != names for _, _, values in rows):
        raise RuntimeError(f"fmpy set {names} before its steps, expected every input of {INPUTS}")
    lines = [",".join(["time", "h", *names])]
    lines += [",".join([repr(t), repr(h), *(repr(values[n]) for n in names)]) for t, h, values in rows]
    out = [",".join(["time", *outputs])]
    out += [",".join(repr(float(row[n])) for n in ["time", *outputs]) for row in result]
    return "\n".join(lines) + "\n", "\n".join(out) + "\n"


def wine_reference(fmu: Path, in_path: Path, work: Path) -> str:
    """The reference CSV text of the win64 DLL under Wine: fmpy's calls replayed by tests/c/driver.c."""
    sys.path.insert(0, str(ROOT / "tests"))
    from c_host_helpers import build_windows_driver, unzip
    from wine_helpers import run

    work.mkdir(parents=True, exist_ok=True)
    trace_in, trace_out = fmpy_trace(fmu, in_path)
    (work / "trace_in.csv").write_text(trace_in)
    (work / "trace_out.csv").write_text(trace_out)
    fmu_dir = unzip(fmu, work / MODEL)
    exe = build_windows_driver(work)
    record = work / "win64_out.csv"
    r = run([exe, "--record", record, fmu_dir, work / "trace_in.csv", work / "trace_out.csv"], timeout=300, cwd=work)
    if r.returncode not in (0, 1) or not record.exists():  # 1: it ran, and differs from linux64 somewhere
        raise RuntimeError(f"the driver under Wine failed ({r.returncode}): {r.stdout[-2000:]}{r.stderr[-2000:]}")
    summary = [line for line in r.stdout.splitlines() if "differences" in line]
    print(f"win64 under Wine against linux64: {summary[-1] if summary else r.stdout}", file=sys.stderr)
    lines = record.read_text().replace("\r\n", "\n").splitlines()
    names = lines[0].split(",")
    return _csv(names, ([float(x) for x in line.split(",")] for line in lines[1:]))


def files(fmu: Path = NATIVE_FMU, work: Path = MODEL_DIR, platform: str = "linux64") -> dict[str, str]:
    """Name -> text of every file of the layout (the _in.csv is written to `work` to run from it)."""
    work.mkdir(parents=True, exist_ok=True)
    text_in = in_csv()
    tmp_in = work / f".{MODEL}_in.csv.tmp"
    tmp_in.write_text(text_in)
    try:
        if platform == "linux64":
            ref = simulate(fmu, tmp_in)
        else:
            with tempfile.TemporaryDirectory(prefix="adxl_crosscheck_") as tmp:
                ref = wine_reference(fmu, tmp_in, Path(tmp))
    finally:
        tmp_in.unlink()
    return {
        f"{MODEL}_in.csv": text_in,
        f"{MODEL}_ref.csv": ref,
        f"{MODEL}_ref.opt": opt_text(),
        "ReadMe.md": readme(platform),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed files, write nothing")
    ap.add_argument("--platform", choices=PLATFORMS, action="append", help="only this platform (repeatable)")
    args = ap.parse_args(argv)
    if not NATIVE_FMU.exists():
        print(f"{NATIVE_FMU} is missing: run `python3 build.py build` first", file=sys.stderr)
        return 2
    bad = 0
    for platform in args.platform or PLATFORMS:
        folder = platform_dir(platform)
        for name, text in files(work=folder, platform=platform).items():
            path = folder / name
            if args.check:
                same = path.exists() and path.read_text() == text
                bad += not same
                print(f"{'ok  ' if same else 'DIFF'} {path.relative_to(ROOT)}")
            else:
                path.write_text(text)
                print(f"wrote {path.relative_to(ROOT)}")
        if not args.check:
            shutil.copy2(NATIVE_FMU, folder / f"{MODEL}.fmu")
            print(f"copied {NATIVE_FMU.relative_to(ROOT)} (not committed: crosscheck/.gitignore)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
