"""Cross-compilation from Linux: Zig's C compiler (the pinned `ziglang` wheel) for Windows, macOS and Linux.

No root, no system package: `python -m ziglang cc -target TRIPLE` is clang with every
target's C runtime headers and import libraries inside the wheel.  The FMI platform
folders are data here, so the FMI 2.0 and FMI 3.0 builds share one compiler driver.

API (all paths are pathlib.Path):

    zig_cc() -> list[str]
        the command prefix [sys.executable, "-m", "ziglang", "cc"].
    FMI2_PLATFORMS, FMI3_PLATFORMS: dict[folder, Platform]
        Platform(folder, fmi, triples, ext, os): `binaries/<folder>/<id><ext>`; `triples` are
        zig targets, two of them for the universal (x86_64 + arm64) macOS file of darwin64.
        FMI 2.0: linux64, win64, darwin64.  FMI 3.0: x86_64-linux, aarch64-linux,
        x86_64-windows, x86_64-darwin, aarch64-darwin.
    compile_c(triple, sources, out, includes=(), defines=(), flags=(), libs=(), shared=True) -> Path
        one zig cc run: `sources` -> a shared library (or, shared=False, an executable) `out`
        for `triple`.  Always with EXACT_FP_FLAGS (IEEE arithmetic as written, no fused
        multiply-add on any target) and hidden visibility (only what the FMI headers mark
        FMI2_Export / FMI3_Export leaves the library); `defines` are NAME or NAME=VALUE.
    build_library(platform, sources, out, **same keywords) -> Path
        the binary of a Platform: one compile_c per triple, slices merged by merge_universal.
    merge_universal(slices, out) -> Path
        a Mach-O universal ("fat") file from thin Mach-O files, one per architecture.

Example (the FMI 3.0 build):

    from tools.build_steps import cross
    p = cross.FMI3_PLATFORMS["aarch64-darwin"]
    cross.build_library(p, [fmi3_c, model_c], out / f"{ident}{p.ext}", includes=[gen, common, headers])

linux64 is built by gcc in native.py (unchanged); zig's Linux triples pin glibc 2.29,
the oldest glibc the gcc build needs.
"""
from __future__ import annotations

import shutil
import struct
import subprocess
import sys
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

# IEEE double arithmetic exactly as written: bit-identical to the Python model and to gcc's linux64
EXACT_FP_FLAGS = ("-ffp-contract=off", "-fno-fast-math")
BASE_FLAGS = ("-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-fvisibility=hidden", *EXACT_FP_FLAGS)


@dataclass(frozen=True)
class Platform:
    """One FMI platform folder: where its binary goes and which zig targets make it."""

    folder: str  # binaries/<folder>/
    fmi: str  # "2.0" or "3.0"
    triples: tuple[str, ...]  # zig -target values; two for a universal macOS file
    ext: str  # ".so", ".dll", ".dylib"
    os: str  # "linux", "windows", "macos"

    def binary(self, identifier: str) -> str:
        """The binary's path inside the FMU."""
        return f"binaries/{self.folder}/{identifier}{self.ext}"


LINUX_X86_64 = "x86_64-linux-gnu.2.29"
LINUX_AARCH64 = "aarch64-linux-gnu.2.29"
WINDOWS_X86_64 = "x86_64-windows-gnu"  # mingw-w64 headers, links the UCRT (api-ms-win-crt-*) and KERNEL32 only
# macOS 11 (Big Sur): the first with arm64, the oldest zig supports; without a version zig takes its newest
MACOS_X86_64 = "x86_64-macos.11.0"
MACOS_AARCH64 = "aarch64-macos.11.0"

FMI2_PLATFORMS: dict[str, Platform] = {
    "linux64": Platform("linux64", "2.0", (LINUX_X86_64,), ".so", "linux"),
    "win64": Platform("win64", "2.0", (WINDOWS_X86_64,), ".dll", "windows"),
    "darwin64": Platform("darwin64", "2.0", (MACOS_X86_64, MACOS_AARCH64), ".dylib", "macos"),
}
FMI3_PLATFORMS: dict[str, Platform] = {
    "x86_64-linux": Platform("x86_64-linux", "3.0", (LINUX_X86_64,), ".so", "linux"),
    "aarch64-linux": Platform("aarch64-linux", "3.0", (LINUX_AARCH64,), ".so", "linux"),
    "x86_64-windows": Platform("x86_64-windows", "3.0", (WINDOWS_X86_64,), ".dll", "windows"),
    "x86_64-darwin": Platform("x86_64-darwin", "3.0", (MACOS_X86_64,), ".dylib", "macos"),
    "aarch64-darwin": Platform("aarch64-darwin", "3.0", (MACOS_AARCH64,), ".dylib", "macos"),
}


