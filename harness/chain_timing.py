"""The chain's step cost beside the same three native FMUs stepped by hand (the `bench` verb's chain table).

"By hand" is what a careful fmpy user writes for the Kyiv bench: fmpy's low-level
functions (FMU2Slave.fmi2DoStep, fmi2GetReal, fmi2SetReal, fmi2GetInteger, each
checking its status) on prebuilt ctypes arrays, the three FMUs stepped, the
connections passed, every output copied into a row of a numpy array.  The chain is
`harness.chain.Chain.tables` on each of its engines (harness.stepping).  Each runs
on instances of its own, all interleaved in rounds (the order alternates) so that a
noisy, shared machine slows them alike; each figure is the median over the rounds
of the mean time per step in a round.
"""
from __future__ import annotations

import ctypes
import statistics
import time

import numpy as np

from . import chain as chain_mod
from . import stepping

PRESETS = ("ADXL335_typical", "Kyiv", "ArduinoUNO")
MODELS = tuple(chain_mod.COMPONENTS.values())  # the native FMUs it needs
RATE = 1000.0  # Hz: the long runs' rate
CHAIN_VS_HAND_MAX = 2.0  # target: the chain within 2x the hand-written loop, per step


class HandLoop:
    """The Kyiv bench stepped by hand through fmpy's low-level functions (instances of a Chain of its own)."""

    def __init__(self, ch: chain_mod.Chain):
        self.chain = ch
        g, a, d = (ch.nodes[k] for k in ("gravity", "accelerometer", "adc"))
        vr = ctypes.c_uint
        self.g_out = (vr * len(g.real_out))(*[g.inst.vr(x) for x in g.real_out])
        self.a_in = (vr * len(a.in_vrs))(*a.in_vrs)
        self.a_out = (vr * len(a.real_out))(*[a.inst.vr(x) for x in a.real_out])
        self.d_in = (vr * len(d.in_vrs))(*d.in_vrs)
        self.d_out = (vr * len(d.int_out))(*[d.inst.vr(x) for x in d.int_out])
        self.gv = (ctypes.c_double * len(g.real_out))()
        self.av = (ctypes.c_double * len(a.real_out))()
        first = a.real_out.index("vx_out")  # the ADC's inputs, a slice of the accelerometer's outputs
        self.av_v = (ctypes.c_double * len(d.in_vrs)).from_buffer(self.av, 8 * first)
        self.dv = (ctypes.c_int * len(d.int_out))()
        self.width = len(g.real_out) + len(a.real_out) + len(d.int_out)
        self.raws = (g.inst.raw, a.inst.raw, d.inst.raw)

    def run(self, n: int) -> np.ndarray:
        g, a, d = self.raws
        gc, ac, dc = g.component, a.component, d.component
        g_out, a_in, a_out, d_in, d_out, gv, av, av_v, dv = (self.g_out, self.a_in, self.a_out, self.d_in, self.d_out,
                                                            self.gv, self.av, self.av_v, self.dv)
        ng, na, ni, nd = len(g_out), len(a_in), len(a_out), len(d_in)
        out = np.empty((n, self.width))
        h = self.chain.h
        t = self.chain.nodes["gravity"].inst.time
        for k in range(n):
            g.fmi2DoStep(gc, t, h, 1)
            a.fmi2DoStep(ac, t, h, 1)
            d.fmi2DoStep(dc, t, h, 1)
            t += h
            g.fmi2GetReal(gc, g_out, ng, gv)
            a.fmi2SetReal(ac, a_in, na, gv)
            a.fmi2GetReal(ac, a_out, ni, av)
            d.fmi2SetReal(dc, d_in, nd, av_v)
            d.fmi2GetInteger(dc, d_out, len(d_out), dv)
            row = out[k]
            row[:ng] = gv
            row[ng:ng + ni] = av
            row[ng + ni:] = dv
        for nd_ in self.chain.nodes.values():
            nd_.inst.time = t
        return out


def measure(rounds: int, steps: int, engines=None) -> dict:
    """Per-step cost (us) of the hand loop and of the chain on each engine, interleaved in rounds."""
    engines = [e for e in (engines or stepping.ENGINES)]
    chains = {e: chain_mod.Chain(*PRESETS, RATE, native=True, engine=e) for e in engines}
    hand_chain = chain_mod.Chain(*PRESETS, RATE, native=True, engine="plain")
    try:
        for ch in (*chains.values(), hand_chain):
            ch.tables(1)  # the initial sample
        hand = HandLoop(hand_chain)
        subjects = {"hand": hand.run, **{f"chain/{e}": ch.tables for e, ch in chains.items()}}
        for fn in subjects.values():  # warm-up
            fn(min(steps, 200))
        per = {k: [] for k in subjects}
        names = list(subjects)
        for r in range(rounds):
            for k in (names if r % 2 == 0 else names[::-1]):
                t0 = time.perf_counter()
                subjects[k](steps)
                per[k].append(1e6 * (time.perf_counter() - t0) / steps)
    finally:
        for ch in (*chains.values(), hand_chain):
            ch.close()
    med = {k: statistics.median(v) for k, v in per.items()}
    default = stepping.default_engine()
    return {
        "rate_hz": RATE, "presets": list(PRESETS), "steps_per_measurement": steps, "rounds": rounds,
        "us_per_step": med, "us_per_step_rounds": per,
        "vs_hand": {k: v / med["hand"] for k, v in med.items() if k != "hand"},
        "default_engine": default,
        "target_max": CHAIN_VS_HAND_MAX,
        "met": med[f"chain/{default}"] / med["hand"] <= CHAIN_VS_HAND_MAX if f"chain/{default}" in med else None,
    }


def render(r: dict) -> str:
    lines = [(f"the chain (Kyiv bench, native FMUs, {r['rate_hz']:g} Hz) beside the three FMUs stepped by hand "
              "through fmpy's low-level functions (prebuilt ctypes arrays, outputs into a numpy array), per step:")]
    lines.append(f"  hand {r['us_per_step']['hand']:.2f} us")
    for k, v in r["vs_hand"].items():
        mark = " (default)" if k == f"chain/{r['default_engine']}" else ""
        lines.append(f"  {k} {r['us_per_step'][k]:.2f} us = {v:.2f} x hand{mark}")
    if r["met"] is not None:
        ratio = r["vs_hand"]["chain/" + r["default_engine"]]
        lines.append(f"chain / hand on the default engine: {ratio:.2f} "
                     f"(target <= {r['target_max']:g}: {'met' if r['met'] else 'MISSED'})")
    return "\n".join(lines)
