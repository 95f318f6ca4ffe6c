"""What the native FMUs ship for each platform, read from the binaries themselves (lief).

Every native FMU (also those inside build/native/KyivBench.ssp) holds linux64 (gcc),
win64 and darwin64 (zig cc, tools/build_steps/cross.py; darwin64 one universal file with
an x86_64 and an arm64 slice).  Each exports exactly the FMI 2.0 co-simulation functions,
is built for the architecture its folder names, and imports nothing but the platform's C
runtime.  The arm64 slice holds no fused multiply-add (x86_64 targets are built for the
baseline CPU, which has no FMA instructions), and the Mach-O merge is checked on its own.
"""
from __future__ import annotations

import re
import struct
import zipfile
from pathlib import Path

import lief
import pytest
from native_helpers import BUILD, MODELS, native, native_step

from tools.build_steps import cross

lief.logging.disable()

# FMI 2.0.4, section 2.1 (common) and 4.2 (co-simulation): every function a CS FMU exports
FMI2_CS_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
    "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
    "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString",
    "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep",
    "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}
LINUX_LIBS = {"libc.so.6", "libm.so.6"}
MACOS_LIBS = {"/usr/lib/libSystem.B.dylib"}
# symbols the macOS linker defines in every dylib (not ours)
MACHO_LINKER_SYMBOLS = {"__mh_dylib_header", "___dso_handle"}
PLATFORM_FILES = {p: cross.FMI2_PLATFORMS[p] for p in ("linux64", "win64", "darwin64")}


