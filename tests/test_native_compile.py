"""Others can build the native FMUs for their platform: `fmpy compile` works on the shipped sources.

The binary is thrown away and rebuilt from sources/ (the files listed in
SourceFiles) with fmpy's CMake project and its own FMI headers, all warnings on
and treated as errors; the result must still reproduce the shared vectors bit
for bit (CMake's Release flags differ from the build's: -O3, no -ffp-contract).
"""
from __future__ import annotations

import subprocess
import sys
import zipfile

import pytest

from native_helpers import have, native, vectors
from system_packages import mark

pytestmark = [pytest.mark.skipif(not have("gcc"), reason="fmpy compile needs a C compiler (gcc)"), mark("cmake", have("cmake"))]


@pytest.mark.parametrize("model,scenario",
                         [("Accelerometer", "step_noisy"), ("GravitySource", "orientations"), ("ArduinoADC", "noisy")])
def test_fmpy_compile_rebuilds_an_identical_fmu(tmp_path, model, scenario):
    fmu = tmp_path / f"{model}.fmu"
    with zipfile.ZipFile(native(model)) as zin, zipfile.ZipFile(fmu, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):  # sources only: the binary must come from them
                zout.writestr(item, zin.read(item))
    cli = [sys.executable, "-m", "fmpy.cli", "compile", "--all-warnings", "--warning-as-error", str(fmu)]
    r = subprocess.run(cli, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    with zipfile.ZipFile(fmu) as z:
        assert f"binaries/linux64/{model}.so" in z.namelist()
    mv = vectors()
    vec = mv.read(model, scenario)
    assert mv.run(fmu, vec) == vec.expected
