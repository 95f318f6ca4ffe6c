"""`python -m harness emulate`: a virtual Arduino running firmware/adxl335_logger on a pseudo-terminal."""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from .. import emulate as em
from ..errors import OK, UserError
from ..scenario import Scenario

NAME = "emulate"
HELP = "a virtual Arduino UNO + ADXL335 on a pseudo-terminal, streaming the simulated bench in the sketch's format"
EPILOG = """\
examples:
  python -m harness emulate --link /tmp/ttyV0                     # 100 Hz, real time, until Ctrl-C
  python -m harness log --port /tmp/ttyV0 --duration 10 --out v.csv  # in another shell
  python -m harness emulate --link /tmp/ttyV0 --preset ADXL335_paper --orientation x-up --supply 3.3
  python -m harness emulate --link /tmp/ttyV0 --speed 20 --samples 2000 \\
      --garbage 0.02 --split 0.05 --hangup-at 5 --hangup-pause 1 --record sent.jsonl

Like an UNO it resets when a host opens the port: after --boot-delay it
announces '# key: value' lines and the header t_ms,x,y,z, then streams rows
(t_ms restarts at 0; the simulated sensor goes on).  Faults: --garbage P puts
a bad line (wrong field count, non-numeric, out of range, not UTF-8, empty)
before a row with probability P; --split P sends a row in two writes;
--hangup-at T makes the port vanish at simulated time T (link removed, pty
closed) and come back on a new pty after --hangup-pause seconds.
--record FILE writes every line sent as JSON (kind, text, delivered), and a
"lost" record naming the lines the pty dropped unread (the host closed the
port, or the emulator stopped on a signal).  At the end of --samples/--duration
it waits up to 2 s for the host to read everything before it closes the port.
rows_delivered counts the rows the host read, rows_lost those dropped unread."""


def _float_list(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected seconds, comma separated (e.g. 5,12.5)") from None


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--link", required=True, type=Path,
                   help="path of the symlink to the pseudo-terminal (the port to give the host)")
    g = p.add_argument_group("the simulated bench")
    g.add_argument("--preset", default="ADXL335_typical", help="Accelerometer preset (default ADXL335_typical)")
    g.add_argument("--gravity", default="Kyiv", help="gravity preset (default Kyiv)")
    g.add_argument("--orientation", default="z-up", help="named orientation (default z-up)")
    g.add_argument("--supply", type=float, default=3.0, help="accelerometer supply in V (default 3.0)")
    g.add_argument("--adc", help="ArduinoADC preset (default: the UNO's)")
    g.add_argument("--seed", type=int, default=1, help="noise seed (default 1)")
    g.add_argument("--rate", type=float, default=em.DEFAULT_RATE_HZ,
                   help=f"samples per second, the sketch's SAMPLE_RATE_HZ (default {em.DEFAULT_RATE_HZ})")
    g.add_argument("--native", action="store_true", help="use the native FMUs (build/native/)")
    s = p.add_argument_group("streaming")
    s.add_argument("--speed", type=float, default=1.0, help="run this many times faster than real time (default 1)")
    stop = s.add_mutually_exclusive_group()
    stop.add_argument("--samples", type=int, help="stop after sending N rows")
    stop.add_argument("--duration", type=float, help="stop after S simulated seconds of rows")
    s.add_argument("--baud", type=int, default=em.DEFAULT_BAUD, help=f"the pty's nominal baud rate (default {em.DEFAULT_BAUD})")
    s.add_argument("--device", help="what '# device:' announces (default: the preset name, which compare maps back)")
    s.add_argument("--boot-delay", type=float, default=1.0,
                   help="seconds from the host opening the port to the announcement (default 1)")
    s.add_argument("--no-reset-on-open", dest="reset_on_open", action="store_false",
                   help="keep streaming when a host opens the port (a board with DTR reset disabled): no announcement, "
                        "the host joins mid-line")
    s.add_argument("--record", type=Path, help="write every line sent to FILE (JSON lines)")
    f = p.add_argument_group("fault injection")
    f.add_argument("--garbage", type=float, default=0.0, metavar="P", help="probability of a garbage line before each row")
    f.add_argument("--split", type=float, default=0.0, metavar="P", help="probability that a row goes out in two writes")
    f.add_argument("--split-pause", type=float, default=0.02, metavar="S", help="seconds between the two writes (default 0.02)")
    f.add_argument("--hangup-at", type=_float_list, default=[], metavar="T[,T..]",
                   help="simulated times (s) at which the port vanishes")
    f.add_argument("--hangup-pause", type=float, default=1.0, metavar="S", help="seconds the port stays away (default 1)")
    f.add_argument("--tear", action="store_true", help="send half a row just before each hang-up")
    f.add_argument("--no-drain", dest="drain", action="store_false",
                   help="hang up at once, losing what the host has not read yet (default: wait up to 2 s until it has)")
    f.add_argument("--fault-seed", type=int, default=0, help="seed of the fault injection (default 0)")


