"""Build step: build/KyivBench.ssp, the bench as an SSP 1.0 archive.

SystemStructure.ssd (ssp/) at the root; build/{GravitySource,Accelerometer,
ArduinoADC}.fmu and every preset (ssp/parameters/*.ssv) under resources/.
The packer (harness/ssp_pack.py, also used for build/native/KyivBench.ssp)
validates the result against the SSP 1.0 schemas with fmpy's read_ssd.
Run by build.py (cwd = repo root, the venv's python).
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from harness.ssp_pack import pack_ssp  # noqa: E402  (re-exported: 30_native.py finds it here too)

BUILD = ROOT / "build"


def main() -> int:
    out = pack_ssp(BUILD, BUILD / "KyivBench.ssp")
    print(f"[build] {out.relative_to(ROOT)}: packed and validated against the SSP 1.0 schemas", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
