"""The linter: `ruff check .` over the repository, with pyproject.toml's configuration, finds nothing."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_finds_nothing():
    p = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise", "."],
                       cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, f"ruff check . found:\n{p.stdout}{p.stderr}"


def test_ruff_fails_on_a_finding(tmp_path):
    """The check can fail: the same configuration flags an unused import and a long line."""
    bad = tmp_path / "bad.py"
    bad.write_text("import os\n" + "x = " + "1 + " * 40 + "1\n")
    p = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--config", str(ROOT / "pyproject.toml"),
                        "--output-format", "concise", str(bad)], cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 1 and "F401" in p.stdout and "E501" in p.stdout, p.stdout + p.stderr