def _binaries(fmu: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(fmu) as z:
        return {n: z.read(n) for n in z.namelist() if n.startswith("binaries/") and not n.endswith("/")}


def _write(tmp_path: Path, name: str, data: bytes) -> Path:
    path = tmp_path / Path(name).name
    path.write_bytes(data)
    return path


def _windows_lib_allowed(name: str) -> bool:
    n = name.lower()
    return n in ("kernel32.dll", "msvcrt.dll") or re.fullmatch(r"api-ms-win-crt-[a-z]+-l1-1-0\.dll", n) is not None


def elf_exports(path: Path) -> tuple[set[str], list[str], object]:
    elf = lief.ELF.parse(str(path))
    exported = {s.name for s in elf.dynamic_symbols if s.exported}
    return exported, list(elf.libraries), elf.header.machine_type


def pe_exports(path: Path) -> tuple[set[str], list[str], object]:
    pe = lief.PE.parse(str(path))
    return {e.name for e in pe.get_export().entries}, [lib.name for lib in pe.imports], pe.header.machine


def macho_slices(path: Path) -> list[dict]:
    """What each slice of a (fat) Mach-O file holds, read while lief's FatBinary is alive."""
    fat = lief.MachO.parse(str(path))
    out = []
    for b in fat:
        dylibs = [c.name for c in b.commands if c.command == lief.MachO.LoadCommand.TYPE.LOAD_DYLIB]
        ids = [c.name for c in b.commands if c.command == lief.MachO.LoadCommand.TYPE.ID_DYLIB]
        signed = any(c.command == lief.MachO.LoadCommand.TYPE.CODE_SIGNATURE for c in b.commands)
        out.append({
            "cpu": b.header.cpu_type, "filetype": b.header.file_type, "exports": {s.name for s in b.exported_symbols},
            "libraries": dylibs, "minos": list(b.build_version.minos), "id": ids, "signed": signed,
            "text": bytes(b.get_section("__text").content),
        })
    return out


@pytest.mark.parametrize("model", MODELS)
def test_each_native_fmu_holds_the_three_platforms(model):
    names = set(_binaries(native(model)))
    assert names == {p.binary(model) for p in PLATFORM_FILES.values()}


@pytest.mark.parametrize("model", MODELS)
def test_linux64_exports_fmi2_only_and_needs_glibc_only(model, tmp_path):
    path = _write(tmp_path, f"{model}.so", _binaries(native(model))[f"binaries/linux64/{model}.so"])
    exported, libs, machine = elf_exports(path)
    assert exported == FMI2_CS_FUNCTIONS
    assert set(libs) <= LINUX_LIBS, libs
    assert machine == lief.ELF.ARCH.X86_64


@pytest.mark.parametrize("model", MODELS)
def test_win64_exports_what_linux64_does_and_imports_only_the_c_runtime(model, tmp_path):
    path = _write(tmp_path, f"{model}.dll", _binaries(native(model))[f"binaries/win64/{model}.dll"])
    exported, libs, machine = pe_exports(path)
    assert exported == FMI2_CS_FUNCTIONS
    assert machine == lief.PE.Header.MACHINE_TYPES.AMD64
    assert "KERNEL32.dll".lower() in {lib.lower() for lib in libs}
    assert all(_windows_lib_allowed(lib) for lib in libs), libs
    assert not [lib for lib in libs if "gcc" in lib.lower() or "pthread" in lib.lower()]


@pytest.mark.parametrize("model", MODELS)
def test_darwin64_is_universal_x86_64_and_arm64_with_libsystem_only(model, tmp_path):
    path = _write(tmp_path, f"{model}.dylib", _binaries(native(model))[f"binaries/darwin64/{model}.dylib"])
    assert struct.unpack(">I", path.read_bytes()[:4])[0] == cross.FAT_MAGIC
    slices = macho_slices(path)
    assert sorted(str(s["cpu"]) for s in slices) == sorted(
        str(c) for c in (lief.MachO.Header.CPU_TYPE.X86_64, lief.MachO.Header.CPU_TYPE.ARM64))
    for s in slices:
        assert s["filetype"] == lief.MachO.Header.FILE_TYPE.DYLIB
        assert s["exports"] - MACHO_LINKER_SYMBOLS == {"_" + f for f in FMI2_CS_FUNCTIONS}, s["cpu"]
        assert s["libraries"] == sorted(MACOS_LIBS), s["libraries"]
        assert s["minos"] == [11, 0, 0]  # macOS 11, the first with arm64: not only the newest macOS
        assert s["id"] == [f"@rpath/{model}.dylib"]
    # macOS on arm64 loads only signed code: the linker's ad-hoc signature, kept by the merge (it covers the slice)
    assert [s["signed"] for s in slices if s["cpu"] == lief.MachO.Header.CPU_TYPE.ARM64] == [True]


def test_native_ssp_carries_the_same_binaries():
    with zipfile.ZipFile(BUILD / "native" / "KyivBench.ssp") as ssp:
        for model in MODELS:
            with zipfile.ZipFile(ssp.open(f"resources/{model}.fmu")) as inner:
                packed = {n: inner.read(n) for n in inner.namelist() if n.startswith("binaries/") and not n.endswith("/")}
            assert packed == _binaries(native(model)), model


def test_universal_merge_keeps_each_slice_byte_for_byte(tmp_path):
    """merge_universal against the fat layout: slices at 16 KiB boundaries, each the thin file unchanged."""
    fat = _binaries(native("Accelerometer"))["binaries/darwin64/Accelerometer.dylib"]
    magic, n = struct.unpack_from(">II", fat)
    assert (magic, n) == (cross.FAT_MAGIC, 2)
    thin = []
    for k in range(n):
        _, _, offset, size, align = struct.unpack_from(">IIIII", fat, 8 + 20 * k)
        assert offset % (1 << align) == 0 and align == cross.FAT_ALIGN_LOG2
        (tmp_path / str(k)).mkdir()
        thin.append(_write(tmp_path / str(k), "Accelerometer.dylib", fat[offset:offset + size]))
    assert cross.merge_universal(thin, tmp_path / "again.dylib").read_bytes() == fat
    with pytest.raises(cross.CrossError, match="same architecture"):
        cross.merge_universal([thin[0], thin[0]], tmp_path / "twice.dylib")
    with pytest.raises(cross.CrossError, match="not a thin 64-bit Mach-O"):
        cross.merge_universal([tmp_path / "again.dylib"], tmp_path / "fat_of_fat.dylib")


# -- no fused multiply-add on arm64 --------------------------------------------------------
def _fused_instructions(text: bytes) -> list[int]:
    """AArch64 fused multiply-add instructions in a code section.

    Scalar FMADD/FMSUB/FNMADD/FNMSUB (bits 31..24 = 0x1F), vector FMLA/FMLS, and FMLA/FMLS
    by element (scalar and vector): every instruction that rounds a*b+c once.
    """
    words = struct.unpack(f"<{len(text) // 4}I", text[: len(text) // 4 * 4])
    scalar = [w for w in words if (w >> 24) == 0x1F]
    vector = [w for w in words if (w & 0x9FA0FC00) in (0x0E20CC00, 0x0EA0CC00)]  # FMLA / FMLS (vector)
    by_element = [w for w in words if (w & 0xDF80B400) in (0x0F801000, 0x0F805000, 0x5F801000, 0x5F805000)]
    return scalar + vector + by_element


def _arm64_text(path: Path) -> bytes:
    for s in macho_slices(path):
        if s["cpu"] == lief.MachO.Header.CPU_TYPE.ARM64:
            return s["text"]
    raise AssertionError(f"{path} has no arm64 slice")


@pytest.mark.parametrize("model", MODELS)
def test_arm64_slice_has_no_fused_multiply_add(model, tmp_path):
    path = _write(tmp_path, f"{model}.dylib", _binaries(native(model))[f"binaries/darwin64/{model}.dylib"])
    text = _arm64_text(path)
    assert len(text) > 4000  # the model's code is there
    assert _fused_instructions(text) == []


def test_fused_multiply_add_would_be_seen_on_arm64(tmp_path):
    """The scan sees FMA: model.c without fp_exact.h and with -ffp-contract=fast gets fused on arm64."""
    step = native_step()
    package = step.native_models()["Accelerometer"]
    gen = BUILD / "native" / "gen" / "Accelerometer"
    src = tmp_path / "model.c"
    src.write_text(re.sub(r'#include "fp_exact.h"', "", (step.ROOT / "fmu_src" / package / "model.c").read_text()))
    fused = cross.compile_c(cross.MACOS_AARCH64, [step.COMMON / "fmi2.c", src], tmp_path / "fused.dylib",
                            includes=step.includes(package, gen), flags=["-ffp-contract=fast"])
    text = macho_slices(fused)[0]["text"]
    assert len(_fused_instructions(text)) > 0


def test_aarch64_linux_build_has_no_fused_multiply_add(tmp_path):
    """The FMI 3.0 aarch64-linux target (cross.py's, with its flags) keeps the arithmetic unfused too."""
    step = native_step()
    package = step.native_models()["Accelerometer"]
    gen = BUILD / "native" / "gen" / "Accelerometer"
    lib = cross.build_library(cross.FMI3_PLATFORMS["aarch64-linux"], step.compilation_units(package),
                              tmp_path / "Accelerometer.so", includes=step.includes(package, gen), libs=["m"])
    elf = lief.ELF.parse(str(lib))
    assert elf.header.machine_type == lief.ELF.ARCH.AARCH64
    text = bytes(elf.get_section(".text").content)
    assert len(text) > 4000
    assert _fused_instructions(text) == []
