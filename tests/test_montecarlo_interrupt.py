"""Ctrl-C during `montecarlo --json`: one JSON object saying it was interrupted (exit 130), no
traceback from the command or from its worker processes, and no process left behind.

A terminal's Ctrl-C sends SIGINT to the whole foreground process group, the LocalCluster's
worker processes included: the test does the same (the command in a session of its own, SIGINT
to its group) once the campaign is under way (its progress bar has appeared)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

from cli_helpers import ROOT, one_json


def _ctrl_c_as_in_a_terminal() -> None:
    """SIGINT's default action in the child, as in a terminal's foreground job (a test run in the
    background, e.g. `pytest &` in a script, would hand it an ignored SIGINT)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _group_gone(pgid: int, within_s: float) -> bool:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def test_ctrl_c_gives_json_and_no_worker_tracebacks(tmp_path):
    p = subprocess.Popen([sys.executable, "-m", "harness", "montecarlo", "--n", "400", "--duration", "2", "--workers", "2",
                          "--json", "--out", str(tmp_path / "mc")],
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                         preexec_fn=_ctrl_c_as_in_a_terminal)
    err: list[str] = []
    reader = threading.Thread(target=lambda: err.extend(iter(lambda: p.stderr.read(1), "")), daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 90
        while "instances" not in "".join(err):  # the progress bar: the tasks are submitted
            assert p.poll() is None and time.monotonic() < deadline, "".join(err)[-3000:]
            time.sleep(0.05)
        time.sleep(1.0)  # the workers are busy with their first instances
        os.killpg(p.pid, signal.SIGINT)
        out = p.stdout.read()
        p.wait(timeout=60)
        reader.join(timeout=10)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=10)
    stderr = "".join(err)
    assert p.returncode == 130, (p.returncode, stderr[-3000:])
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr[-3000:]
    d = one_json(subprocess.CompletedProcess(p.args, p.returncode, out, stderr))
    assert d["ok"] is False and "interrupted" in d["error"], d
    assert _group_gone(p.pid, 30), "worker processes outlived the command"
