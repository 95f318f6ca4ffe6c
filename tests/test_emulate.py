"""The virtual Arduino (harness/emulate.py): the sketch's exact format on a real
pseudo-terminal, read here with plain os.read (no pyserial), the simulated
bench sample for sample, reset on open, hang-ups, and the injected faults."""
from __future__ import annotations

import errno
import json
import math
import os
import random
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from harness import chain, emulate as em, logfile
from harness.logfile import Problem
from harness.scenario import Scenario

ROOT = Path(__file__).resolve().parent.parent
SKETCH = ROOT / "firmware" / "adxl335_logger" / "adxl335_logger.ino"
HARNESS = [sys.executable, "-m", "harness"]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


# -- the emulator and the sketch say the same thing -------------------------------------
def _sketch() -> str:
    return SKETCH.read_text(encoding="utf-8")


def _const(name: str) -> str:
    m = re.search(rf"\b{name}(?:\[\])?\s*=\s*([^;]+);", _sketch())
    assert m, f"{name} not found in {SKETCH.name}"
    return m.group(1).strip().strip('"').rstrip("UL")


def test_the_emulator_announces_what_the_sketch_announces():
    keys = re.findall(r'Serial\.print\(F\("# (\w+): "\)\)', _sketch())
    assert tuple(keys) == em.SKETCH_KEYS
    assert re.search(rf'Serial\.println\(F\("{em.SKETCH_HEADER}"\)\)', _sketch())
    assert _const("FIRMWARE") == em.FIRMWARE
    assert int(_const("SAMPLE_RATE_HZ")) == em.DEFAULT_RATE_HZ
    assert int(_const("BAUD")) == em.DEFAULT_BAUD
    assert int(_const("ADC_BITS")) == 10
    # rows: t_ms, x, y, z separated by commas, ended by println ("\r\n")
    assert re.search(r"Serial\.print\(t_ms\);\s*Serial\.print\(','\);\s*Serial\.print\(x\);\s*Serial\.print\(','\);"
                     r"\s*Serial\.print\(y\);\s*Serial\.print\(','\);\s*Serial\.println\(z\);", _sketch())
    assert em.EOL == b"\r\n"
    assert logfile.parse_header(em.SKETCH_HEADER) == ["t_ms", "x", "y", "z"]


# -- the stream is the bench's -------------------------------------------------------
@pytest.mark.parametrize("scen, chunk", [
    (Scenario(duration=2.5, rate=100.0), 64),
    (Scenario(accelerometer="ADXL335_paper", orientation="x-down", supply=3.3, seed=5, duration=1.0, rate=250.0), 1000),
])
def test_bench_stream_is_bench_simulate_sample_for_sample(scen, chunk):
    stream = em.BenchStream(scen, chunk=chunk)
    try:
        got = np.array([stream.next() for _ in range(scen.steps)])
    finally:
        stream.close()
    ref = chain.simulate(**scen.arguments())
    assert np.array_equal(got, np.stack([ref[f"{a}_counts"] for a in "xyz"], axis=1))
    assert got[:, 2].std() > 0  # the noise goes on across the chunks, it is not one chunk repeated


# -- over a real pty ---------------------------------------------------------------
class Emu:
    def __init__(self, tmp: Path, *args: str) -> None:
        self.link = tmp / "ttyE"
        self.record = tmp / "sent.jsonl"
        self.proc = subprocess.Popen(HARNESS + ["emulate", "--link", str(self.link), "--record", str(self.record),
                                                "--json", *args],
                                     cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 20
        while not self.link.exists():
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"no link: {self.proc.communicate()}")
            time.sleep(0.02)

    def stop(self) -> dict:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        out, err = self.proc.communicate(timeout=15)
        assert self.proc.returncode == 0, err
        return json.loads(out)

    def sent(self) -> list[dict]:
        return [json.loads(x) for x in self.record.read_text().splitlines()]


@pytest.fixture
def emu(tmp_path):
    made = []

    def start(*args):
        e = Emu(tmp_path, *args)
        made.append(e)
        return e

    yield start
    for e in made:
        if e.proc.poll() is None:
            e.stop()


def open_port(path: Path) -> int:
    return os.open(path, os.O_RDWR | os.O_NOCTTY)


