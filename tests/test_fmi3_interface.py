"""The FMI 3.0 FMUs' interface and the tools that import them.

modelDescription.xml comes from the same ModelDef as the FMI 2.0 FMU's (description.py):
the same names, value references, units, descriptions, ranges and defaults, FMI 3.0's
type names, instantiationToken = the FMI 2.0 GUID.  fmpy validates and simulates each,
the Reference FMUs' fmusim runs each, and `fmpy compile` rebuilds each from sources/.
"""
from __future__ import annotations

import csv
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmi3_helpers import MODELS, fmi3
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from native_helpers import have, native, vectors
from system_packages import mark

import system_packages
from fmu_src.common.description import LOG_CATEGORIES

FMUSIM = Path("/work/shared/tools/fmusim")
TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
SAME = ("name", "valueReference", "description", "causality", "variability", "initial", "unit", "displayUnit", "min", "max")


def _start(v):
    """A start value as a number (FMI 2.0 and 3.0 spell Booleans alike, numbers as repr)."""
    if v.start is None:
        return None
    return {"true": 1, "false": 0}.get(str(v.start), None) if v.type == "Boolean" else float(v.start)


@pytest.mark.parametrize("model", MODELS)
def test_same_interface_as_fmi2(model):
    two = read_model_description(str(native(model)))
    three = read_model_description(str(fmi3(model)))
    assert three.fmiVersion == "3.0" and three.guid == two.guid  # fmpy reads instantiationToken as guid
    assert (three.modelName, three.description, three.version) == (two.modelName, two.description, two.version)
    time = [v for v in three.modelVariables if v.causality == "independent"]
    assert [(v.name, v.type, v.valueReference) for v in time] == [("time", "Float64", len(two.modelVariables))]
    mine = {v.name: v for v in three.modelVariables if v.causality != "independent"}
    assert list(mine) == [v.name for v in two.modelVariables]
    for v in two.modelVariables:
        w = mine[v.name]
        assert [getattr(w, f) for f in SAME] == [getattr(v, f) for f in SAME], v.name
        assert (w.type, _start(w)) == (TYPES[v.type], _start(v)), v.name
    units = lambda md: [(u.name, repr(u.baseUnit)) for u in md.unitDefinitions]  # noqa: E731
    assert units(three) == units(two)
    structure = lambda md: ([(u.variable.name, [d.name for d in u.dependencies or []], u.dependenciesKind)  # noqa: E731
                             for u in md.outputs], [u.variable.name for u in md.initialUnknowns])
    outputs = [v.name for v in two.modelVariables if v.causality == "output"]
    assert structure(three) == structure(two) and structure(three)[1] == outputs
    de2, de3 = two.defaultExperiment, three.defaultExperiment
    assert (de3.startTime, de3.stopTime, de3.stepSize) == (de2.startTime, de2.stopTime, de2.stepSize)
    cs = three.coSimulation
    assert cs.modelIdentifier == model
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not (cs.hasEventMode or cs.providesIntermediateUpdate or cs.mightReturnEarlyFromDoStep)
    with zipfile.ZipFile(fmi3(model)) as z:
        xml = z.read("modelDescription.xml").decode()
    assert all(f'name="{c}"' in xml for c in LOG_CATEGORIES) and "fmi2" not in xml


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validates_clean(model):
    assert validate_fmu(str(fmi3(model))) == []


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_simulates_as_fmi2(model):
    """fmpy's own FMI 3.0 co-simulation loop gives what its FMI 2.0 loop gives the FMI 2.0 FMU, bit for bit."""
    runs = [simulate_fmu(str(p), stop_time=0.2, output_interval=0.01, step_size=0.01) for p in (native(model), fmi3(model))]
    assert runs[0].dtype.names == runs[1].dtype.names and len(runs[1]) == 21
    for name in runs[0].dtype.names:
        assert np.array_equal(runs[0][name], runs[1][name]), name


# the shared libraries fmusim loads -> the Debian package of each
FMUSIM_LIBS = {"libxml2": "libxml2", "libminizip": "libminizip1", "libsundials_cvode": "libsundials-cvode6"}


def _fmusim_ok() -> str | None:
    """None when fmusim runs here; else why not (its Debian packages: a skip, or a failure in CI)."""
    if not FMUSIM.exists():
        return f"{FMUSIM} is not here (only the project's machines have ../shared/tools)"
    r = subprocess.run([str(FMUSIM), "--version"], capture_output=True, text=True)
    if "error while loading shared libraries" in r.stderr:
        for soname, package in FMUSIM_LIBS.items():
            system_packages.need(package, soname not in r.stderr)
        return "fmusim cannot load its libraries: " + r.stderr.strip()
    return None


@pytest.mark.parametrize("model", MODELS)
def test_fmusim_runs_each(model, tmp_path):
    why = _fmusim_ok()
    if why:
        pytest.skip(why)
    out = tmp_path / "out.csv"
    r = subprocess.run([str(FMUSIM), "--interface-type", "cs", "--stop-time", "0.2", "--output-interval", "0.01",
                        "--output-file", str(out), str(fmi3(model))], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = list(csv.reader(out.open()))
    want = simulate_fmu(str(fmi3(model)), stop_time=0.2, output_interval=0.01, step_size=0.01)
    assert rows[0] == list(want.dtype.names) and len(rows) == 1 + len(want)
    for row, ref in zip(rows[1:], want):
        assert [float(x) for x in row] == pytest.approx([float(x) for x in ref], rel=1e-15, abs=0)  # fmusim prints %.16g


@pytest.mark.skipif(not have("gcc"), reason="fmpy compile needs a C compiler (gcc)")
@mark("cmake", have("cmake"))
@pytest.mark.parametrize("model,scenario", [("Accelerometer", "step_noisy"), ("ArduinoADC", "noisy")])
def test_fmpy_compile_rebuilds_an_identical_fmu(tmp_path, model, scenario):
    fmu = tmp_path / f"{model}.fmu"
    with zipfile.ZipFile(fmi3(model)) as zin, zipfile.ZipFile(fmu, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):  # sources only: the binary must come from them
                zout.writestr(item, zin.read(item))
    cli = [sys.executable, "-m", "fmpy.cli", "compile", "--all-warnings", "--warning-as-error", str(fmu)]
    r = subprocess.run(cli, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    with zipfile.ZipFile(fmu) as z:
        assert f"binaries/x86_64-linux/{model}.so" in z.namelist()
    mv = vectors()
    vec = mv.read(model, scenario)
    assert mv.run(fmu, vec) == vec.expected
    shutil.rmtree(tmp_path, ignore_errors=True)
