"""Build step: the native FMUs (C, no Python inside) and the native SSP.

For every model with a `fmu_src/<package>/model.c`:
  1. its variable table, generated from the ModelDef (fmu_src/common/codegen.py)
     into build/native/gen/<Identifier>/model_vars.h (never committed);
  2. fmi2.c (the strict FMI layer) + model.c compiled by gcc against the FMI 2.0
     headers of the installed fmpy (fmpy/c-code/, never copied into the repo);
  3. build/native/<Identifier>.fmu: modelDescription.xml from the same ModelDef
     (fmu_src/common/description.py), the Linux x86_64 binary, and the C sources
     listed under SourceFiles so that `fmpy compile` builds it for other platforms.
Then build/native/KyivBench.ssp: the bench's SSP packed with the native FMUs by
the packer of the pythonfmu SSP (harness/ssp_pack.py).

Run by build.py (cwd = repo root, the venv's python); importable by the tests.
"""
from __future__ import annotations

import importlib
import inspect
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Iterable

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from fmu_src.common.codegen import c_header  # noqa: E402
from fmu_src.common.description import COSIMULATION, model_description, to_bytes  # noqa: E402
from fmu_src.common.variables import ModelDef  # noqa: E402

NATIVE = ROOT / "build" / "native"
COMMON = ROOT / "fmu_src" / "common"
SOURCES = ("fmi2.c", "model.c")  # the compilation units, in SourceFiles
# shipped beside them (+ model_vars.h)
HEADERS = ("fmi2_model.h", "fmi2_states.h", "fmi_front.h", "native_slave.h", "fp_exact.h", "rng.h")
CFLAGS = (
    "-std=c11", "-O2", "-fPIC", "-Wall", "-Wextra", "-Werror",
    # bit-identical to Python: IEEE double arithmetic as written, no fused multiply-add
    "-ffp-contract=off", "-fno-fast-math",
    # only the fmi2 functions leave the library (FMI2_Export marks them)
    "-fvisibility=hidden",
)


def log(msg: str) -> None:
    print(f"[native] {msg}", flush=True)


def fmi_headers() -> Path:
    """The FMI 2.0 headers that come with fmpy."""
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").exists():
        raise FileNotFoundError(f"{path} has no fmi2Functions.h: is fmpy installed in the venv?")
    return path


def pythonfmu_models() -> dict[str, str]:
    """Model identifier -> package, as build.py builds them."""
    sys.path.insert(0, str(ROOT))
    build = importlib.import_module("build")
    return dict(build.PYTHON_FMUS)


def native_models() -> dict[str, str]:
    """The models that have C equations (fmu_src/<package>/model.c)."""
    return {i: p for i, p in pythonfmu_models().items() if (ROOT / "fmu_src" / p / "model.c").exists()}


def definition(identifier: str, package: str) -> ModelDef:
    """The ModelDef of a model: the one in fmu_src/<package>/definition.py named `identifier`."""
    module = importlib.import_module(f"fmu_src.{package}.definition")
    found = [d for _, d in inspect.getmembers(module) if isinstance(d, ModelDef) and d.name == identifier]
    if len(found) != 1:
        raise LookupError(f"fmu_src/{package}/definition.py defines {len(found)} ModelDef named {identifier!r}")
    return found[0]


def generate_header(defn: ModelDef, dest: Path) -> Path:
    """model_vars.h of `defn` into dest/ (rewritten only when it changes)."""
    dest.mkdir(parents=True, exist_ok=True)
    path = dest / "model_vars.h"
    text = c_header(defn)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path


def source_paths(package: str, gen_dir: Path) -> dict[str, Path]:
    """What goes under sources/ in the FMU: name -> file."""
    files = {"fmi2.c": COMMON / "fmi2.c", "model.c": ROOT / "fmu_src" / package / "model.c"}
    files.update({h: COMMON / h for h in HEADERS})
    files["model_vars.h"] = gen_dir / "model_vars.h"
    for extra in sorted((ROOT / "fmu_src" / package).glob("*.h")):  # a model's own headers, if any
        files[extra.name] = extra
    return files


def compile_binary(package: str, gen_dir: Path, out: Path, extra_flags: Iterable[str] = ()) -> Path:
    """gcc: fmi2.c + model.c -> a shared library."""
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [
        "gcc", "-shared", *CFLAGS, *extra_flags,
        f"-I{gen_dir}", f"-I{ROOT / 'fmu_src' / package}", f"-I{COMMON}", f"-I{fmi_headers()}",
        str(COMMON / "fmi2.c"), str(ROOT / "fmu_src" / package / "model.c"),
        "-o", str(out), "-lm",
    ]
    subprocess.run(cmd, check=True)
    return out


def build_native_fmu(identifier: str, package: str, dest_dir: Path = NATIVE) -> Path:
    """build/native/<identifier>.fmu."""
    defn = definition(identifier, package)
    gen_dir = dest_dir / "gen" / identifier
    generate_header(defn, gen_dir)
    binary = compile_binary(package, gen_dir, dest_dir / "obj" / identifier / f"{identifier}.so")
    xml = to_bytes(model_description(defn, COSIMULATION, "adxl-fmu native (C, gcc)", source_files=SOURCES))
    fmu = dest_dir / f"{identifier}.fmu"
    tmp = fmu.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml)
        z.write(binary, f"binaries/linux64/{identifier}.so")
        for name, path in sorted(source_paths(package, gen_dir).items()):
            z.write(path, f"sources/{name}")
    tmp.replace(fmu)
    return fmu


def build_native_ssp(fmus: dict[str, Path], out: Path) -> Path:
    """build/native/KyivBench.ssp: the bench's SSD and presets with the native FMUs (issue 3's packer)."""
    from harness.ssp_pack import pack_ssp  # validates the archive against the SSP 1.0 schemas too

    return pack_ssp(fmus, out)


def main() -> int:
    NATIVE.mkdir(parents=True, exist_ok=True)
    fmus = {}
    for identifier, package in native_models().items():
        log(f"building build/native/{identifier}.fmu")
        fmus[identifier] = build_native_fmu(identifier, package)
    missing = sorted(set(pythonfmu_models()) - set(fmus))
    if missing:
        log(f"no C equations yet for {', '.join(missing)}")
    else:
        ssp = build_native_ssp(fmus, NATIVE / "KyivBench.ssp")
        log(f"{ssp.relative_to(ROOT)}: packed and validated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
