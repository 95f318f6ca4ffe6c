"""What the FMI 3.0 FMUs ship for each platform, read from the binaries themselves (lief).

Five platform folders (FMI 3.0's names): x86_64-linux by gcc, the others by zig cc
(tools/build_steps/cross.py).  Each binary is of the architecture its folder names,
exports exactly the functions fmi3Functions.h declares (every FMI 3.0 function: the
co-simulation ones work, the others answer fmi3Error with a reason) and imports nothing
but the platform's C runtime.
"""
from __future__ import annotations

import re
import zipfile
from pathlib import Path

import lief
import pytest
from fmi3_helpers import MODELS, PLATFORMS, fmi3

from tools.build_steps import cross, native

lief.logging.disable()

LINUX_LIBS = {"libc.so.6", "libm.so.6"}
MACOS_LIBS = {"/usr/lib/libSystem.B.dylib"}
MACHO_LINKER_SYMBOLS = {"__mh_dylib_header", "___dso_handle"}  # the macOS linker's, in every dylib
ARCH = {
    "x86_64-linux": lief.ELF.ARCH.X86_64, "aarch64-linux": lief.ELF.ARCH.AARCH64,
    "x86_64-windows": lief.PE.Header.MACHINE_TYPES.AMD64,
    "x86_64-darwin": lief.MachO.Header.CPU_TYPE.X86_64, "aarch64-darwin": lief.MachO.Header.CPU_TYPE.ARM64,
}


def fmi3_functions() -> set[str]:
    """Every function the FMI 3.0 header declares (FMI3_Export ...)."""
    text = (native.fmi_headers() / "fmi3Functions.h").read_text()
    names = set(re.findall(r"^FMI3_Export\s+\w+\s+(fmi3\w+)\s*;", text, re.M))
    assert len(names) > 70, "fmi3Functions.h: fewer declarations than FMI 3.0 has"
    return names


def _read(path: Path, platform: str) -> tuple[set[str], set[str], object]:
    """(exported names, imported libraries, architecture) of one binary."""
    os_ = cross.FMI3_PLATFORMS[platform].os
    if os_ == "linux":
        elf = lief.ELF.parse(str(path))
        return {s.name for s in elf.dynamic_symbols if s.exported}, set(elf.libraries), elf.header.machine_type
    if os_ == "windows":
        pe = lief.PE.parse(str(path))
        return {e.name for e in pe.get_export().entries}, {lib.name for lib in pe.imports}, pe.header.machine
    fat = lief.MachO.parse(str(path))
    assert fat.size == 1, "one architecture per FMI 3.0 folder"
    b = fat.at(0)
    libs = {c.name for c in b.commands if c.command == lief.MachO.LoadCommand.TYPE.LOAD_DYLIB}
    exports = {s.name[1:] for s in b.exported_symbols if s.name not in MACHO_LINKER_SYMBOLS}
    return exports, libs, b.header.cpu_type


def _allowed(platform: str, lib: str) -> bool:
    os_ = cross.FMI3_PLATFORMS[platform].os
    if os_ == "linux":
        return lib in LINUX_LIBS
    if os_ == "macos":
        return lib in MACOS_LIBS
    n = lib.lower()
    return n in ("kernel32.dll", "msvcrt.dll") or re.fullmatch(r"api-ms-win-crt-[a-z]+-l1-1-0\.dll", n) is not None


@pytest.mark.parametrize("model", MODELS)
def test_each_fmi3_fmu_holds_the_five_platforms(model):
    with zipfile.ZipFile(fmi3(model)) as z:
        names = {n for n in z.namelist() if n.startswith("binaries/") and not n.endswith("/")}
    assert names == {cross.FMI3_PLATFORMS[p].binary(model) for p in PLATFORMS}


@pytest.mark.parametrize("platform", PLATFORMS)
@pytest.mark.parametrize("model", MODELS)
def test_binary_exports_fmi3_only_for_its_architecture(model, platform, tmp_path):
    name = cross.FMI3_PLATFORMS[platform].binary(model)
    path = tmp_path / Path(name).name
    with zipfile.ZipFile(fmi3(model)) as z:
        path.write_bytes(z.read(name))
    exports, libs, arch = _read(path, platform)
    assert exports == fmi3_functions()
    assert arch == ARCH[platform]
    assert libs and all(_allowed(platform, lib) for lib in libs), libs