def _check(args) -> None:
    """The numbers a user typed, before anything is computed from them (UserError naming the option)."""
    if not (math.isfinite(args.rate) and args.rate > 0):
        raise UserError(f"--rate {args.rate!r}: expected samples per second > 0")
    if not (args.speed > 0 and args.speed < 1e9):
        raise UserError(f"--speed {args.speed!r}: expected a factor > 0 (and below 1e9)")
    if args.samples is not None and args.samples < 1:
        raise UserError(f"--samples {args.samples}: expected at least 1")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise UserError(f"--duration {args.duration!r}: expected a positive number of seconds")
    if not (0 <= args.boot_delay <= 60):
        raise UserError(f"--boot-delay {args.boot_delay!r}: expected 0..60 seconds")
    if args.baud < 1:
        raise UserError(f"--baud {args.baud}: expected a baud rate > 0 (e.g. {em.DEFAULT_BAUD})")


def run(args) -> int:
    _check(args)
    samples = args.samples
    if args.duration is not None:
        samples = max(1, int(round(args.duration * args.rate)))
    if not args.link.parent.is_dir():
        raise UserError(f"--link {args.link}: the folder {args.link.parent} does not exist")
    if args.link.exists() and not args.link.is_symlink():
        raise UserError(f"--link {args.link} exists and is not a symlink; refusing to replace it")
    faults = em.Faults(garbage=args.garbage, split=args.split, split_pause=args.split_pause,
                       hangup_at=args.hangup_at, hangup_pause=args.hangup_pause, tear=args.tear, drain=args.drain,
                       seed=args.fault_seed)
    faults.check()
    scen = Scenario(accelerometer=args.preset, gravity=args.gravity, orientation=args.orientation,
                    supply=args.supply, adc=args.adc, rate=args.rate, seed=args.seed, native=args.native,
                    duration=max(1.0 / args.rate, 1.0))
    scen.check()
    stream = em.BenchStream(scen)
    announce = {"device": args.device or args.preset, "adc_bits": stream.adc_bits, "vref": f"{stream.vref:g}",
                "supply": f"{args.supply:g}", "rate_hz": f"{args.rate:g}", "firmware": em.FIRMWARE}
    line_bytes = len("1234567,512,512,512\r\n")
    if args.rate * line_bytes > args.baud / 10:
        print(f"warning: {args.rate:g} rows/s of ~{line_bytes} bytes exceed what {args.baud} baud carries "
              f"({args.baud // 10} bytes/s); the real sketch would fall behind", file=sys.stderr)

    def ready(e: em.Emulator) -> None:
        print(f"virtual Arduino on {e.port.name}, linked at {e.port.link} ({args.rate:g} Hz, "
              f"speed x{args.speed:g}); Ctrl-C stops", file=sys.stderr, flush=True)

    emu = em.Emulator(stream, args.link, speed=args.speed, faults=faults, record=args.record, samples=samples,
                      reset_on_open=args.reset_on_open, boot_delay=args.boot_delay, baud=args.baud,
                      announce=announce, on_ready=ready)
    try:
        summary = emu.run()
    finally:
        stream.close()
    summary = {"ok": True, **summary, "preset": args.preset, "orientation": args.orientation,
               "supply": args.supply, "seed": args.seed, "rate": args.rate}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"sent {summary['rows']} rows ({summary['rows_delivered']} delivered, {summary['rows_lost']} lost unread), "
              f"{summary['garbage']} garbage, "
              f"{summary['split']} split, {summary['hangups']} hang-up(s), {summary['simulated_s']:.2f} simulated s",
              file=sys.stderr)
    return OK
