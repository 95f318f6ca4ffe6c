"""The virtual UNO's speed: simulated seconds per wall second, measured side by side.

    .venv/bin/python tools/bench_virtual_uno.py [--seconds 10] [--rounds 3]

Runs the logger firmware on build/firmware/virtual_uno for --seconds of MCU time, as fast
as it goes, with a host reading the pty, in interleaved rounds of: the FMUs on A0..A2 at
the default sensor step (1e-4 s), the FMUs at 1e-3 s, and known voltages (`sweep`, no
FMUs: simavr alone).  Prints the median speed of each (the board's own `speed`: simulated
s over the wall time of its run loop), the simulated s per CPU s of the board process (what a
free core would give, whatever else the machine runs) and the load.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from harness import virtual_uno as vu  # noqa: E402
from harness.scenario import Scenario  # noqa: E402


def _drain(link: Path, stop: threading.Event) -> None:
    while not link.is_symlink() and not stop.is_set():
        time.sleep(0.005)
    fd = os.open(link, os.O_RDWR | os.O_NOCTTY)
    try:
        while True:
            try:
                if not os.read(fd, 65536):
                    break
            except OSError:
                break
    finally:
        os.close(fd)


def run(cfg: vu.Config, tmp: Path) -> dict:
    path = cfg.write(tmp / "bench.cfg")
    stop = threading.Event()
    reader = threading.Thread(target=_drain, args=(cfg.link, stop), daemon=True)
    proc = subprocess.Popen([str(vu.BOARD), str(path)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    reader.start()
    out, _ = proc.communicate(timeout=600)
    stop.set()
    reader.join(5)
    return json.loads(out.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run (default 10)")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_vu_") as tmp:
        tmp = Path(tmp)
        args = Scenario(supply=3.3).arguments()
        lines = vu.bench_lines(args["accelerometer"], args["gravity"], unzip_root=tmp / "fmus")
        cases = {
            "FMUs on A0..A2, sensor step 1e-4 s": vu.Config(link=tmp / "tty", duration=a.seconds, lines=lines),
            "FMUs on A0..A2, sensor step 1e-3 s": vu.Config(link=tmp / "tty", duration=a.seconds, lines=lines,
                                                             sensor_step=1e-3),
            "known voltages (sweep), no FMUs": vu.Config(link=tmp / "tty", duration=a.seconds,
                                                          lines=["sweep 0.0 0.0017 5.2"]),
        }
        speeds: dict[str, list[float]] = {k: [] for k in cases}
        per_cpu: dict[str, list[float]] = {k: [] for k in cases}
        for _ in range(a.rounds):
            for name, cfg in cases.items():
                r = run(cfg, tmp)
                speeds[name].append(r["speed"])
                per_cpu[name].append(r["simulated_s"] / r["cpu_s"])
    load = os.getloadavg()[0]
    print(f"virtual UNO, logger firmware at 100 Hz, {a.seconds:g} simulated s a run, {a.rounds} rounds, load {load:.2f}:")
    for name, s in speeds.items():
        print(f"  {name}: {statistics.median(s):.2f} simulated s per wall s (rounds: {', '.join(f'{x:.2f}' for x in s)}); "
              f"{statistics.median(per_cpu[name]):.2f} per CPU s of the board")
    return 0


if __name__ == "__main__":
    sys.exit(main())
