"""The pythonfmu FMUs load in a C host with nothing preloaded (guard.c finds a libpython first).

pythonfmu's library takes the Python C API from the process; a C host has none, so the
guard loads one (ADXL_FMU_LIBPYTHON, else the libpython the FMU was built with) before it
loads pythonfmu's library.  The C driver, started with an empty environment, runs
build/Accelerometer.fmu on the shared vectors and must get the native outputs bit for bit;
when no libpython can be loaded, fmi2Instantiate fails naming what was tried.
"""
from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import pytest
from c_host_helpers import build_linux_driver, summaries, unzip, vector_args
from native_helpers import ROOT, have, pythonfmu
from fmu_src.models import BY_IDENTIFIER

TOOLS = ROOT.parent / "shared" / "tools"
SCENARIOS = ["retune", "step_noisy", "sine_sweep", "self_test", "preset_ADXL1002"]

pytestmark = pytest.mark.skipif(not have("gcc"), reason="gcc is needed to build the driver")


@pytest.fixture(scope="module")
def driver(tmp_path_factory) -> Path:
    return build_linux_driver(tmp_path_factory.mktemp("driver"))


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory) -> Path:
    return unzip(pythonfmu("Accelerometer"), tmp_path_factory.mktemp("pythonfmu") / "Accelerometer")


def _run(argv, env=None):
    return subprocess.run([str(a) for a in argv], capture_output=True, text=True, timeout=300, env=env or {}, check=False)


def test_c_host_with_empty_environment_gets_the_native_outputs(driver, fmu_dir):
    args = vector_args({"Accelerometer": fmu_dir}, ["Accelerometer"])
    picked = [a for i in range(0, len(args), 3) for a in args[i:i + 3] if Path(args[i + 1]).name[:-7] in SCENARIOS]
    r = _run([driver, *picked])
    assert r.returncode == 0, r.stdout + r.stderr[-3000:]
    assert "libpython mapped into this process: no" in r.stdout  # nothing preloaded: the guard loaded none yet
    assert "libpython mapped after the runs: yes" in r.stdout  # ... and then the guard did
    got = summaries(r.stdout)
    assert sorted(s for _, s in got) == sorted(SCENARIOS)
    assert all(d == (0, 0) for d in got.values()), got


def test_the_three_pythonfmu_fmus_share_one_libpython_in_a_c_host(driver, tmp_path):
    """The first guard loads libpython, the others find it there; unloaded and loaded again, all still run."""
    dirs = {m: unzip(pythonfmu(m), tmp_path / m) for m in ("Accelerometer", "GravitySource", "ArduinoADC")}
    per_model = {m: vector_args(dirs, [m]) for m in dirs}
    first = {m: args[:3] for m, args in per_model.items()}
    argv = [*first["Accelerometer"], *first["GravitySource"], *first["ArduinoADC"], *per_model["Accelerometer"][3:6]]
    r = _run([driver, *argv])
    assert r.returncode == 0, r.stdout + r.stderr[-3000:]
    got = summaries(r.stdout)
    assert len(got) == 4 and {m for m, _ in got} == set(dirs)
    assert all(d == (0, 0) for d in got.values()), got


def test_no_libpython_found_fails_instantiate_naming_what_was_tried(driver, fmu_dir, tmp_path):
    r = _run([driver, fmu_dir, *vector_args({"Accelerometer": fmu_dir}, ["Accelerometer"])[1:3]],
             env={"ADXL_FMU_LIBPYTHON": str(tmp_path / "libpython-none.so")})
    assert r.returncode == 2
    assert "fmi2Instantiate failed" in r.stderr
    assert f"tried ADXL_FMU_LIBPYTHON={tmp_path / 'libpython-none.so'}" in r.stderr
    assert "set ADXL_FMU_LIBPYTHON to the path of a libpython3." in r.stderr


def test_guard_names_every_candidate_it_tried(driver, fmu_dir, tmp_path):
    """A guard built with candidates that do not exist lists them all (the path, then the soname)."""
    import build

    candidates = [str(tmp_path / "lib" / "libpython3.99.so.1.0"), "libpython3.99.so.1.0"]
    variant = tmp_path / "variant"
    unzip(pythonfmu("Accelerometer"), variant)
    guid = BY_IDENTIFIER["Accelerometer"].definition.guid
    build.compile_guard(variant / "binaries" / "linux64" / "Accelerometer.so", guid, libpython=candidates)
    r = _run([driver, variant, *vector_args({"Accelerometer": variant}, ["Accelerometer"])[1:3]])
    assert r.returncode == 2
    assert f"tried {candidates[0]} (" in r.stderr and f"; {candidates[1]} (" in r.stderr


def test_guard_is_built_with_the_builds_libpython():
    import build

    found = build.libpython_candidates()
    assert found and all("libpython3." in c for c in found)
    assert Path(found[0]).is_absolute() == (len(found) == 2)
    if len(found) == 2:
        assert Path(found[0]).exists()


@pytest.mark.skipif(not (TOOLS / "fmusim").exists(), reason=f"{TOOLS}/fmusim is not here (the project's own tools)")
@pytest.mark.parametrize("tool", ["fmusim", "fmuCheck.linux64"])
def test_reference_c_importers_run_the_pythonfmu_fmu(tool, tmp_path):
    out = tmp_path / "out.csv"
    fmu = pythonfmu("Accelerometer")
    if tool == "fmusim":
        argv = [TOOLS / tool, "--stop-time", "0.1", "--output-interval", "0.01", "--output-file", out, fmu]
    else:
        argv = [TOOLS / tool, "-h", "0.01", "-s", "0.1", "-o", out, fmu]
    r = _run(argv, env={"PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    rows = out.read_text().splitlines()
    assert len(rows) >= 11 and "az_out" in rows[0]
    with zipfile.ZipFile(fmu) as z:
        assert "binaries/linux64/Accelerometer_pythonfmu.so" in z.namelist()
