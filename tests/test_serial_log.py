"""`harness log` end to end through a real pseudo-terminal: the emulator and the
logger run as separate processes, pyserial reads a real pty (nothing mocked);
the emulator's --record file says what was sent, the log must hold every good row
of it, and every bad line must be reported with its line number."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tty
from datetime import datetime
from pathlib import Path
from typing import Optional

import pytest
import serial

from harness import emulate, log_settings, logfile, orientations, serial_log

ROOT = Path(__file__).resolve().parent.parent
HARNESS = [sys.executable, "-m", "harness"]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}

# What each kind of injected garbage must be reported as (harness/emulate.py garbage_line).
GARBAGE_REASONS = {
    "text": {logfile.FIELD_COUNT},
    "fields": {logfile.FIELD_COUNT},
    "range": {logfile.OUT_OF_RANGE},
    "non-numeric": {logfile.NON_NUMERIC},
    "bytes": {logfile.NOT_UTF8},
    "empty": {logfile.EMPTY},
}


class Emulator:
    """`harness emulate` as a subprocess; stopped (SIGTERM) at the end of the test."""

    def __init__(self, tmp: Path, *args: str) -> None:
        self.link = tmp / "ttyV0"
        self.record = tmp / "sent.jsonl"
        self.proc = subprocess.Popen(
            HARNESS + ["emulate", "--link", str(self.link), "--record", str(self.record), *args],
            cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 20
        while not self.link.exists():
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"the emulator did not create its link: {self.proc.communicate()}")
            time.sleep(0.02)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        out, err = self.proc.communicate(timeout=15)
        assert self.proc.returncode == 0, err
        assert not self.link.exists(), "the emulator leaves no link behind"

    def sent(self) -> list[dict]:
        return [json.loads(line) for line in self.record.read_text().splitlines()]


@pytest.fixture
def emulator(tmp_path):
    made = []

    def start(*args):
        e = Emulator(tmp_path, *args)
        made.append(e)
        return e

    yield start
    for e in made:
        e.stop()


def log_cmd(port, out, *args):
    return HARNESS + ["log", "--port", str(port), "--out", str(out), *args]


def run_log(port, out, *args, timeout=60):
    r = subprocess.run(log_cmd(port, out, *args, "--json"), cwd=ROOT, env=ENV, capture_output=True, text=True,
                       timeout=timeout)
    summary = json.loads(r.stdout) if r.stdout.strip() else None
    return r, summary


def sent_rows(records):
    """The rows that reached the host (the emulator's record names those it dropped unread)."""
    return [r for r in emulate.arrived(records) if r["kind"] == "row"]


def as_tuple(rec):
    return tuple(int(v) for v in rec["text"].split(","))


def test_every_row_sent_is_logged_with_its_metadata(tmp_path, emulator):
    emu = emulator("--speed", "10", "--boot-delay", "0.3", "--supply", "3.0")
    out = tmp_path / "log.csv"
    r, s = run_log(emu.link, out, "--samples", "300", "--orientation", "z-up", "--baud", "115200")
    assert r.returncode == 0, r.stderr
    assert s["rows"] == 300 and s["bad_lines"] == 0 and s["gaps"] == [] and s["stopped"] == "samples"
    log = logfile.read(out)
    assert log.problems == []
    m = log.metadata
    assert (m["device"], m["adc_bits"], m["vref"], m["supply"], m["rate_hz"]) == ("ADXL335_typical", "10", "5", "3", "100")
    assert (m["port"], m["baud"], m["orientation"]) == (str(emu.link), "115200", "z-up")
    assert m["firmware"].startswith("adxl335_logger")
    datetime.fromisoformat(m["started"])
    sent = sent_rows(emu.sent())[:300]
    assert sent[0]["sample"] == 0  # the UNO resets on open: nothing was sent before the logger came
    assert [(r.t_s, r.x, r.y, r.z) for r in log.rows] == [
        (t / 1000, x, y, z) for t, x, y, z in map(as_tuple, sent)]


def test_faults_every_good_row_arrives_every_bad_line_reported(tmp_path, emulator):
    emu = emulator("--speed", "10", "--boot-delay", "0.3", "--garbage", "0.06", "--split", "0.1",
                   "--hangup-at", "1.5", "--hangup-pause", "0.5", "--tear", "--fault-seed", "7")
    out = tmp_path / "log.csv"
    r, s = run_log(emu.link, out, "--samples", "400", "--reconnect-timeout", "10")
    assert r.returncode == 0, r.stderr
    records = emu.sent()
    log = logfile.read(out)
    assert log.problems == []  # the logger writes bad lines as comments only

    # -- every good row, in order, across the hang-up --------------------------------
    s1 = [x for x in sent_rows(records) if x["session"] == 1]
    s2 = [x for x in sent_rows(records) if x["session"] == 2]
    assert len(s1) == 150  # --hangup-at 1.5 simulated s at 100 Hz
    assert any(x.get("split") for x in s1 + s2[:250]), "some rows went out in two writes"
    expected = s1 + s2[: 400 - len(s1)]
    assert [(r.x, r.y, r.z) for r in log.rows] == [as_tuple(x)[1:] for x in expected]
    assert s["rows"] == 400
    # t_s: the device's own clock within a session, going on by the host clock after the reset
    t = [r.t_s for r in log.rows]
    assert all(b > a for a, b in zip(t, t[1:]))
    assert t[:150] == [as_tuple(x)[0] / 1000 for x in s1]
    t2 = t[150:]
    ms2 = [as_tuple(x)[0] for x in expected[150:]]
    assert all(abs((b - t2[0]) - (m - ms2[0]) / 1000) < 1e-6 for b, m in zip(t2, ms2))

    # -- the hang-up: survived, marked, the board reset ---------------------------------
    assert len(s["gaps"]) == 1 and s["gaps"][0]["back"] and s["gaps"][0]["lost_at_s"] == t[149]
    assert len(log.gaps) == 1 and log.rows[149].line < log.gaps[0].line < log.rows[150].line
    assert s["device_resets"] == 1
    assert any(c.text.startswith("reset:") for c in log.comments)

    # -- every bad line that reached the logger is reported, with its line in the file ---
    last = expected[-1]["n"]
    garbage = [x for x in emulate.arrived(records) if x["kind"] == "garbage" and x["n"] < last]
    assert len(garbage) >= 10 and {x["garbage"] for x in garbage} == set(GARBAGE_REASONS)
    torn = [x for x in records if x["kind"] == "torn"]
    assert len(torn) == 1
    problems = s["problems"]
    reported_torn = [p for p in problems if p["reason"] == logfile.PARTIAL]
    # the half row sent just before the hang-up is reported as a partial line, never logged as a row
    assert [p["text"] for p in reported_torn] == [torn[0]["text"]]
    others = [p for p in problems if p["reason"] != logfile.PARTIAL]
    assert [p["text"] for p in others] == [x["text"] for x in garbage]
    for p, x in zip(others, garbage):
        assert p["reason"] in GARBAGE_REASONS[x["garbage"]], (p, x)
    lines = out.read_text(encoding="utf-8").splitlines()
    for p in problems:
        assert lines[p["line"] - 1].startswith(f"# bad line ({p['reason']}), serial line {p['serial_line']}:")
    assert s["bad_lines"] == len(problems) == len(garbage) + 1
    counts = {k: v["count"] for k, v in s["bad_by_reason"].items()}
    assert sum(counts.values()) == len(problems)


def test_ctrl_c_stops_cleanly(tmp_path, emulator):
    emu = emulator("--boot-delay", "0.2")
    out = tmp_path / "log.csv"
    p = subprocess.Popen(log_cmd(emu.link, out, "--json"), cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    _wait_rows(out, 20, p)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=15)
    assert p.returncode == 0, stderr
    s = json.loads(stdout)
    assert s["stopped"] == "interrupted" and s["rows"] >= 20
    log = logfile.read(out)
    assert log.problems == [] and len(log.rows) == s["rows"]
    assert [(r.x, r.y, r.z) for r in log.rows] == [as_tuple(x)[1:] for x in sent_rows(emu.sent())[: s["rows"]]]


def test_a_killed_logger_loses_at_most_the_line_being_read(tmp_path, emulator):
    emu = emulator("--speed", "2", "--boot-delay", "0.2")
    out = tmp_path / "log.csv"
    p = subprocess.Popen(log_cmd(emu.link, out), cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    _wait_rows(out, 30, p)
    p.kill()
    p.wait(timeout=10)
    log = logfile.read(out)
    assert log.problems == [] and len(log.rows) >= 30
    sent = sent_rows(emu.sent())
    assert [(r.x, r.y, r.z) for r in log.rows] == [as_tuple(x)[1:] for x in sent[: len(log.rows)]]
    assert out.read_bytes().endswith(b"\n")


def test_no_valid_row_exits_non_zero(tmp_path, emulator):
    emu = emulator("--boot-delay", "30")  # it never gets to its first row
    out = tmp_path / "log.csv"
    r, s = run_log(emu.link, out, "--duration", "0.8")
    assert r.returncode == 1
    assert "no valid row" in r.stderr
    assert s["rows"] == 0 and s["stopped"] == "duration" and not s["ok"]
    assert logfile.read(out).rows == []  # the file is still a valid, empty log


def test_a_port_that_does_not_come_back(tmp_path, emulator):
    emu = emulator("--speed", "5", "--boot-delay", "0.2", "--hangup-at", "0.5", "--hangup-pause", "30")
    out = tmp_path / "log.csv"
    r, s = run_log(emu.link, out, "--reconnect-timeout", "0.6")
    assert r.returncode == 0, r.stderr  # rows were saved
    assert s["stopped"] == "port lost" and s["rows"] == 50
    assert len(s["gaps"]) == 1 and not s["gaps"][0]["back"] and s["gaps"][0]["wall_s"] >= 0.6
    log = logfile.read(out)
    assert len(log.rows) == 50 and "not back within 0.6 s" in log.gaps[0].text


def test_joining_mid_stream_drops_the_first_line_as_partial(tmp_path, emulator):
    emu = emulator("--speed", "5", "--no-reset-on-open")
    out = tmp_path / "log.csv"
    r, s = run_log(emu.link, out, "--samples", "60", "--supply", "3.3", "--device", "ADXL335")
    assert r.returncode == 0, r.stderr
    assert [(p["reason"], p["serial_line"]) for p in s["problems"]] == [(logfile.PARTIAL, 1)]
    log = logfile.read(out)
    sent = [as_tuple(x) for x in sent_rows(emu.sent())]
    got = [(round(r.t_s * 1000), r.x, r.y, r.z) for r in log.rows]
    i = sent.index(got[0])
    assert got == sent[i: i + 60]  # a contiguous run of what was sent
    assert (log.metadata["supply"], log.metadata["device"], log.metadata["adc_bits"]) == ("3.3", "ADXL335", "10")


def test_a_missing_port_is_a_clear_error(tmp_path):
    r, s = run_log(tmp_path / "nothing", tmp_path / "log.csv", "--samples", "5")
    assert r.returncode == 3
    assert f"cannot open the serial port '{tmp_path / 'nothing'}'" in r.stderr
    assert s["ok"] is False


def test_the_user_overrides_what_the_sketch_announced(tmp_path, emulator):
    emu = emulator("--speed", "10", "--boot-delay", "0.2", "--supply", "3.0")
    out = tmp_path / "log.csv"
    r, s = run_log(emu.link, out, "--samples", "10", "--supply", "3.3")
    assert r.returncode == 0
    m = logfile.read(out).metadata
    assert (m["supply"], m["sketch_supply"]) == ("3.3", "3")
    assert any("supply" in w for w in s["warnings"]) and "warning:" in r.stderr


def _wait_rows(path: Path, n: int, proc, timeout: float = 20) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"the logger ended early: {proc.returncode}")
        try:
            if len(logfile.read(path).rows) >= n:
                return
        except logfile.LogError:
            pass
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} rows in {path} after {timeout} s")


