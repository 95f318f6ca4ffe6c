"""The FMI Cross-Check reference (crosscheck/fmus/2.0/cs/{linux64,win64}/adxl-fmu/<version>/Accelerometer/).

It must be a valid vendor-repository entry (fmpy's own validator), its inputs
and options what crosscheck/make_crosscheck.py writes today, and its reference
what a fresh fmpy simulation of the native FMU gives, to the last digit; the
pythonfmu FMU, run the same way, must give it too.  The win64 reference is a fresh
Wine run of the win64 DLL replaying fmpy's calls (the replay itself is checked on
Linux), and the reference importers (fmusim, the Compliance Checker) read the inputs.
"""
from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest
from c_host_helpers import build_linux_driver, unzip
from native_helpers import ROOT, load_tool, native, pythonfmu
from wine_helpers import require_wine

cc = load_tool(ROOT / "crosscheck" / "make_crosscheck.py", "make_crosscheck")
DIR = cc.MODEL_DIR
NAMES = ["Accelerometer_in.csv", "Accelerometer_ref.csv", "Accelerometer_ref.opt", "ReadMe.md"]


TOOLS = ROOT.parent / "shared" / "tools"


@pytest.mark.parametrize("platform", cc.PLATFORMS)
def test_layout_is_a_valid_cross_check_entry(tmp_path, platform):
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu

    folder = cc.platform_dir(platform)
    assert folder.relative_to(ROOT).parts[:6] == ("crosscheck", "fmus", "2.0", "cs", platform, "adxl-fmu")
    copy = tmp_path / folder.relative_to(ROOT)
    copy.mkdir(parents=True)
    for name in NAMES:
        assert (folder / name).exists(), name
        shutil.copy2(folder / name, copy / name)
    shutil.copy2(native("Accelerometer"), copy / "Accelerometer.fmu")
    assert validate_test_fmu(str(copy)) == []


def test_inputs_options_and_readme_are_current():
    assert (DIR / "Accelerometer_in.csv").read_text() == cc.in_csv()
    assert (DIR / "Accelerometer_ref.opt").read_text() == cc.opt_text()
    assert (DIR / "ReadMe.md").read_text() == cc.readme()
    win = cc.platform_dir("win64")
    assert (win / "Accelerometer_in.csv").read_text() == cc.in_csv()
    assert (win / "Accelerometer_ref.opt").read_text() == cc.opt_text()
    assert (win / "ReadMe.md").read_text() == cc.readme("win64")


def test_boolean_inputs_are_written_as_0_or_1():
    rows = [line.split(",") for line in cc.in_csv().splitlines()]
    column = rows[0].index('"self_test"')
    assert {r[column] for r in rows[1:]} == {"0"}
    assert all("." in r[1] for r in rows[1:])  # Reals stay repr() of a double


def test_fmpy_calls_replayed_by_the_c_driver_give_the_reference(tmp_path):
    """The trace make_crosscheck records from fmpy (every input set, every step) is all that drives the FMU:
    the Linux driver replaying it gets the linux64 reference bit for bit, so the Wine run is the same experiment."""
    trace_in, trace_out = cc.fmpy_trace(native("Accelerometer"), DIR / "Accelerometer_in.csv")
    assert trace_out.splitlines()[1:] == (DIR / "Accelerometer_ref.csv").read_text().splitlines()[1:]
    (tmp_path / "in.csv").write_text(trace_in)
    (tmp_path / "out.csv").write_text(trace_out)
    driver = build_linux_driver(tmp_path)
    fmu_dir = unzip(native("Accelerometer"), tmp_path / "Accelerometer")
    r = subprocess.run([str(driver), str(fmu_dir), str(tmp_path / "in.csv"), str(tmp_path / "out.csv")],
                       capture_output=True, text=True, timeout=120, check=False)
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]
    assert "1000 steps x 2 instances + 500 replayed, 6 outputs each: 0 differences" in r.stdout


def test_win64_reference_is_a_fresh_wine_run():
    require_wine()
    with tempfile.TemporaryDirectory(prefix="adxl_cc_") as tmp:
        fresh = cc.wine_reference(native("Accelerometer"), DIR / "Accelerometer_in.csv", Path(tmp))
    committed = (cc.platform_dir("win64") / "Accelerometer_ref.csv").read_text()
    assert fresh == committed
    # and the ReadMe's claim holds: the win64 DLL under Wine gives the linux64 reference to the last digit
    assert committed == (DIR / "Accelerometer_ref.csv").read_text()


@pytest.mark.skipif(not (TOOLS / "fmusim").exists(), reason=f"{TOOLS} is not here (the project's own checkers)")
@pytest.mark.parametrize("tool", ["fmusim", "fmuCheck.linux64"])
def test_reference_importers_read_the_inputs_to_the_end(tool, tmp_path):
    """fmusim refuses a Boolean written 0.0 and the Compliance Checker stops at t = 0.002: both run to 1 s now."""
    out = tmp_path / "out.csv"
    in_csv = DIR / "Accelerometer_in.csv"
    if tool == "fmusim":
        argv = [TOOLS / tool, "--stop-time", "1", "--output-interval", "0.001", "--input-file", in_csv,
                "--output-file", out, native("Accelerometer")]
    else:
        argv = [TOOLS / tool, "-h", "0.001", "-s", "1", "-i", in_csv, "-o", out, native("Accelerometer")]
    r = subprocess.run([str(a) for a in argv], capture_output=True, text=True, timeout=120, cwd=tmp_path, check=False)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    rows = out.read_text().splitlines()
    assert abs(float(rows[-1].split(",")[0]) - 1.0) < 1e-9, rows[-1]
    ref_rows = (DIR / "Accelerometer_ref.csv").read_text().splitlines()[1:]
    ref = {round(float(line.split(",")[0]), 6): line.split(",") for line in ref_rows}
    # az_out at the end: the inputs reached the FMU (gravity on z: about 1 g, the ref's value within its tolerance)
    last = rows[-1].split(",")
    assert float(last[3]) == pytest.approx(float(ref[1.0][3]), rel=1e-2)


@pytest.mark.parametrize("kind", ["native", "pythonfmu"])
def test_reference_is_a_fresh_simulation(kind):
    fmu = native("Accelerometer") if kind == "native" else pythonfmu("Accelerometer")
    fresh = cc.simulate(fmu, DIR / "Accelerometer_in.csv")
    committed = (DIR / "Accelerometer_ref.csv").read_text()
    assert fresh.splitlines()[0] == committed.splitlines()[0]
    assert len(fresh.splitlines()) == 1 + round((cc.STOP - cc.START) / cc.STEP) + 1
    assert fresh == committed
