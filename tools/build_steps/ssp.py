"""Build step: build/KyivBench.ssp, the bench as an SSP 1.0 archive.

SystemStructure.ssd (ssp/) at the root; build/{GravitySource,Accelerometer,
ArduinoADC}.fmu and every preset (ssp/parameters/*.ssv) under resources/.
The packer (harness/ssp_pack.py, also used for build/native/KyivBench.ssp)
validates the result against the SSP 1.0 schemas with fmpy's read_ssd.
"""
from __future__ import annotations

from pathlib import Path

from harness.ssp_pack import pack_ssp

ROOT = Path(__file__).resolve().parents[2]


def build(build_dir: Path) -> Path:
    """build_dir/KyivBench.ssp from the pythonfmu FMUs in build_dir."""
    out = pack_ssp(build_dir, build_dir / "KyivBench.ssp")
    print(f"[build] {out.relative_to(ROOT)}: packed and validated against the SSP 1.0 schemas", flush=True)
    return out
