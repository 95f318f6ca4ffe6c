"""`log`: the file always describes the rows that follow its header.  A device that announces
another resolution mid-stream (`# adc_bits: 12` after the header is written: reflashed, or
another board on the same port after a reset) sends counts the file's `adc_bits` does not
describe; the logger must not save them as rows (neither those above 1023 nor those that
merely look like 10-bit counts), keeps each as a `# bad line` comment, says why, and takes
rows again when the device returns to the file's resolution.  Every row the logger saved is
a row `compare` reads.

The device is this test, on the master side of a real pseudo-terminal; the logger is
`python -m harness log` in a subprocess reading the slave side through pyserial."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import tty
from pathlib import Path

from cli_helpers import ROOT, harness, one_json

TEN = [(0, 307, 307, 368), (10, 308, 306, 369), (20, 307, 307, 368), (30, 306, 308, 367)]
TWELVE = [(40, 1229, 1228, 1474), (50, 800, 900, 1000), (60, 1230, 1229, 1473), (70, 500, 501, 502)]
BACK = [(80, 307, 306, 368), (90, 308, 307, 369)]


def _stream() -> bytes:
    lines = ["# device: ADXL335", "# adc_bits: 10", "# vref: 5.0", "# supply: 3.0", "t_ms,x,y,z"]
    lines += [",".join(map(str, r)) for r in TEN]
    lines += ["# adc_bits: 12"] + [",".join(map(str, r)) for r in TWELVE]
    lines += ["# adc_bits: 10"] + [",".join(map(str, r)) for r in BACK]
    return ("\r\n".join(lines) + "\r\n").encode()


def _opened_by(pid: int, path: str) -> bool:
    """Whether process `pid` holds `path` open (the logger has opened the port)."""
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except FileNotFoundError:
        return False
    for fd in fds:
        try:
            if os.readlink(f"/proc/{pid}/fd/{fd}") == path:
                return True
        except OSError:
            continue
    return False


def record(tmp_path: Path, data: bytes) -> tuple[dict, Path]:
    """`log` on a real pty; this test plays the device: it sends `data` once the logger holds the
    port open, then hangs up (the logger stops: port lost).  The summary and the log."""
    master, slave = os.openpty()
    tty.setraw(slave)
    port = os.ttyname(slave)
    os.close(slave)
    out = tmp_path / "log.csv"
    logger = subprocess.Popen([sys.executable, "-m", "harness", "log", "--port", port, "--out", str(out),
                               "--reconnect-timeout", "0", "--duration", "30", "--json"],
                              cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        while not _opened_by(logger.pid, port):
            assert logger.poll() is None and time.monotonic() < deadline, logger.communicate()
            time.sleep(0.02)
        time.sleep(0.5)  # pyserial flushes the input queue right after opening
        os.write(master, data)
        time.sleep(1.0)  # read by the logger
    finally:
        os.close(master)
        stdout, stderr = logger.communicate(timeout=30)
    assert logger.returncode == 0, stderr
    return json.loads(stdout), out


def test_rows_in_another_resolution_are_not_saved_under_the_files_adc_bits(tmp_path):
    s, out = record(tmp_path, _stream())
    assert s["stopped"] == "port lost"
    text = out.read_text(encoding="utf-8")
    assert "# adc_bits: 10" in text.split("t_s,x,y,z")[0]  # the file's resolution, before the header
    # the rows of the file are exactly the 10-bit rows the device sent
    header = text.splitlines().index("t_s,x,y,z")
    rows = [tuple(int(round(float(v) * 1000)) if i == 0 else int(v) for i, v in enumerate(line.split(",")))
            for line in text.splitlines()[header + 1:] if line and not line.startswith("#")]
    assert rows == TEN + BACK, rows
    assert s["rows"] == len(TEN + BACK)
    # each 12-bit line is kept as a comment, counted as a bad line, and the summary says why
    assert s["bad_lines"] == len(TWELVE)
    assert all("adc_bits" in p["detail"] and "12" in p["detail"] for p in s["problems"]), s["problems"]
    assert any("adc_bits" in w for w in s["warnings"]), s["warnings"]
    for _, x, y, z in TWELVE:
        assert f"{x},{y},{z}" in text
    # and compare reads every row the logger saved, skipping none
    p = harness("compare", out, "--json", "--duration", "0.2")
    d = one_json(p)
    assert p.returncode == 0 and d["rows"] == s["rows"] and d["problems"] == [], (p.stderr, d.get("problems"))


def test_a_resolution_announced_before_the_first_row_becomes_the_files(tmp_path):
    """Before the header is written the announcement is simply the file's adc_bits (as today)."""
    s, out = record(tmp_path, b"# adc_bits: 12\r\nt_ms,x,y,z\r\n0,1229,1228,1474\r\n10,4095,0,2000\r\n")
    assert s["rows"] == 2 and s["bad_lines"] == 0, s
    assert "# adc_bits: 12" in Path(out).read_text(encoding="utf-8")
