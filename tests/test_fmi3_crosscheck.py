"""The FMI 3.0 Cross-Check entry (crosscheck/fmus/3.0/cs/x86_64-linux/adxl-fmu/<version>/Accelerometer/).

A valid vendor-repository entry (fmpy's validator), its files what
crosscheck/make_crosscheck_fmi3.py writes today, its reference a fresh fmpy simulation
of build/fmi3/Accelerometer.fmu and the FMI 2.0 entry's reference to the last digit;
the Reference FMUs' fmusim reads its inputs (Booleans as 0/1) and runs it.
"""
from __future__ import annotations

import csv
import shutil
import subprocess

import pytest
from fmi3_helpers import fmi3
from native_helpers import ROOT, load_tool
from test_fmi3_interface import FMUSIM, _fmusim_ok

cc3 = load_tool(ROOT / "crosscheck" / "make_crosscheck_fmi3.py", "make_crosscheck_fmi3")
DIR = cc3.MODEL_DIR
NAMES = ["Accelerometer_in.csv", "Accelerometer_ref.csv", "Accelerometer_ref.opt", "ReadMe.md"]


def test_layout_is_a_valid_cross_check_entry(tmp_path):
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu

    assert DIR.relative_to(ROOT).parts[:6] == ("crosscheck", "fmus", "3.0", "cs", "x86_64-linux", "adxl-fmu")
    copy = tmp_path / DIR.relative_to(ROOT)
    copy.mkdir(parents=True)
    for name in NAMES:
        shutil.copy2(DIR / name, copy / name)
    shutil.copy2(fmi3("Accelerometer"), copy / "Accelerometer.fmu")
    assert validate_test_fmu(str(copy)) == []


def test_files_are_current_and_booleans_are_0_or_1():
    text = (DIR / "Accelerometer_in.csv").read_text()
    assert text == cc3.in_csv()
    assert (DIR / "Accelerometer_ref.opt").read_text() == cc3.cc2.opt_text()
    assert (DIR / "ReadMe.md").read_text() == cc3.readme()
    rows = list(csv.reader(text.splitlines()))
    col = rows[0].index("self_test")
    assert {r[col] for r in rows[1:]} <= {"0", "1"}


def test_reference_is_a_fresh_simulation_and_the_fmi2_reference():
    fresh = cc3.cc2.simulate(fmi3("Accelerometer"), DIR / "Accelerometer_in.csv")
    assert fresh == (DIR / "Accelerometer_ref.csv").read_text()
    assert fresh == (cc3.cc2.MODEL_DIR / "Accelerometer_ref.csv").read_text()


def test_fmusim_runs_the_entry(tmp_path):
    why = _fmusim_ok()
    if why:
        pytest.skip(why)
    out = tmp_path / "out.csv"
    r = subprocess.run([str(FMUSIM), "--interface-type", "cs", "--start-time", "0", "--stop-time", "1",
                        "--output-interval", "0.001", "--input-file", str(DIR / "Accelerometer_in.csv"),
                        "--output-file", str(out), str(fmi3("Accelerometer"))], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    got = list(csv.reader(out.open()))
    ref = list(csv.reader((DIR / "Accelerometer_ref.csv").open()))
    assert got[0] == ref[0] and len(got) == len(ref)
    assert [float(x) for x in got[-1]] == pytest.approx([float(x) for x in ref[-1]], rel=1e-12)
