"""The C driver of tests/c/ as a test fixture: built for Linux (gcc) or Windows (zig cc), FMUs unzipped for it."""
from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

from native_helpers import ROOT, native_step

DRIVER_C = ROOT / "tests" / "c" / "driver.c"
ERROR_SCRIPTS = ROOT / "tests" / "c" / "errors"
VECTORS = ROOT / "tests" / "vectors"
SUMMARY = re.compile(r"^(\w+) (\S+)_in\.csv: .*: (\d+) differences(?: \(at most (\d+) ulp\))?$")


def build_linux_driver(dest: Path) -> Path:
    exe = dest / "driver"
    cmd = ["gcc", "-std=c11", "-O1", "-g", "-Wall", "-Wextra", "-Werror", f"-I{native_step().fmi_headers()}",
           str(DRIVER_C), "-o", str(exe), "-ldl"]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return exe


def build_windows_driver(dest: Path) -> Path:
    from wine_helpers import compile_exe

    return compile_exe([DRIVER_C], dest / "driver.exe", includes=[native_step().fmi_headers()], flags=["-O1"])


def unzip(fmu: Path, dest: Path) -> Path:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
    return dest


def vector_args(fmu_dirs: dict[str, Path], models) -> list[str]:
    """FMU_DIR IN_CSV OUT_CSV for every vector of `models`, in a stable order."""
    args = []
    for model in models:
        for p_in in sorted((VECTORS / model).glob("*_in.csv")):
            args += [str(fmu_dirs[model]), str(p_in), str(p_in.with_name(p_in.name.replace("_in.csv", "_out.csv")))]
    return args


def summaries(stdout: str) -> dict[tuple[str, str], tuple[int, int]]:
    """(model, scenario) -> (differences, worst ulp) from the driver's summary lines."""
    out = {}
    for line in stdout.replace("\r\n", "\n").splitlines():
        m = SUMMARY.match(line)
        if m:
            out[(m.group(1), Path(m.group(2)).name)] = (int(m.group(3)), int(m.group(4) or 0))
    return out
