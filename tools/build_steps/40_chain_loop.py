"""Build step: the bench's compiled stepping loop, build/lib/chain_loop.so.

harness/chain_loop.c, compiled by gcc against the FMI 2.0 headers of the installed
fmpy (fmpy/c-code/).  harness.stepping loads it to step the chain's FMUs with no
Python call per step; without it the harness steps them from Python (same numbers).

Run by build.py (cwd = repo root, the venv's python).
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCE = ROOT / "harness" / "chain_loop.c"
OUT = ROOT / "build" / "lib" / "chain_loop.so"
CFLAGS = ("-std=c11", "-O2", "-fPIC", "-Wall", "-Wextra", "-Werror")


def fmi_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def build(out: Path = OUT) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(["gcc", "-shared", *CFLAGS, f"-I{fmi_headers()}", str(SOURCE), "-o", str(out)], check=True)
    return out


def main() -> int:
    print(f"[chain loop] {build().relative_to(ROOT)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
