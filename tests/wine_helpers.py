"""Run Windows programs under Wine (Debian's wine64) for the tests of the win64 binaries.

    exe = wine_helpers.compile_exe([source], tmp / "driver.exe", includes=[...])  # zig cc, x86_64-windows
    r = wine_helpers.run([exe, arg, ...], timeout=120)                           # a CompletedProcess

Wine's start-up costs seconds (a new prefix about 10 s, then about 1 s per process), so a
test module runs one process for all its cases where it can.  The prefix lives in
build/wine/prefix (made on first use, kept between runs; WINEPREFIX overrides); WINEDEBUG=-all
keeps Wine's own chatter out of the output.  Paths are passed as Unix paths: Wine maps them
(drive Z: is the root).  `require_wine()` skips the calling test, naming the Debian package,
when Wine is absent.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Iterable, Sequence
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PREFIX = ROOT / "build" / "wine" / "prefix"
DEBIAN_PACKAGE = "wine64"
# Debian's wine64 puts the 64-bit loader here; /usr/bin/wine would also look for wine32
LOADERS = ("/usr/lib/wine/wine64", "wine64", "wine")


def wine() -> str | None:
    """The 64-bit Wine loader, or None when Wine is not installed."""
    for loader in LOADERS:
        found = loader if os.access(loader, os.X_OK) else shutil.which(loader)
        if found:
            return found
    return None


def require_wine() -> str:
    """The Wine loader; skips the test (naming the Debian package to install) when there is none."""
    loader = wine()
    if loader is None:
        pytest.skip(f"Wine is not installed: apt-get install {DEBIAN_PACKAGE} (Debian) to run the win64 binaries")
    return loader


def environment(prefix: Path | None = None) -> dict[str, str]:
    """The environment of a Wine run: a prefix of ours, no debug output, no GUI needed."""
    env = dict(os.environ)
    env.setdefault("WINEPREFIX", str(prefix or PREFIX))
    env["WINEDEBUG"] = "-all"
    env["WINEDLLOVERRIDES"] = "mscoree,mshtml="  # no Mono / Gecko installer dialogs in a new prefix
    env.pop("DISPLAY", None)
    Path(env["WINEPREFIX"]).mkdir(parents=True, exist_ok=True)
    return env


def run(argv: Sequence[os.PathLike | str], timeout: float = 300, prefix: Path | None = None,
        cwd: Path | None = None) -> subprocess.CompletedProcess:
    """argv[0] (a Windows .exe) under Wine with argv[1:]; stdout and stderr as text."""
    loader = require_wine()
    return subprocess.run([loader, *(str(a) for a in argv)], capture_output=True, text=True, timeout=timeout, check=False,
                          env=environment(prefix), cwd=cwd)


def compile_exe(sources: Sequence[Path], out: Path, includes: Iterable[Path] = (), defines: Iterable[str] = (),
                flags: Iterable[str] = ()) -> Path:
    """A Windows x86_64 executable from C sources, by zig cc (tools/build_steps/cross.py)."""
    from tools.build_steps import cross

    return cross.compile_c(cross.WINDOWS_X86_64, sources, out, includes=includes, defines=defines, flags=flags,
                           shared=False)
