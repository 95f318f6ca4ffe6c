"""Raw ADC counts <-> volts <-> g: the paper's eq. 4 and the ATmega328P convention.

The paper's eq. 4 (Gurynenko 2023):

    A_out = (ADC_out * V_ref / (2^N - 1) - V_sup / 2) / Sensitivity

divides by 2^N - 1.  The ATmega328P datasheet (section "ADC conversion
result") defines ADC = V_in * 2^N / V_ref with truncation, so one count is
V_ref / 2^N wide and count c stands for the interval [c, c + 1) LSB; its
midpoint, (c + 1/2) V_ref / 2^N, is the unbiased estimate of the voltage.
Both are offered: `"paper"` (2^N - 1) and `"atmega"` (2^N).

The ADXL335 is ratiometric: its zero-g level is V_s / 2 and its sensitivity
S(V_s) = S_ref * V_s / V_s,ref.  `supply_for_magnitude` inverts that: the
supply at which a static reading's magnitude equals local gravity.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .logfile import ADC_BITS

PAPER, ATMEGA = "paper", "atmega"
CONVENTIONS = {
    PAPER: "V = c * Vref / (2^N - 1) (the paper's eq. 4)",
    ATMEGA: "V = c * Vref / 2^N (ATmega328P datasheet)",
}


def _check_convention(convention: str) -> None:
    if convention not in CONVENTIONS:
        raise ValueError(f"convention {convention!r}: expected one of {', '.join(CONVENTIONS)}")


def lsb_volts(vref: float, bits: int, convention: str = PAPER) -> float:
    """The width of one count in volts: Vref / (2^N - 1) (paper) or Vref / 2^N (ATmega)."""
    _check_convention(convention)
    lo, hi = ADC_BITS
    if not lo <= int(bits) <= hi:
        raise ValueError(f"bits = {bits!r}: expected an integer {lo}..{hi} (the ArduinoADC's range)")
    if not vref > 0:
        raise ValueError(f"vref = {vref!r} V: expected a positive voltage")
    full = 2 ** int(bits)
    return vref / (full - 1 if convention == PAPER else full)


def counts_to_volts(counts, vref: float, bits: int, convention: str = PAPER, midpoint: bool = False):
    """Counts -> volts.  `midpoint` adds half a count (the centre of a truncating
    ADC's interval; meaningful for the ATmega convention)."""
    c = np.asarray(counts, dtype=float)
    return (c + (0.5 if midpoint else 0.0)) * lsb_volts(vref, bits, convention)


def volts_to_g(volts, supply: float, sensitivity: float):
    """The second half of eq. 4: (V - V_sup / 2) / Sensitivity, in g."""
    return (np.asarray(volts, dtype=float) - supply / 2.0) / sensitivity


def counts_to_g(counts, vref: float, bits: int, supply: float, sensitivity: float, convention: str = PAPER):
    """Eq. 4 in full: raw counts -> g (with the paper's 2^N - 1 by default)."""
    return volts_to_g(counts_to_volts(counts, vref, bits, convention), supply, sensitivity)


def g_to_volts(g, supply: float, sensitivity: float):
    """The inverse of `volts_to_g`."""
    return supply / 2.0 + sensitivity * np.asarray(g, dtype=float)


def volts_to_counts(volts, vref: float, bits: int):
    """The ATmega328P transfer function: clamp(floor(V * 2^N / Vref), 0, 2^N - 1)."""
    full = 2 ** int(bits)
    c = np.floor(np.asarray(volts, dtype=float) * full / vref)
    return np.clip(c, 0, full - 1).astype(np.int64)


def ratiometric_sensitivity(s_ref: float, supply: float, supply_ref: float) -> float:
    """S(V_s) = S_ref * V_s / V_s,ref (the ADXL335 datasheet: ratiometric output)."""
    return s_ref * supply / supply_ref


def magnitude(vector: Sequence[float]) -> float:
    """Euclidean norm of a reading (g)."""
    return math.sqrt(sum(float(v) ** 2 for v in vector))


def reading_at_supply(volts: Sequence[float], supply: float, s_ref, supply_ref: float) -> list[float]:
    """The reading in g of output voltages under the ratiometric model at `supply`
    (`s_ref`: one sensitivity at `supply_ref`, or one per axis)."""
    ss = s_ref if isinstance(s_ref, (list, tuple)) else [s_ref] * len(volts)
    return [float(v - supply / 2.0) / ratiometric_sensitivity(s, supply, supply_ref) for v, s in zip(volts, ss)]


def supply_for_magnitude(volts: Sequence[float], target_g: float, s_ref, supply_ref: float) -> list[float]:
    """Every supply V_s > 0 at which |reading_at_supply(volts, V_s)| = target_g.

    `s_ref` is one sensitivity (V/g at `supply_ref`) or one per axis.  With
    k_i = S_ref,i / V_s,ref and x = 1 / V_s, each axis reads
    a_i = (V_i x - 1/2) / k_i, so |a|^2 = target^2 is the quadratic
    A x^2 - B x + C = 0 with A = sum V_i^2 / k_i^2, B = sum V_i / k_i^2,
    C = sum 1 / (4 k_i^2) - target^2.  It has zero, one or two positive
    roots; they are returned in increasing V_s.
    """
    v = [float(x) for x in volts]
    ks = [float(s) / supply_ref for s in (s_ref if isinstance(s_ref, (list, tuple)) else [s_ref] * len(v))]
    if len(ks) != len(v):
        raise ValueError(f"{len(ks)} sensitivities for {len(v)} axes")
    a = sum(x * x / (k * k) for x, k in zip(v, ks))
    b = sum(x / (k * k) for x, k in zip(v, ks))
    c = sum(0.25 / (k * k) for k in ks) - target_g**2
    if a <= 0:
        return []
    disc = b * b - 4.0 * a * c
    if disc < 0:
        return []
    r = math.sqrt(disc)
    xs = {(b + r) / (2.0 * a), (b - r) / (2.0 * a)}
    return sorted(1.0 / x for x in xs if x > 0)


def supply_for_axis(volts: float, reading_g: float, s_ref: float, supply_ref: float) -> float:
    """The supply at which one axis's output `volts` reads `reading_g`:
    V = V_s / 2 + (S_ref / V_s,ref) V_s a, so V_s = V / (1/2 + a S_ref / V_s,ref)."""
    den = 0.5 + reading_g * s_ref / supply_ref
    if den <= 0:
        raise ValueError(f"no positive supply reads {reading_g!r} g with S_ref = {s_ref!r} V/g at {supply_ref!r} V")
    return float(volts) / den
