#!/usr/bin/env python3
"""Monte Carlo on 2 Dask workers against 1, side by side in one run; the 1000-device campaign (a benchmark, not a test).

    PYTHONPATH=. .venv/bin/python tools/bench_montecarlo.py [--n 64] [--duration 20] [--rounds 2] [--pythonfmu]
    PYTHONPATH=. .venv/bin/python tools/bench_montecarlo.py --campaign [--n 1000] [--duration 300] [--check-plain 8]

--campaign: one campaign of N instances (default 1000 x 300 s at 100 Hz) on a
LocalCluster of 2 workers on the fastest path (the native FMUs and the chain's
compiled loop, what `harness montecarlo` does by default), timed; then, on the
same cluster, the first --check-plain instances again on today's reference path
(the pythonfmu FMUs stepped by the plain engine, as before the compiled path
existed) and their instances.csv rows compared with the campaign's, byte for byte
(an instance depends only on the seed and its index, not on N).

For each round and each worker count (1, then 2, alternating, so that a
change in the machine's load hits both alike) it starts a LocalCluster of
that many single-threaded worker processes, warms every worker (imports,
FMU extraction) with a short campaign, then times the same campaign: N
instances of the same preset and seed.  The cluster start is reported
apart; the speed-up is the median over the rounds of each round's 1-worker
time over its 2-worker time (the pair runs back to back, under about the
same load).  It also checks that both worker counts gave identical instances
and results.  The figure depends on what else the machine is doing: run
it on an idle machine for the number in the README.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from harness import montecarlo as mc  # noqa: E402  (after sys.path has this checkout)
from harness.scenario import Scenario, default_adc  # noqa: E402


def setup_for(preset: str, duration: float, rate: float, native: bool, fastest: bool = True,
              engine: str = "auto") -> mc.Setup:
    s = Scenario(accelerometer=preset, duration=duration, rate=rate, native=native)
    s.check()
    a = s.arguments()
    return mc.Setup(preset, a["accelerometer"], a["gravity"], a["adc"], duration, rate, native,
                    {"gravity": s.gravity, "orientation": s.orientation, "adc": default_adc()}, fastest=fastest, engine=engine)


def csv_lines(cam: mc.Campaign) -> list[str]:
    """instances.csv of a campaign, as written by `harness montecarlo`, line by line."""
    with tempfile.TemporaryDirectory(prefix="adxl_mc_") as tmp:
        return mc.write_csv(cam, Path(tmp) / "instances.csv").read_text(encoding="utf-8").splitlines()


def campaign_target(a) -> dict:
    """The 1000-device campaign on 2 workers, timed, and its first rows against the reference path."""
    fast = setup_for(a.preset, a.duration, a.rate, False)
    plain = setup_for(a.preset, a.duration, a.rate, False, fastest=False, engine="plain")
    t0 = time.perf_counter()
    with mc.client(2) as c:
        started = time.perf_counter() - t0
        mc.campaign(setup_for(a.preset, 0.1, a.rate, False), 4, a.seed + 1, progress=False, c=c)  # warm the workers
        cam = mc.campaign(fast, a.n, a.seed, progress=not a.json, c=c)
        ref = mc.campaign(plain, a.check_plain, a.seed, progress=not a.json, c=c) if a.check_plain else None
    lines = csv_lines(cam)
    same = None if ref is None else csv_lines(ref) == lines[: a.check_plain + 1]
    return {"n": a.n, "duration_s": a.duration, "rate_hz": a.rate, "workers": 2, "cluster_start_s": started,
            "elapsed_s": cam.elapsed_s, "native": cam.setup["native"], "per_instance_ms": 1000.0 * cam.elapsed_s / (a.n + 1),
            "checked_rows": a.check_plain, "reference_elapsed_s": None if ref is None else ref.elapsed_s,
            "reference_per_instance_ms": None if ref is None else 1000.0 * ref.elapsed_s / (a.check_plain + 1),
            "same_csv_rows_as_reference": same, "cpus": os.cpu_count(), "loadavg_1_5_15": list(os.getloadavg())}


def one(workers: int, setup: mc.Setup, warm: mc.Setup, n: int, seed: int) -> dict:
    t0 = time.perf_counter()
    with mc.client(workers) as c:
        started = time.perf_counter() - t0
        mc.campaign(warm, 2 * workers, seed + 1, progress=False, c=c)  # every worker imports and extracts the FMUs
        cam = mc.campaign(setup, n, seed, progress=False, c=c)
    return {"workers": workers, "cluster_start_s": started, "elapsed_s": cam.elapsed_s,
            "per_instance_ms": 1000.0 * cam.elapsed_s / (n + 1), "results": [r["counts"] for r in cam.instances],
            "g": [r["g"] for r in cam.instances]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--preset", default="ADXL335_typical")
    p.add_argument("--n", type=int, default=64, help="instances per campaign (default 64)")
    p.add_argument("--duration", type=float, default=20.0, help="simulated seconds per instance (default 20)")
    p.add_argument("--rate", type=float, default=100.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--rounds", type=int, default=2, help="1-worker/2-worker pairs (default 2)")
    p.add_argument("--native", action="store_true", help="the native FMUs (build/native/; the default when built)")
    p.add_argument("--pythonfmu", action="store_true", help="the pythonfmu FMUs even when the native ones are built")
    p.add_argument("--campaign", action="store_true", help="the 1000-device campaign on 2 workers (see above)")
    p.add_argument("--check-plain", type=int, default=8, metavar="K",
                   help="--campaign: instances re-run on the reference path and compared (default 8; 0: none)")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    a = p.parse_args(argv)
    if a.campaign:
        if "--n" not in (argv or sys.argv):
            a.n = 1000
        if "--duration" not in (argv or sys.argv):
            a.duration = 300.0
        r = campaign_target(a)
        if a.json:
            print(json.dumps(r))
        else:
            print(f"{r['n']} instances x {r['duration_s']:g} s at {r['rate_hz']:g} Hz on 2 workers "
                  f"({'native FMUs' if r['native'] else 'pythonfmu FMUs'}): {r['elapsed_s']:.1f} s "
                  f"({r['per_instance_ms']:.1f} ms an instance; cluster start {r['cluster_start_s']:.1f} s)")
            if r["checked_rows"]:
                print(f"reference path (pythonfmu, plain engine), first {r['checked_rows']} instances: "
                      f"{r['reference_elapsed_s']:.1f} s ({r['reference_per_instance_ms']:.0f} ms an instance); "
                      f"their instances.csv rows identical: {'yes' if r['same_csv_rows_as_reference'] else 'NO'}")
            load = r["loadavg_1_5_15"]
            print(f"{r['cpus']} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
        return 0 if r["same_csv_rows_as_reference"] is not False else 1
    setup = setup_for(a.preset, a.duration, a.rate, a.native, fastest=not a.pythonfmu)
    warm = setup_for(a.preset, 0.1, a.rate, a.native, fastest=not a.pythonfmu)
    runs = []
    for r in range(a.rounds):
        for k in (1, 2):
            res = one(k, setup, warm, a.n, a.seed)
            runs.append(res)
            if not a.json:
                print(f"round {r + 1}, {k} worker(s): {res['elapsed_s']:.2f} s for {a.n} instances "
                      f"({res['per_instance_ms']:.1f} ms each; cluster start {res['cluster_start_s']:.2f} s)", flush=True)
    t1 = statistics.median(x["elapsed_s"] for x in runs if x["workers"] == 1)
    t2 = statistics.median(x["elapsed_s"] for x in runs if x["workers"] == 2)
    # each round's pair ran back to back, under about the same load: its ratio is the fair figure
    ratios = [runs[2 * r]["elapsed_s"] / runs[2 * r + 1]["elapsed_s"] for r in range(a.rounds)]
    speedup = statistics.median(ratios)
    same = all(x["results"] == runs[0]["results"] and x["g"] == runs[0]["g"] for x in runs)
    load = os.getloadavg()
    summary = {"n": a.n, "duration_s": a.duration, "rate_hz": a.rate, "native": mc.runs_native(setup), "rounds": a.rounds,
               "cpus": os.cpu_count(), "loadavg_1_5_15": list(load), "median_1_worker_s": t1, "median_2_workers_s": t2,
               "speedup": speedup, "round_speedups": ratios, "identical_results": same,
               "runs": [{k: v for k, v in x.items() if k not in ("results", "g")} for x in runs]}
    if a.json:
        print(json.dumps(summary))
    else:
        print(f"median: 1 worker {t1:.2f} s, 2 workers {t2:.2f} s; speed-up (median of the rounds' "
              f"{', '.join(f'{r:.2f}' for r in ratios)}) {speedup:.2f}x "
              f"({os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}); "
              f"results identical across worker counts: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
