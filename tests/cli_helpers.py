"""Running `python -m harness VERB ...` as a user would: a subprocess in the repository root."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER_LOG = ROOT / "harness" / "data" / "paper_reported.csv"


def harness(*args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    """The command line, run from the repository root with the test's interpreter (.venv)."""
    return subprocess.run([sys.executable, "-m", "harness", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def one_json(p: subprocess.CompletedProcess) -> dict:
    """stdout must be exactly one JSON object and nothing else."""
    text = p.stdout.strip()
    assert text, f"nothing on stdout; stderr: {p.stderr[-2000:]}"
    obj, end = json.JSONDecoder().raw_decode(text)
    assert end == len(text), f"stdout holds more than one JSON object: {text[end:end + 200]!r}"
    assert isinstance(obj, dict)
    return obj


def clean_error(p: subprocess.CompletedProcess, code: int, *words: str) -> str:
    """A user error: the exit code, the words in the message on stderr, no traceback."""
    assert p.returncode == code, (p.returncode, p.stdout[-1000:], p.stderr[-2000:])
    assert "Traceback" not in p.stderr and "Traceback" not in p.stdout, p.stderr
    for w in words:
        assert w in p.stderr, (w, p.stderr)
    return p.stderr


def is_png(path: Path) -> bool:
    data = Path(path).read_bytes()
    return data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