def read_lines(fd: int, n: int, timeout: float = 15, rest: list | None = None) -> list[bytes]:
    """n whole lines (each with its line end) from fd; what came after them goes to `rest`."""
    buf = b""
    deadline = time.monotonic() + timeout
    while buf.count(b"\n") < n:
        left = deadline - time.monotonic()
        assert left > 0, f"only {len(buf.splitlines())} of {n} lines: {buf[-200:]!r}"
        r, _, _ = select.select([fd], [], [], left)
        if r:
            buf += os.read(fd, 4096)
    lines = buf.split(b"\n")
    if rest is not None:
        rest.append(b"\n".join(lines[n:]))
    return [x + b"\n" for x in lines[:n]]


def test_the_exact_bytes_of_the_sketch(tmp_path, emu):
    e = emu("--rate", "300", "--speed", "5", "--boot-delay", "0.1", "--supply", "3.3", "--seed", "3",
            "--orientation", "y-up")
    fd = open_port(e.link)
    try:
        lines = read_lines(fd, 7 + 40)
    finally:
        os.close(fd)
    summary = e.stop()
    assert all(x.endswith(b"\r\n") for x in lines)
    text = [x[:-2].decode() for x in lines]
    assert text[:7] == ["# device: ADXL335_typical", "# adc_bits: 10", "# vref: 5", "# supply: 3.3",
                        "# rate_hz: 300", f"# firmware: {em.FIRMWARE}", "t_ms,x,y,z"]
    rows = [tuple(int(v) for v in t.split(",")) for t in text[7:]]
    # millis() at sample k of a 300 Hz schedule: floor(k * 1000 / 300)
    assert [r[0] for r in rows] == [math.floor(k * 1000 / 300) for k in range(40)]
    ref = chain.simulate(**Scenario(orientation="y-up", supply=3.3, seed=3, rate=300.0, duration=40 / 300).arguments())
    assert [r[1:] for r in rows] == list(zip(*(ref[f"{a}_counts"].tolist() for a in "xyz")))
    # the record says what was sent, line for line
    sent = e.sent()
    assert [s["text"] for s in sent[:47]] == text
    assert [s["kind"] for s in sent[:8]] == ["meta"] * 6 + ["header", "row"]
    assert summary["rows"] >= 40 and summary["boots"] == 1
    assert summary["ok"] is True  # like every verb's --json


def test_reset_on_open_and_the_sensor_goes_on(tmp_path, emu):
    e = emu("--speed", "10", "--boot-delay", "0.1")
    time.sleep(0.3)  # nobody has the port open: nothing is sent, the simulation waits
    assert not e.record.exists() or e.record.read_text() == ""
    fd = open_port(e.link)
    first = read_lines(fd, 7 + 30)
    os.close(fd)
    time.sleep(0.2)
    fd = open_port(e.link)
    second = read_lines(fd, 7 + 10)
    os.close(fd)
    e.stop()
    assert first[:7] == second[:7] and second[6] == b"t_ms,x,y,z\r\n"
    assert second[7].startswith(b"0,")  # millis() starts again after the reset
    rows = [s for s in e.sent() if s["kind"] == "row"]
    delivered = [s for s in rows if s["delivered"]]
    sessions = [s["session"] for s in delivered]
    assert sessions[0] == 1 and 2 in sessions
    # the simulated sensor does not restart: sample numbers go on across the reset
    # (a row still in the pty when the host closes it is lost, as on a real UNO,
    # and recorded as not delivered; the next session goes on after it)
    assert [s["sample"] for s in rows] == list(range(len(rows)))
    samples = [s["sample"] for s in delivered]
    assert samples == sorted(set(samples)) and samples[0] == 0
    last_first = max(s["sample"] for s in delivered if s["session"] == 1)
    assert min(s["sample"] for s in delivered if s["session"] == 2) > last_first


def test_a_hangup_removes_the_port_and_brings_it_back(tmp_path, emu):
    e = emu("--speed", "10", "--boot-delay", "0.1", "--hangup-at", "0.5", "--hangup-pause", "1.0", "--tear")
    fd = open_port(e.link)
    rest: list = []
    lines = read_lines(fd, 7 + 50, rest=rest)
    # then the half row, then the pty goes away: reads fail (EIO) or end
    buf = rest[0]
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        r, _, _ = select.select([fd], [], [], 1)
        try:
            chunk = os.read(fd, 4096) if r else b"?"
        except OSError as err:
            assert err.errno == errno.EIO
            break
        if not chunk:
            break
        buf += chunk
    os.close(fd)
    assert not buf.endswith(b"\n") and b"\n" not in buf  # only the torn half row came
    assert not e.link.exists()  # the port has vanished
    deadline = time.monotonic() + 10
    while not e.link.exists():
        assert time.monotonic() < deadline, "the port did not come back"
        time.sleep(0.02)
    fd = open_port(e.link)
    again = read_lines(fd, 8)
    os.close(fd)
    summary = e.stop()
    assert again[0] == lines[0] and again[7].startswith(b"0,")
    torn = [s for s in e.sent() if s["kind"] == "torn"]
    assert len(torn) == 1 and torn[0]["text"].encode() == buf
    assert summary["hangups"] == 1 and summary["torn"] == 1


