"""`compare` (and `calibrate`, through the one log reader) reads only regular files: /dev/zero
read until memory ran out, a FIFO or a serial port (`/dev/ttyACM0`, most likely meant for
`log --port`) blocked for ever.  Each is refused at once (exit 3, JSON with --json) with what
the path is and what to do instead.  The child's address space is capped, so that a reader
that does read /dev/zero fails fast here instead of taking the machine's memory."""
from __future__ import annotations

import os
import resource
import subprocess
import sys
import tty

import pytest

from cli_helpers import ROOT, one_json

MEMORY_CAP = 3 << 30  # bytes of address space for the child: ample for the harness, not for /dev/zero


def _cap() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


def run(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "harness", *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                          timeout=20, preexec_fn=_cap)


def refused(path, *words: str, verb: str = "compare") -> dict:
    p = run(verb, path, "--json")
    assert p.returncode == 3, (p.returncode, p.stdout[-500:], p.stderr[-2000:])
    assert "Traceback" not in p.stderr, p.stderr[-2000:]
    d = one_json(p)
    assert d["ok"] is False and str(path) in d["error"], d
    for w in words:
        assert w in d["error"], (w, d["error"])
    assert d["error"] in p.stderr  # the same sentence for people
    return d


def test_a_regular_log_still_reads():
    p = run("compare", ROOT / "harness" / "data" / "paper_reported.csv", "--json", "--duration", "0.2")
    assert p.returncode == 0, p.stderr[-2000:]


def test_dev_zero_is_refused_at_once():
    refused("/dev/zero", "not a regular file", "character device")


def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path):
    fifo = tmp_path / "stream"
    os.mkfifo(fifo)
    refused(fifo, "not a regular file", "FIFO")


def test_a_serial_port_points_to_log_port():
    master, slave = os.openpty()
    try:
        tty.setraw(slave)
        name = os.ttyname(slave)
        d = refused(name, "not a regular file", "terminal")
        assert f"log --port {name}" in d["error"]  # the likely intent: record it, then compare the file
    finally:
        os.close(slave)
        os.close(master)


def test_a_directory_is_refused(tmp_path):
    refused(tmp_path, "directory")


@pytest.mark.parametrize("verb", ["calibrate"])
def test_calibrate_refuses_them_too(verb):
    refused("/dev/zero", "not a regular file", verb=verb)
