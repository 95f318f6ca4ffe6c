"""The virtual UNO's ADC checked before it is trusted: known voltages on the pins (the
board's `sweep`: conversion k reads V0 + k dV), the counts the real firmware logs
compared with the ATmega328P datasheet's transfer floor(Vin 1024 / Vref), with the
ArduinoADC FMU, and, with `adc simavr`, with simavr's own conversion
((whole millivolts * 1023) / Vref_mV, simavr/sim/avr_adc.c), whose difference is measured."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from harness import virtual_uno as vu
from virtual_uno_helpers import Board, conversions, read_until, skip_unless_built

from harness.fmu import Instance

V0, DV, VMAX = 0.0, 0.0017, 5.2  # 1.7 mV steps (no simple ratio to the 4.883 mV LSB), past the reference
ROW = re.compile(rb"(\d+),(\d+),(\d+),(\d+)\r\n")


@pytest.fixture(scope="module")
def fast_elf(tmp_path_factory):
    """The logger sketch at 500 Hz (what a user sets in SAMPLE_RATE_HZ), so a sweep takes a second."""
    skip_unless_built()
    from tools.build_steps import firmware

    tmp = tmp_path_factory.mktemp("fw500")
    text, n = re.subn(r"(\bSAMPLE_RATE_HZ\s*=\s*)\d+;", r"\g<1>500;", vu.SKETCH.read_text())
    assert n == 1
    (tmp / "src").mkdir()
    (tmp / "src" / "adxl335_logger.ino").write_text(text)
    return firmware.build_firmware(tmp / "src" / "adxl335_logger.ino", tmp / "out", core_from=firmware.OUT).elf


def sweep(tmp_path: Path, elf: Path, adc: str) -> tuple[np.ndarray, np.ndarray, list]:
    """(volts, logged counts) of every conversion the firmware kept, and the trace."""
    import os

    cfg = vu.Config(link=tmp_path / f"tty_{adc}", elf=elf, duration=1.2, adc=adc, trace=tmp_path / f"{adc}.trace",
                    lines=[f"sweep {V0!r} {DV!r} {VMAX!r}"])
    b = Board(tmp_path, cfg)
    fd = os.open(b.link, os.O_RDWR | os.O_NOCTTY)
    try:
        data = read_until(fd, lambda _: False, timeout=60)
    finally:
        os.close(fd)
        b.wait()
    rows = np.array([[int(g) for g in m.groups()] for m in ROW.finditer(data)], dtype=np.int64)
    conv = conversions(cfg.trace)
    kept = conv[1::2][: 3 * len(rows)]  # each axis read twice, the second kept: conversions 1, 3, 5, ...
    assert [c.channel for c in kept[:3]] == [0, 1, 2] and len(rows) >= 450
    volts = np.array([c.volts for c in kept])
    return volts, rows[:, 1:].reshape(-1), kept


def datasheet(v: np.ndarray, vref: float = 5.0) -> np.ndarray:
    return np.clip(np.floor(v * 1024 / vref), 0, 1023).astype(np.int64)


def test_counts_are_the_datasheet_transfer_and_the_arduino_adc_fmu(tmp_path, fast_elf):
    volts, counts, kept = sweep(tmp_path, fast_elf, "datasheet")
    assert volts.min() < 0.01 and volts.max() > 5.0  # the whole range, the clipped top included
    assert np.array_equal(counts, datasheet(volts))
    assert np.array_equal(counts, [c.count for c in kept])  # what the board computed is what the firmware read
    # the ArduinoADC FMU (native, the UNO's 10 bits and 5 V, its noise off) on the same voltages
    adc = Instance(vu.ROOT / "build" / "native" / "ArduinoADC.fmu", "adc", start={"bits": 10, "vref": 5.0, "noise_lsb": 0.0})
    try:
        fmu = []
        for i in range(0, len(volts), 3):
            v = list(volts[i:i + 3]) + [0.0] * (3 - len(volts[i:i + 3]))
            adc.set(vx_in=v[0], vy_in=v[1], vz_in=v[2])
            adc.step(1e-3)
            fmu += adc.get("x_counts", "y_counts", "z_counts")[: len(volts[i:i + 3])]
    finally:
        adc.close()
    assert np.array_equal(counts, fmu)


def test_simavr_s_own_transfer_and_its_difference_from_the_datasheet(tmp_path, fast_elf):
    volts, counts, _ = sweep(tmp_path, fast_elf, "simavr")
    mv = np.floor(volts * 1000 + 0.5).astype(np.int64)  # the board's lround: simavr takes whole millivolts
    simavr = np.minimum(mv * 1023 // 5000, 1023)  # avr_adc.c: reg = (mV * 0x3ff) / vref, clipped at 0x3ff
    assert np.array_equal(counts, simavr)
    diff = datasheet(volts) - counts
    # datasheet - simavr = V/Vref - 0.2046 (rounding to mV, +-0.5 mV): 0 or 1 count, rarely -1 or 2
    assert set(np.unique(diff)) <= {-1, 0, 1, 2}
    below = volts < 5.0
    frac = (diff[below] != 0).mean()
    # a count low with a probability of about V/Vref: on this uniform sweep about one half
    assert frac == pytest.approx((volts[below] / 5.0).mean(), abs=0.05)
    at_zero_g = (volts > 1.5) & (volts < 1.8)  # near an ADXL335's 1.65 V zero-g level at 3.3 V
    print(f"simavr's transfer vs the datasheet's over {below.sum()} conversions 0..5 V: differs in {frac:.1%} "
          f"(mean {diff[below].mean():.3f} count low, max {diff.max()}); near 1.65 V: "
          f"{(diff[at_zero_g] != 0).mean():.1%}, mean {diff[at_zero_g].mean():.3f} count")