def test_what_the_host_never_read_is_recorded_lost(tmp_path, emu):
    """A host that stops reading and then closes the port: the pty drops what it had
    not read.  The record names those lines as lost and rows_delivered counts exactly
    the rows the host received whole (real time, so the unread part stays well
    inside the pty's 4 KiB read queue, where it can be counted)."""
    e = emu("--boot-delay", "0.1")
    fd = open_port(e.link)
    rest: list = []
    got = b"".join(read_lines(fd, 7 + 20, rest=rest))
    got += rest[0]
    time.sleep(0.5)  # the host stops reading; about 50 more rows go into the pty
    os.close(fd)
    time.sleep(0.2)
    summary = e.stop()
    received_rows = [x.decode() for x in got.split(b"\r\n")[7:-1]]  # whole lines only, after the announcement
    records = e.sent()
    arrived_rows = [r["text"] for r in em.arrived(records) if r["kind"] == "row"]
    assert arrived_rows == received_rows, (len(arrived_rows), len(received_rows))
    (lost,) = [r for r in records if r["kind"] == "lost"]
    lost_rows = [r for r in records if r.get("n") in set(lost["lines"]) and r["kind"] == "row"]
    assert len(lost_rows) >= 30 and lost["unread_bytes"] > 0
    assert summary["rows_delivered"] == len(received_rows)
    assert summary["rows_lost"] == len(lost_rows)
    assert summary["rows"] == summary["rows_delivered"] + summary["rows_lost"] + sum(
        1 for r in records if r["kind"] == "row" and not r["delivered"])


# -- faults are what they say ------------------------------------------------------
def test_garbage_lines_are_bad_by_construction():
    rng = random.Random(11)
    kinds = set()
    for _ in range(3000):
        row = (rng.randrange(10**7), rng.randrange(1024), rng.randrange(1024), rng.randrange(1024))
        kind, data = em.garbage_line(rng, row, 1023)
        kinds.add(kind)
        assert b"\n" not in data and b"\r" not in data
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            assert kind == "bytes"
            continue
        assert kind != "bytes"
        assert not text.lstrip().startswith("#") and logfile.parse_header(text) is None
        assert isinstance(logfile.parse_row(text, 1, ["t_ms", "x", "y", "z"], 1023), Problem), (kind, text)
    assert kinds == set(em.GARBAGE_KINDS)