def test_emulate_log_compare_the_logged_means_are_the_simulated_ones(tmp_path, emulator):
    """The emulator streams the bench of a scenario from sample 0 (the UNO resets on
    open); `compare` runs the model for the log's metadata (device -> preset,
    supply, ADC) over the same 200 samples with the same seed: the same means."""
    emu = emulator("--speed", "10", "--boot-delay", "0.2", "--preset", "ADXL335_typical", "--supply", "3.0",
                   "--orientation", "z-up", "--seed", "1")
    out = tmp_path / "log.csv"
    r, s = run_log(emu.link, out, "--samples", "200", "--orientation", "z-up")
    assert r.returncode == 0 and s["rows"] == 200, r.stderr
    sent = [as_tuple(x)[1:] for x in sent_rows(emu.sent())[:200]]
    sent_means = {a: sum(row[i] for row in sent) / 200 for i, a in enumerate("xyz")}
    c = subprocess.run(HARNESS + ["compare", str(out), "--json", "--duration", "2", "--rate", "100", "--seed", "1"],
                       cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert c.returncode == 0, c.stderr
    res = json.loads(c.stdout)
    assert res["rows"] == 200 and res["problems"] == []
    st = res["settings"]
    assert (st["preset"], st["supply"], st["adc_bits"], st["vref"]) == ("ADXL335_typical", 3.0, 10, 5.0)
    (group,) = res["groups"]
    assert group["orientation"] == "z-up" and group["n_rows"] == 200
    for ax in group["axes"]:
        assert ax["counts_mean"] == pytest.approx(sent_means[ax["axis"]], rel=1e-12)  # the log holds what was sent
        assert ax["model_counts"] == pytest.approx(ax["counts_mean"], rel=1e-12)  # and the model says the same


def test_the_wiring_docs_numbers():
    """docs/wiring.md's table of counts at rest and its reading of the paper's counts,
    recomputed from the ratiometric model (300 mV/g at 3 V) and the ADC's transfer."""
    import math
    import re

    text = (ROOT / "docs" / "wiring.md").read_text(encoding="utf-8")
    rows = re.findall(r"\| (3\.\d) V[^|]*\| (?:AVcc|AREF =) (\d\.\d) V \| (\d+) \| (\d+) \|", text)
    assert len(rows) == 3
    for vs, vref, c0, c1 in rows:
        vs, vref = float(vs), float(vref)
        s = 0.300 * vs / 3.0
        assert int(c0) == math.floor(vs / 2 * 1024 / vref)
        assert int(c1) == math.floor((vs / 2 + s) * 1024 / vref)
    for vs, quoted in ((3.0, "X 0.344 g, Y 0.327 g,\nZ 1.615 g, a static vector of 1.683 g"),
                       (3.3, "X -0.142 g, Y -0.157 g, Z 1.013 g, a vector of 1.035 g")):
        g = [(c * 5.0 / 1023 - vs / 2) / (0.3 * vs / 3.0) for c in (328, 327, 406)]
        mag = math.sqrt(sum(v * v for v in g))
        nums = [float(v) for v in re.findall(r"-?\d+\.\d+", quoted)]
        assert nums == [round(v, 3) for v in g] + [round(mag, 3)]
        assert " ".join(quoted.split()) in " ".join(text.split())


def test_the_closing_summary_for_people(tmp_path, emulator):
    emu = emulator("--speed", "10", "--boot-delay", "0.2", "--garbage", "0.3", "--fault-seed", "2")
    out = tmp_path / "log.csv"
    r = subprocess.run(log_cmd(emu.link, out, "--samples", "60"), cwd=ROOT, env=ENV, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"60 rows saved to {out}")
    lines = out.read_text(encoding="utf-8").splitlines()
    bad = {}
    for i, text in enumerate(lines, start=1):
        if text.startswith("# bad line ("):
            bad.setdefault(text[len("# bad line ("):text.index(")")], []).append(i)
    assert sum(map(len, bad.values())) >= 5
    assert f"{sum(map(len, bad.values()))} bad line(s)" in r.stdout
    for reason, nums in bad.items():
        shown = ", ".join(map(str, nums[:10])) + (", ..." if len(nums) > 10 else "")
        assert f"  {reason}: {len(nums)} (lines {shown})" in r.stdout
    assert "recording" in r.stderr and r.stderr.count("\n") < 10  # progress and notes go to stderr, briefly


def test_an_emulator_that_runs_to_its_end_delivers_every_row(tmp_path):
    """The reproduction from the audit: `emulate --samples 200 --speed 20` runs to its
    end and closes the port; `log` records until the port has gone.  Closing a pty
    drops what the host has not read yet, so the emulator must wait for the host to
    read everything first: every row sent arrives, and `rows_delivered` says so.
    Four pairs at once: the load makes the loggers lag behind, as on a busy machine
    (before the emulator waited, most of such runs lost rows at the end)."""
    pairs = []
    for i in range(4):
        link, record, out = tmp_path / f"ttyJ{i}", tmp_path / f"sent{i}.jsonl", tmp_path / f"log{i}.csv"
        emu = subprocess.Popen(
            HARNESS + ["emulate", "--json", "--link", str(link), "--speed", "20", "--samples", "200",
                       "--boot-delay", "0.2", "--record", str(record)],
            cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        pairs.append((emu, link, record, out))
    for emu, link, record, out in pairs:
        deadline = time.monotonic() + 30
        while not link.exists():
            assert emu.poll() is None and time.monotonic() < deadline, emu.communicate()
            time.sleep(0.02)
    loggers = [subprocess.Popen(log_cmd(link, out, "--duration", "30", "--reconnect-timeout", "0", "--json"),
                                cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
               for _, link, _, out in pairs]
    for (emu, link, record, out), logger in zip(pairs, loggers):
        e_out, e_err = emu.communicate(timeout=60)
        l_out, l_err = logger.communicate(timeout=60)
        assert emu.returncode == 0 and logger.returncode == 0, (e_err, l_err)
        sent, summary = json.loads(e_out), json.loads(l_out)
        assert sent["stopped"] == "samples" and sent["rows"] == 200
        assert summary["stopped"] == "port lost"  # it ended because the emulator closed the port
        log = logfile.read(out)
        rows = [as_tuple(x) for x in sent_rows([json.loads(x) for x in record.read_text().splitlines()])]
        assert len(rows) == 200
        assert [(round(r.t_s * 1000), r.x, r.y, r.z) for r in log.rows] == rows, f"{out}: {len(log.rows)} of 200 rows"
        assert sent["rows_delivered"] == summary["rows"] == 200
        assert summary["problems"] == []


class _HangsUpAfterARead(serial.Serial):
    """pyserial on a real pty whose device (the test, holding the master) hangs up
    right after the logger's first read that returns data: the pty then drops
    what the logger has not read, and its next call fails."""

    master: Optional[int] = None

    def read(self, size: int = 1) -> bytes:
        data = super().read(size)
        if data and self.master is not None:
            os.close(self.master)
            self.master = None
        return data


def _play(tmp_path: Path, data: bytes, **settings) -> tuple[serial_log.Summary, Path]:
    """Record a device (this test) that sends `data` on a real pty once the logger has
    opened it, and hangs up right after the logger's first read."""
    master, slave = os.openpty()
    tty.setraw(slave)
    name = os.ttyname(slave)
    os.close(slave)

    class Recorder(serial_log.Recorder):
        def _open(self):
            ser = _HangsUpAfterARead(self.s.port, self.s.baud, timeout=self.s.read_timeout, exclusive=True)
            os.write(master, data)  # after the open, which flushes the port's input
            time.sleep(0.05)  # the bytes reach the pty's read queue
            ser.master = master
            return ser

    out = tmp_path / "log.csv"
    return Recorder(serial_log.Settings(port=name, out=out, reconnect_timeout=0, **settings)).run(), out


def test_what_the_logger_read_before_a_hangup_is_kept(tmp_path):
    s, out = _play(tmp_path, b"t_ms,x,y,z\r\n0,1,2,3\r\n10,4,5,6\r\n20,7,8,9\r\n30,1,2")
    assert s.stopped == "port lost" and s.rows == 3
    assert [(r.t_s, r.x, r.y, r.z) for r in logfile.read(out).rows] == [(0.0, 1, 2, 3), (0.01, 4, 5, 6), (0.02, 7, 8, 9)]
    assert [(p.reason, p.text) for p in s.problems] == [(logfile.PARTIAL, "30,1,2")]  # cut by the hang-up


def test_the_sketchs_adc_bits_are_checked_against_the_adc_fmu(tmp_path):
    """The announced adc_bits sets the valid count range when the ArduinoADC FMU has
    such a resolution (its definition is the one source); otherwise a warning, and
    the range stays."""
    from fmu_src.adc.definition import ADC

    lo, hi = ADC.var("bits").min, ADC.var("bits").max
    top = 2 ** hi - 1
    s, out = _play(tmp_path, f"# adc_bits: {hi}\r\nt_ms,x,y,z\r\n0,{top},0,0\r\n".encode())
    assert s.rows == 1 and s.problems == [] and s.warnings == []
    assert logfile.read(out).metadata["adc_bits"] == str(hi)
    s, out = _play(tmp_path, f"# adc_bits: {hi + 1}\r\nt_ms,x,y,z\r\n0,1023,0,0\r\n0,1024,0,0\r\n".encode())
    assert s.rows == 1 and [p.reason for p in s.problems] == [logfile.OUT_OF_RANGE]
    assert len(s.warnings) == 1 and f"adc_bits: '{hi + 1}'; expected {lo}..{hi}, keeping 1023" in s.warnings[0]
    m = logfile.read(out).metadata  # the log stays readable: its adc_bits is the one in effect
    assert (m["adc_bits"], m["sketch_adc_bits"]) == ("10", str(hi + 1))


@pytest.mark.parametrize("args, words", [
    (["--orientation", "upside", "--samples", "20"],
     ["--orientation 'upside': unknown; known orientations: " + ", ".join(orientations.NAMES)]),
    (["--orientation", " "], ["--orientation ' ': unknown"]),
    (["--duration", "-1"], ["--duration -1.0: expected a positive number of seconds"]),
    (["--duration", "nan"], ["--duration nan: expected a positive number of seconds"]),
    (["--samples", "0"], ["--samples 0: expected at least 1 row"]),
    (["--baud", "0"], ["--baud 0: expected a baud rate"]),
    (["--supply", "-1"], ["--supply -1.0: supply = -1.0 V: expected"]),
    (["--supply", "inf"], ["--supply inf: supply = inf V: expected"]),
    (["--reconnect-timeout", "-1"], ["--reconnect-timeout -1.0: expected seconds >= 0"]),
    (["--adc-bits", str(logfile.ADC_BITS[1] + 1)],
     [f"--adc-bits {logfile.ADC_BITS[1] + 1}: expected {logfile.ADC_BITS[0]}..{logfile.ADC_BITS[1]}"]),
    (["--adc-bits", "0"], ["--adc-bits 0: expected"]),
    (["--device", " "], ["--device is empty"]),
])
def test_bad_options_are_user_errors_before_the_port_is_opened(tmp_path, args, words):
    """Like the other verbs: exit 3, {"ok": false, "error"} with --json, a message naming
    the option; checked before anything is opened or written."""
    out = tmp_path / "log.csv"
    r, s = run_log(tmp_path / "no-port", out, *args)
    assert r.returncode == 3, r.stderr
    assert "Traceback" not in r.stderr and "cannot open the serial port" not in r.stderr
    assert s["ok"] is False and all(w in s["error"] for w in words), s
    assert all(w in r.stderr for w in words)
    assert not out.exists()


def test_a_device_that_names_no_preset_is_kept_with_a_warning(tmp_path, emulator):
    emu = emulator("--speed", "10", "--boot-delay", "0.2", "--device", "ADXL335")
    out = tmp_path / "log.csv"
    r, s = run_log(emu.link, out, "--samples", "5", "--device", "my GY-61 board")
    assert r.returncode == 0, r.stderr
    (w,) = [w for w in s["warnings"] if "names no Accelerometer preset" in w]
    assert "'my GY-61 board'" in w and "ADXL335" in w and "warning: --device" in r.stderr
    assert logfile.read(out).metadata["device"] == "my GY-61 board"  # free text: kept as given
    r, s = run_log(emu.link, out, "--samples", "5", "--device", "ADXL335")
    assert r.returncode == 0 and s["warnings"] == [], s["warnings"]


def test_the_device_names_are_the_ones_compare_maps_to_a_preset(tmp_path):
    """log_settings.device_preset reads `device` as compare does (compare.settings_for)."""
    from harness import compare

    names = log_settings.known_devices()
    assert "ADXL335" in names and "ADXL335_typical" in names
    for device in names + ["adxl335", "my board", "ADXL"]:
        p = tmp_path / "d.csv"
        with logfile.Writer(p, {"device": device}) as w:
            w.row(0.0, 1, 2, 3)
        st = compare.settings_for(logfile.read(p))
        mine = log_settings.device_preset(device)
        assert (st.preset if st.sources["preset"].startswith("log metadata") else None) == mine, device
        assert (mine is not None) == (device in names)
