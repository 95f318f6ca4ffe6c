"""The installable project: pyproject.toml's command is in .venv (build.py installs it) and runs the harness."""
from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

from harness import __main__ as cli

ROOT = Path(__file__).resolve().parent.parent


def test_the_command_is_the_harness_main():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["scripts"] == {"adxl-fmu": "harness.__main__:main"}
    assert callable(cli.main)


def test_the_installed_command_lists_every_verb():
    exe = Path(sys.executable).parent / "adxl-fmu"
    assert exe.exists(), f"{exe} is missing: `python3 build.py build` installs the project into .venv"
    p = subprocess.run([str(exe), "--help"], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    for verb in ("bench", "calibrate", "compare", "emulate", "log", "montecarlo", "paper", "simulate"):
        assert verb in p.stdout, verb
    p = subprocess.run([str(exe), "compare", "harness/data/paper_reported.csv", "--json"], capture_output=True, text=True,
                       cwd=ROOT)
    assert p.returncode == 0 and '"ok": true' in p.stdout, p.stderr
