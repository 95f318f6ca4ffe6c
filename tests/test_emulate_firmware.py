"""`harness emulate --firmware`: the real firmware on the virtual UNO started by the harness,
recorded by `harness log` unchanged and read by `compare` like any log; every row kept
across a reset of the board (DTR) and a restart; the options checked."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from virtual_uno_helpers import read_until, skip_unless_built

from harness import logfile
from harness import virtual_uno as vu
from harness.__main__ import main

ROOT = Path(__file__).resolve().parent.parent
HARNESS = [sys.executable, "-m", "harness"]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


@pytest.fixture(autouse=True)
def _built():
    skip_unless_built()


class Emulate:
    """`harness emulate --firmware` as a process (stopped at the end of the test)."""

    def __init__(self, link: Path, *args: str) -> None:
        self.link = link
        self.proc = subprocess.Popen(HARNESS + ["emulate", "--firmware", "--link", str(link), "--json", *args],
                                     cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 30
        while not link.is_symlink():
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"no link: {self.proc.communicate()}")
            time.sleep(0.02)

    def stop(self, sig=signal.SIGTERM) -> dict:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        out, err = self.proc.communicate(timeout=30)
        assert self.proc.returncode == 0, err
        return json.loads(out)


@pytest.fixture
def emulate():
    made = []

    def start(link, *args):
        e = Emulate(link, *args)
        made.append(e)
        return e

    yield start
    for e in made:
        if e.proc.poll() is None:
            e.proc.kill()
            e.proc.communicate()


def sent_rows(data: bytes) -> list[tuple[int, int, int, int]]:
    import re

    return [tuple(int(g) for g in m.groups()) for m in re.finditer(rb"(\d+),(\d+),(\d+),(\d+)\r\n", data)]


def test_log_records_it_unchanged_and_compare_passes(tmp_path, emulate, capsys):
    link, sent = tmp_path / "tty", tmp_path / "sent.bin"
    e = emulate(link, "--duration", "4", "--speed", "0", "--sent", str(sent), "--orientation", "x-down")
    out = tmp_path / "uno.csv"
    assert main(["log", "--port", str(link), "--samples", "150", "--orientation", "x-down", "--out", str(out),
                 "--json"]) == 0
    summary = e.stop()
    assert summary["ok"] and summary["stopped"] in ("duration", "signal") and summary["firmware"].endswith(".elf")
    log = logfile.read(out)
    sketch = vu.read_sketch()
    # the sketch's announcement is the log's metadata, untouched
    want = {"device": sketch.device, "adc_bits": "10", "vref": sketch.vref, "supply": sketch.supply,
            "rate_hz": str(sketch.rate_hz), "firmware": sketch.firmware, "orientation": "x-down"}
    assert {k: log.metadata[k] for k in want} == want
    # every row as the firmware printed it (t_s = t_ms / 1000)
    rows = sent_rows(sent.read_bytes())
    assert len(log.rows) == 150 and not log.problems
    assert [(round(r.t_s * 1000), r.x, r.y, r.z) for r in log.rows] == rows[:150]
    capsys.readouterr()
    assert main(["compare", str(out), "--check", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] is True


def test_log_keeps_every_row_across_a_reset_and_a_restart(tmp_path, emulate):
    """SIGUSR1 to `emulate` resets the board (the DTR reset), then `emulate` is stopped and started
    again on the same link: `log` marks the reset and the gap and keeps every row either board sent."""
    link = tmp_path / "tty"
    e1 = emulate(link, "--speed", "3", "--sent", str(tmp_path / "sent1"))
    out = tmp_path / "log.csv"
    log = subprocess.Popen(HARNESS + ["log", "--port", str(link), "--samples", "220", "--out", str(out), "--json",
                                      "--reconnect-timeout", "10"], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    # wait for rows, reset the board, let it stream again, then stop it
    deadline = time.monotonic() + 30
    while not out.exists() or out.read_text().count("\n") < 60:
        assert time.monotonic() < deadline and log.poll() is None, log.communicate()
        time.sleep(0.05)
    e1.proc.send_signal(signal.SIGUSR1)
    time.sleep(0.3)
    s1 = e1.stop()
    assert s1["boots"] == 2  # the power-on and the reset
    time.sleep(0.3)
    e2 = emulate(link, "--speed", "3", "--sent", str(tmp_path / "sent2"))
    out_text, err = log.communicate(timeout=60)
    e2.stop()
    summary = json.loads(out_text)
    assert log.returncode == 0, err
    assert summary["rows"] == 220 and summary["device_resets"] == 2 and len(summary["gaps"]) == 1
    logged = [(r.x, r.y, r.z) for r in logfile.read(out).rows]
    first = [r[1:] for r in sent_rows((tmp_path / "sent1").read_bytes())]
    second = [r[1:] for r in sent_rows((tmp_path / "sent2").read_bytes())]
    assert logged == (first + second)[:220]
    assert len(first) >= 60 and logged[len(first):] == second[: 220 - len(first)]
    # the row the reset cut off and the one the stop cut off are reported bad lines, never silently
    # wrong rows: each is the start of a row the firmware sent
    assert summary["bad_lines"] <= 2, summary["problems"]
    sent = (tmp_path / "sent1").read_bytes()
    for p in summary["problems"]:
        assert p["text"].split("#")[0].encode() in sent, p


def test_the_written_config_runs_by_hand(tmp_path):
    cfg, link = tmp_path / "uno.cfg", tmp_path / "tty"
    assert main(["emulate", "--firmware", "--link", str(link), "--duration", "0.3", "--speed", "0",
                 "--schedule", "z-up@0,x-up@0.1", "--write-config", str(cfg)]) == 0
    text = cfg.read_text()
    assert f"elf {vu.ELF}" in text and "duration 0.3" in text and text.count("\nat 0.1 gravity ") == 3
    proc = subprocess.Popen([str(vu.BOARD), str(cfg)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        while not link.is_symlink():
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.01)
        fd = os.open(link, os.O_RDWR | os.O_NOCTTY)
        data = read_until(fd, lambda _: False)
        os.close(fd)
    finally:
        out, _ = proc.communicate(timeout=30)
    assert data.startswith(b"# device: ADXL335\r\n") and json.loads(out.splitlines()[-1])["ok"]
    rows = np.array(sent_rows(data))
    assert rows[rows[:, 0] < 90, 3].min() > 380 and rows[rows[:, 0] > 130, 1].min() > 380  # z up, then x up


@pytest.mark.parametrize("args, words", [
    (["--garbage", "0.1"], ["--garbage", "does not apply to --firmware"]),
    (["--rate", "500"], ["--rate", "edit the sketch"]),
    (["--schedule", "z-up@0,sideways@2"], ["sideways", "unknown orientation"]),
    (["--schedule", "z-up@1,x-up@0.5"], ["x-up@0.5", "increasing"]),
    (["--speed", "-1"], ["--speed -1.0", ">= 0"]),
])
def test_bad_options_are_named(tmp_path, capsys, args, words):
    code = main(["emulate", "--firmware", "--link", str(tmp_path / "tty"), "--json", *args])
    out = json.loads(capsys.readouterr().out)
    assert code == 3 and out["ok"] is False
    for w in words:
        assert w in out["error"]
    assert not (tmp_path / "tty").exists()


def test_firmware_options_need_firmware_and_a_missing_elf_is_named(tmp_path, capsys):
    assert main(["emulate", "--link", str(tmp_path / "tty"), "--schedule", "z-up@0"]) == 3
    assert "--schedule applies to the real firmware: add --firmware" in capsys.readouterr().err
    assert main(["emulate", "--firmware", str(tmp_path / "none.elf"), "--link", str(tmp_path / "tty")]) == 3
    err = capsys.readouterr().err
    assert "none.elf" in err and "build.py build" in err and "gcc-avr" in err
    bad = tmp_path / "bad.elf"
    bad.write_bytes(b"\x7fELF, but not for an AVR")
    assert main(["emulate", "--firmware", str(bad), "--link", str(tmp_path / "tty"), "--json"]) == 3
    out = json.loads(capsys.readouterr().out)
    assert out["ok"] is False and "bad.elf is not an AVR ELF" in out["error"]
