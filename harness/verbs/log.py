"""`python -m harness log`: record an Arduino running firmware/adxl335_logger over pyserial."""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from ..errors import FAILED, OK, UserError
from ..serial_log import Recorder, Settings

NAME = "log"
HELP = "record an Arduino's ADXL335 stream (firmware/adxl335_logger) from a serial port into a log file"
EPILOG = """\
examples:
  python -m harness log --port /dev/ttyACM0 --duration 300 --supply 3.3 --orientation z-up --out kyiv.csv
  python -m harness emulate --link /tmp/ttyV0 &        # a virtual Arduino to try it on
  python -m harness log --port /tmp/ttyV0 --samples 1000 --out try.csv --json

The log keeps every good row (flushed at once), marks port losses with '# gap:'
comments and keeps each malformed line as a '# bad line' comment; the summary
gives their line numbers in the file.  --supply is the voltage at the ADXL335's
own supply pin (the regulator's output on 3.3 V modules), see docs/wiring.md.
Without --duration or --samples it records until Ctrl-C.
Exit status: 0 when at least one valid row was saved, 1 when none, 3 bad input."""


def _positive(kind):
    def conv(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {kind.__name__}") from None
        if not v > 0:
            raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
        return v
    return conv


def _non_negative(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return v


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyACM0, COM3, or an emulator's --link")
    p.add_argument("--baud", type=_positive(int), default=115200, help="baud rate (the sketch's BAUD; default 115200)")
    stop = p.add_mutually_exclusive_group()
    stop.add_argument("--duration", type=_positive(float), metavar="S", help="record for S seconds (wall clock)")
    stop.add_argument("--samples", type=_positive(int), metavar="N", help="record N valid rows")
    p.add_argument("--out", required=True, type=Path, help="the log file to write (overwritten)")
    p.add_argument("--supply", type=_positive(float), metavar="V",
                   help="volts at the ADXL335 supply pin, as measured (overrides the sketch's SUPPLY_V)")
    p.add_argument("--orientation", help="the board's orientation, e.g. z-up (see MODEL.md)")
    p.add_argument("--device", help="the device or preset, e.g. ADXL335 (overrides the sketch's DEVICE)")
    p.add_argument("--reconnect-timeout", type=_non_negative, default=10.0, metavar="S",
                   help="keep reopening a vanished port for S seconds (default 10; 0: stop at once)")
    p.add_argument("--adc-bits", type=int, default=10, choices=range(1, 33), metavar="N",
                   help="ADC resolution until the sketch announces its own (default 10)")


class _Progress:
    """One status line on stderr: rewritten in place on a terminal, a line every 10 s otherwise."""

    def __init__(self, target: str) -> None:
        self.tty = sys.stderr.isatty()
        self.target = target
        self.last_line = 0.0

    def __call__(self, rec: Recorder) -> None:
        s = rec.summary
        elapsed = time.monotonic() - rec.t0
        rate = s.rows / elapsed if elapsed > 0 else 0.0
        text = f"{s.rows}{self.target} rows, {len(s.problems)} bad, {len(s.gaps)} gap(s), {rate:.1f} rows/s, {elapsed:.1f} s"
        if self.tty:
            print("\r" + text + "   ", end="", file=sys.stderr, flush=True)
        elif elapsed - self.last_line >= 10:
            self.last_line = elapsed
            print(text, file=sys.stderr, flush=True)

    def end(self) -> None:
        if self.tty:
            print(file=sys.stderr)


def run(args) -> int:
    if args.orientation is not None and not args.orientation.strip():
        raise UserError("--orientation is empty; give a name such as z-up")
    user = {}
    if args.device:
        user["device"] = args.device
    if args.supply is not None:
        user["supply"] = f"{args.supply:g}"
    if args.orientation:
        user["orientation"] = args.orientation.strip()
    settings = Settings(
        port=args.port, out=args.out, baud=args.baud, duration=args.duration, samples=args.samples,
        reconnect_timeout=args.reconnect_timeout, user_metadata=user, adc_bits=args.adc_bits,
    )
    target = f"/{args.samples}" if args.samples else ""
    progress = _Progress(target)
    print(f"recording {args.port} at {args.baud} baud into {args.out} (Ctrl-C stops)", file=sys.stderr)
    summary = Recorder(settings, progress).run()
    progress.end()
    if args.json:
        print(json.dumps(summary.to_dict()))
    else:
        print(summary.text())
    if summary.rows == 0:
        print(f"error: no valid row saved from {args.port}", file=sys.stderr)
        return FAILED
    return OK