class CrossError(RuntimeError):
    """A cross-compilation failed; the message holds the command and the compiler's output."""


def zig_cc() -> list[str]:
    """The C compiler command of the pinned ziglang wheel."""
    return [sys.executable, "-m", "ziglang", "cc"]


def _os_of(triple: str) -> str:
    return "windows" if "-windows" in triple else "macos" if "-macos" in triple else "linux"


def compile_c(
    triple: str,
    sources: Sequence[Path],
    out: Path,
    includes: Iterable[Path] = (),
    defines: Iterable[str] = (),
    flags: Iterable[str] = (),
    libs: Iterable[str] = (),
    shared: bool = True,
) -> Path:
    """zig cc for `triple`: `sources` -> `out` (a shared library, or an executable with shared=False)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    kind = []
    if shared:
        kind = ["-shared"] if _os_of(triple) == "windows" else ["-shared", "-fPIC"]
        if _os_of(triple) == "macos":  # its id: the file name (not the temporary path), found beside its loader
            kind.append(f"-Wl,-install_name,@rpath/{out.name}")
    with tempfile.TemporaryDirectory(prefix="adxl_zig_") as tmp:
        # zig writes a .pdb and an import .lib beside a Windows output: keep them out of build/
        target = Path(tmp) / out.name
        cmd = [
            *zig_cc(), "-target", triple, *kind, *BASE_FLAGS, *flags,
            *(f"-I{p}" for p in includes), *(f"-D{d}" for d in defines),
            *(str(s) for s in sources), "-o", str(target), *(f"-l{lib}" for lib in libs),
        ]
        r = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if r.returncode != 0:
            raise CrossError(f"{' '.join(cmd)}\n{r.stdout}{r.stderr}")
        shutil.copyfile(target, out)
    return out


# Mach-O: thin 64-bit header magic (little-endian), fat header magic (big-endian), page alignment of slices
MH_MAGIC_64 = 0xFEEDFACF
FAT_MAGIC = 0xCAFEBABE
FAT_ALIGN_LOG2 = 14  # 16 KiB, the arm64 page (x86_64's 4 KiB divides it)


def merge_universal(slices: Sequence[Path], out: Path) -> Path:
    """A universal Mach-O file (fat header + each thin file at a 16 KiB boundary), like `lipo -create`."""
    blobs = [Path(p).read_bytes() for p in slices]
    archs = []
    for path, blob in zip(slices, blobs):
        magic, cputype, cpusubtype = struct.unpack_from("<III", blob)
        if magic != MH_MAGIC_64:
            raise CrossError(f"{path} is not a thin 64-bit Mach-O file (magic {magic:#x})")
        archs.append((cputype, cpusubtype))
    if len({a[0] for a in archs}) != len(archs):
        raise CrossError(f"two slices of the same architecture: {[str(p) for p in slices]}")
    align = 1 << FAT_ALIGN_LOG2
    offset = 8 + 20 * len(blobs)
    header = struct.pack(">II", FAT_MAGIC, len(blobs))
    body = b""
    for (cputype, cpusubtype), blob in zip(archs, blobs):
        start = -(-offset // align) * align
        body += b"\0" * (start - offset) + blob
        header += struct.pack(">IIIII", cputype, cpusubtype, start, len(blob), FAT_ALIGN_LOG2)
        offset = start + len(blob)
    # the body was built from offset 8 + 20n on: prepend the header, whose length that is
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_bytes(header + body)
    return Path(out)


def build_library(
    platform: Platform,
    sources: Sequence[Path],
    out: Path,
    includes: Iterable[Path] = (),
    defines: Iterable[str] = (),
    flags: Iterable[str] = (),
    libs: Iterable[str] = (),
) -> Path:
    """The shared library of `platform` (a universal file when it has several triples)."""
    includes, defines, flags, libs = list(includes), list(defines), list(flags), list(libs)
    if len(platform.triples) == 1:
        return compile_c(platform.triples[0], sources, out, includes, defines, flags, libs)
    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="adxl_slices_") as tmp:
        # each slice under the final file name: a Mach-O file records its own name (its install name)
        slices = [compile_c(t, sources, Path(tmp) / t / out.name, includes, defines, flags, libs) for t in platform.triples]
        return merge_universal(slices, out)
