"""The FMI Cross-Check reference (crosscheck/fmus/2.0/cs/linux64/adxl-fmu/<version>/Accelerometer/).

It must be a valid vendor-repository entry (fmpy's own validator), its inputs
and options what crosscheck/make_crosscheck.py writes today, and its reference
what a fresh fmpy simulation of the native FMU gives, to the last digit; the
pythonfmu FMU, run the same way, must give it too.
"""
from __future__ import annotations

import shutil

import pytest

from native_helpers import ROOT, load_tool, native, pythonfmu

cc = load_tool(ROOT / "crosscheck" / "make_crosscheck.py", "make_crosscheck")
DIR = cc.MODEL_DIR
NAMES = ["Accelerometer_in.csv", "Accelerometer_ref.csv", "Accelerometer_ref.opt", "ReadMe.md"]


def test_layout_is_a_valid_cross_check_entry(tmp_path):
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu

    assert DIR.relative_to(ROOT).parts[:6] == ("crosscheck", "fmus", "2.0", "cs", "linux64", "adxl-fmu")
    copy = tmp_path / DIR.relative_to(ROOT)
    copy.mkdir(parents=True)
    for name in NAMES:
        assert (DIR / name).exists(), name
        shutil.copy2(DIR / name, copy / name)
    shutil.copy2(native("Accelerometer"), copy / "Accelerometer.fmu")
    assert validate_test_fmu(str(copy)) == []


def test_inputs_options_and_readme_are_current():
    assert (DIR / "Accelerometer_in.csv").read_text() == cc.in_csv()
    assert (DIR / "Accelerometer_ref.opt").read_text() == cc.opt_text()
    assert (DIR / "ReadMe.md").read_text() == cc.readme()


@pytest.mark.parametrize("kind", ["native", "pythonfmu"])
def test_reference_is_a_fresh_simulation(kind):
    fmu = native("Accelerometer") if kind == "native" else pythonfmu("Accelerometer")
    fresh = cc.simulate(fmu, DIR / "Accelerometer_in.csv")
    committed = (DIR / "Accelerometer_ref.csv").read_text()
    assert fresh.splitlines()[0] == committed.splitlines()[0]
    assert len(fresh.splitlines()) == 1 + round((cc.STOP - cc.START) / cc.STEP) + 1
    assert fresh == committed
