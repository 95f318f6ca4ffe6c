"""Reference results of the native Accelerometer in the FMI Cross-Check layout.

    PYTHONPATH=. .venv/bin/python crosscheck/make_crosscheck.py          # rewrite the files
    PYTHONPATH=. .venv/bin/python crosscheck/make_crosscheck.py --check  # compare only

Writes crosscheck/fmus/2.0/cs/linux64/adxl-fmu/<version>/Accelerometer/ with
Accelerometer_in.csv (the inputs), Accelerometer_ref.csv (the outputs),
Accelerometer_ref.opt (start, stop, step, tolerance) and ReadMe.md, as the
FMI Cross-Check rules (github.com/modelica/fmi-cross-check) ask, and copies
build/native/Accelerometer.fmu beside them (the FMU is a build product and is
not committed: run `python3 build.py build` first).  The reference comes from
fmpy's simulate_fmu, i.e. the way an importing tool runs the FMU: fixed
communication steps, inputs sampled from the _in.csv at each communication
point, every parameter at its start value.
"""
from __future__ import annotations

import argparse
import math
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from fmu_src.accelerometer.definition import ACCELEROMETER  # noqa: E402
from fmu_src.common.variables import G_N  # noqa: E402

MODEL = ACCELEROMETER.name
MODEL_DIR = ROOT / "crosscheck" / "fmus" / "2.0" / "cs" / "linux64" / "adxl-fmu" / ACCELEROMETER.version / MODEL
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


def _csv(names: list[str], rows) -> str:
    """Cross-check CSV: quoted names, then one row per time; numbers as repr() (exact)."""
    lines = [",".join(f'"{n}"' for n in names)]
    lines += [",".join(repr(float(x)) for x in row) for row in rows]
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


README = """# Accelerometer (adxl-fmu {version}, native C, FMI 2.0 co-simulation, linux64)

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
- `Accelerometer_ref.csv`: all six outputs at every communication point, as
  FMPy {fmpy} `simulate_fmu` produced them (co-simulation, fixed communication
  step `StepSize`, inputs set at each communication point, every parameter at
  its start value: ADXL335 typical, noise on, `seed` = 1).
- `Accelerometer_ref.opt`: start {start} s, stop {stop} s, step {step} s, relative tolerance {tol}.

The noise is deterministic: the same sequence of step sizes gives the same
samples bit for bit (on Linux x86_64 with glibc, the reference's platform),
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


def readme() -> str:
    import fmpy

    return README.format(version=ACCELEROMETER.version, fmpy=fmpy.__version__, start=START, stop=STOP, step=STEP, tol=REL_TOL)


def files(fmu: Path = NATIVE_FMU, work: Path = MODEL_DIR) -> dict[str, str]:
    """Name -> text of every file of the layout (the _in.csv is written to `work` to run from it)."""
    work.mkdir(parents=True, exist_ok=True)
    text_in = in_csv()
    tmp_in = work / f".{MODEL}_in.csv.tmp"
    tmp_in.write_text(text_in)
    try:
        ref = simulate(fmu, tmp_in)
    finally:
        tmp_in.unlink()
    return {
        f"{MODEL}_in.csv": text_in,
        f"{MODEL}_ref.csv": ref,
        f"{MODEL}_ref.opt": opt_text(),
        "ReadMe.md": readme(),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed files, write nothing")
    args = ap.parse_args(argv)
    if not NATIVE_FMU.exists():
        print(f"{NATIVE_FMU} is missing: run `python3 build.py build` first", file=sys.stderr)
        return 2
    bad = 0
    for name, text in files().items():
        path = MODEL_DIR / name
        if args.check:
            same = path.exists() and path.read_text() == text
            bad += not same
            print(f"{'ok  ' if same else 'DIFF'} {path.relative_to(ROOT)}")
        else:
            path.write_text(text)
            print(f"wrote {path.relative_to(ROOT)}")
    if not args.check:
        shutil.copy2(NATIVE_FMU, MODEL_DIR / f"{MODEL}.fmu")
        print(f"copied {NATIVE_FMU.relative_to(ROOT)} (not committed: crosscheck/.gitignore)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