@pytest.mark.parametrize("args, message", [
    (["--garbage", "1.5"], "--garbage = 1.5: expected a probability 0..1"),
    (["--speed", "0"], "--speed 0.0: expected a factor > 0"),
    (["--speed", "nan"], "--speed nan: expected a factor > 0"),
    (["--samples", "5", "--rate", "0"], "--rate 0.0: expected samples per second > 0"),
    (["--rate", "nan"], "--rate nan: expected samples per second > 0"),
    (["--duration", "2", "--rate", "-100"], "--rate -100.0: expected samples per second > 0"),
    (["--rate", "2e6"], "rate = 2000000.0 Hz: expected"),
    (["--duration", "inf"], "--duration inf: expected a positive number of seconds"),
    (["--duration", "nan"], "--duration nan: expected a positive number of seconds"),
    (["--samples", "0"], "--samples 0: expected at least 1"),
    (["--baud", "0"], "--baud 0: expected a baud rate > 0"),
    (["--hangup-at", "-1"], "--hangup-at -1.0: expected a positive simulated time"),
    (["--preset", "ADXL999"], "ADXL999"),
    (["--orientation", "sideways"], "sideways"),
    (["--supply", "9"], "supply = 9.0 V"),
])
def test_bad_options_are_clear_errors(tmp_path, args, message):
    r = subprocess.run(HARNESS + ["emulate", "--json", "--link", str(tmp_path / "t"), *args], cwd=ROOT, env=ENV,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 3, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    out = json.loads(r.stdout)
    assert out["ok"] is False and message in out["error"]
    assert not (tmp_path / "t").exists()


def test_the_link_must_not_replace_a_file(tmp_path):
    f = tmp_path / "precious"
    f.write_text("keep me")
    r = subprocess.run(HARNESS + ["emulate", "--link", str(f)], cwd=ROOT, env=ENV, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 3 and "not a symlink" in r.stderr
    assert f.read_text() == "keep me"


# -- the sketch itself, built for this PC against a minimal Arduino API ------------------
ARDUINO_H = r"""
#pragma once
#include <cstdint>
#include <cstdio>
typedef uint8_t byte;
struct __FlashStringHelper;
#define F(s) (reinterpret_cast<const __FlashStringHelper *>(s))
enum { A0 = 14, A1, A2, EXTERNAL = 0, DEFAULT = 1 };
unsigned long micros();
unsigned long millis();
int analogRead(uint8_t pin);
void analogReference(uint8_t mode);
struct SerialPort {
  void begin(unsigned long) {}
  void print(const __FlashStringHelper *s) { fputs(reinterpret_cast<const char *>(s), stdout); }
  void print(const char *s) { fputs(s, stdout); }
  void print(char c) { fputc(c, stdout); }
  void print(int v) { printf("%d", v); }
  void print(unsigned int v) { printf("%u", v); }
  void print(unsigned long v) { printf("%lu", v); }
  template <class T> void println(T v) { print(v); fputs("\r\n", stdout); }
};
extern SerialPort Serial;
"""

MAIN_CPP = r"""
#include "Arduino.h"
#include <cstdlib>
SerialPort Serial;
static unsigned long now_us = 0;  // a fake clock: every call costs a little time, a conversion 112 us
unsigned long micros() { return now_us += 4; }
unsigned long millis() { return now_us / 1000; }
int analogRead(uint8_t pin) { now_us += 112; return 300 + 40 * (pin - A0) + (int)(now_us / 1000 % 7); }
void analogReference(uint8_t) {}
void setup();
void loop();
int main(int argc, char **argv) {
  unsigned long end_us = strtoul(argv[1], 0, 10);
  setup();
  while (now_us < end_us) loop();
  return 0;
}
"""


def test_the_sketch_builds_and_prints_what_the_logger_reads(tmp_path):
    import shutil

    cxx = shutil.which("g++")
    if cxx is None:
        pytest.skip("no C++ compiler")
    (tmp_path / "Arduino.h").write_text(ARDUINO_H)
    (tmp_path / "main.cpp").write_text(MAIN_CPP)
    exe = tmp_path / "sketch"
    subprocess.run([cxx, "-std=c++11", "-Wall", "-Werror", "-I", str(tmp_path), "-include", "Arduino.h",
                    "-x", "c++", str(SKETCH), "-x", "c++", str(tmp_path / "main.cpp"), "-o", str(exe)],
                   check=True, capture_output=True, timeout=120)
    out = subprocess.run([str(exe), "1005000"], capture_output=True, timeout=30, check=True).stdout
    assert out.endswith(b"\r\n") and out.count(b"\n") == out.count(b"\r\n")
    lines = out.decode().split("\r\n")[:-1]
    # the announcement, key for key what the emulator sends (the values are the sketch's defaults)
    meta = [logfile.parse_metadata(x) for x in lines[: len(em.SKETCH_KEYS)]]
    assert [k for k, _ in meta] == list(em.SKETCH_KEYS)
    assert dict(meta) == {"device": "ADXL335", "adc_bits": "10", "vref": "5.0", "supply": "3.3",
                          "rate_hz": str(em.DEFAULT_RATE_HZ), "firmware": em.FIRMWARE}
    header = lines[len(em.SKETCH_KEYS)]
    assert header == em.SKETCH_HEADER
    rows = [logfile.parse_row(x, i, logfile.parse_header(header), 1023) for i, x in enumerate(lines[7:])]
    assert all(isinstance(r, logfile.Row) for r in rows)
    assert len(rows) == 101  # 1.005 s at 100 Hz: samples at 0, 10, ..., 1000 ms
    steps = [round((b.t_s - a.t_s) * 1000) for a, b in zip(rows, rows[1:])]
    assert set(steps) <= {9, 10, 11} and sum(steps) in range(995, 1006)
    assert all(300 <= r.x < 307 and 340 <= r.y < 347 and 380 <= r.z < 387 for r in rows)
