"""Build step: the bench's compiled stepping loop, build/lib/chain_loop.so.

harness/chain_loop.c, compiled by gcc against the FMI 2.0 headers of the installed
fmpy (fmpy/c-code/).  harness.stepping loads it to step the chain's FMUs with no
Python call per step; without it the harness steps them from Python (the same
numbers, slower).
"""
from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCE = ROOT / "harness" / "chain_loop.c"
CFLAGS = ("-std=c11", "-O2", "-fPIC", "-Wall", "-Wextra", "-Werror")


def fmi_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def build(lib_dir: Path) -> Path:
    """lib_dir/chain_loop.so (harness.stepping.LIBRARY when lib_dir is build/lib)."""
    out = Path(lib_dir) / "chain_loop.so"
    out.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(["gcc", "-shared", *CFLAGS, f"-I{fmi_headers()}", str(SOURCE), "-o", str(out)], check=True)
    print(f"[build] {out.relative_to(ROOT) if out.is_relative_to(ROOT) else out}: the chain's compiled loop", flush=True)
    return out
