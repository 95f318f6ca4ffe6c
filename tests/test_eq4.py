"""Eq. 4 and the ATmega convention: the paper's own arithmetic, inverses, the supply solve."""
from __future__ import annotations

import math

import numpy as np
import pytest

from harness import eq4

COUNTS = (328, 327, 406)  # the paper's raw reading (PAPER.md, Fig. 5)
VREF, BITS, SUPPLY = 5.0, 10, 3.0


def by_hand(c: int, s: float, full: int) -> float:
    """Eq. 4 written out: (c * 5 / full - 3 / 2) / s."""
    return (c * 5.0 / full - 1.5) / s


def test_the_papers_table_1_values_come_out():
    got = eq4.counts_to_g(COUNTS, VREF, BITS, SUPPLY, 0.3)
    # the paper prints two decimals: 0.34, 0.33, 1.61
    assert [round(float(g), 2) for g in got] == [0.34, 0.33, 1.61]
    assert got == pytest.approx([by_hand(c, 0.3, 1023) for c in COUNTS], rel=1e-12)


def test_the_papers_table_2_values_come_out_to_its_last_digit():
    got = eq4.counts_to_g(COUNTS, VREF, BITS, SUPPLY, 0.33)
    assert got == pytest.approx([by_hand(c, 0.33, 1023) for c in COUNTS], rel=1e-12)
    # the paper prints 0.313, 0.297, 1.467: within one unit of its last digit
    # (it truncated Y and Z: 0.2977 and 1.4678)
    for g, printed in zip(got, (0.313, 0.297, 1.467)):
        assert abs(g - printed) < 1e-3
        assert math.floor(g * 1000) / 1000 == printed or round(float(g), 3) == printed


def test_the_experiment_reads_1_68_g_under_the_papers_assumptions():
    got = eq4.counts_to_g(COUNTS, VREF, BITS, SUPPLY, 0.3)
    assert round(eq4.magnitude(got), 2) == 1.68


def test_conventions_differ_by_the_lsb_width():
    assert eq4.lsb_volts(5.0, 10, eq4.PAPER) == 5.0 / 1023
    assert eq4.lsb_volts(5.0, 10, eq4.ATMEGA) == 5.0 / 1024
    v_paper = eq4.counts_to_volts(512, 5.0, 10, eq4.PAPER)
    v_atmega = eq4.counts_to_volts(512, 5.0, 10, eq4.ATMEGA, midpoint=True)
    assert v_paper == pytest.approx(512 * 5 / 1023)
    assert v_atmega == pytest.approx(512.5 * 5 / 1024)


def test_volts_to_counts_is_the_atmega_transfer_function_and_inverts_the_midpoint():
    counts = np.arange(0, 1024)
    v = eq4.counts_to_volts(counts, 5.0, 10, eq4.ATMEGA, midpoint=True)
    assert np.array_equal(eq4.volts_to_counts(v, 5.0, 10), counts)
    assert eq4.volts_to_counts([-1.0, 5.0, 7.0], 5.0, 10).tolist() == [0, 1023, 1023]


def test_g_and_volts_are_inverse():
    g = np.array([-1.2, 0.0, 0.4, 2.5])
    v = eq4.g_to_volts(g, 3.3, 0.33)
    assert eq4.volts_to_g(v, 3.3, 0.33) == pytest.approx(g)


@pytest.mark.parametrize("supply", [2.0, 3.0, 3.3, 3.6])
def test_supply_for_magnitude_recovers_the_supply_that_made_the_voltages(supply):
    target = 9.8106 / 9.80665
    reading = np.array([0.12, -0.2, 0.0])
    reading[2] = math.sqrt(target**2 - reading[0] ** 2 - reading[1] ** 2)
    volts = supply / 2 + 0.3 * supply / 3.0 * reading  # the ratiometric ADXL335
    roots = eq4.supply_for_magnitude(volts, target, 0.3, 3.0)
    assert any(r == pytest.approx(supply, rel=1e-9) for r in roots)
    for r in roots:
        assert eq4.magnitude(eq4.reading_at_supply(volts, r, 0.3, 3.0)) == pytest.approx(target, rel=1e-9)


def test_supply_for_magnitude_with_per_axis_sensitivities():
    s = (0.27, 0.30, 0.33)
    supply = 3.3
    reading = (0.0, 0.6, 0.8)
    volts = [supply / 2 + si * supply / 3.0 * r for si, r in zip(s, reading)]
    roots = eq4.supply_for_magnitude(volts, 1.0, list(s), 3.0)
    assert any(r == pytest.approx(supply, rel=1e-9) for r in roots)


def test_supply_for_axis_inverts_the_ratiometric_output():
    for supply in (2.5, 3.0, 3.3):
        v = supply / 2 + 0.3 * supply / 3.0 * 1.0004
        assert eq4.supply_for_axis(v, 1.0004, 0.3, 3.0) == pytest.approx(supply, rel=1e-12)
    with pytest.raises(ValueError, match="no positive supply"):
        eq4.supply_for_axis(1.0, -6.0, 0.3, 3.0)  # 1/2 + a k <= 0


def test_supply_for_magnitude_without_a_solution():
    # outputs this far apart read at least 4 g at every supply (the quadratic's minimum)
    volts = [0.5, 2.5, 1.5]
    assert eq4.supply_for_magnitude(volts, 1.0, 0.3, 3.0) == []
    assert min(eq4.magnitude(eq4.reading_at_supply(volts, vs, 0.3, 3.0)) for vs in np.linspace(0.5, 20, 400)) > 4.0
    assert eq4.supply_for_magnitude([0.0, 0.0, 0.0], 1.0, 0.3, 3.0) == []


@pytest.mark.parametrize("kwargs, word", [({"convention": "nope"}, "convention"), ({"bits": 0}, "bits"), ({"vref": 0.0}, "vref")])
def test_bad_arguments_name_themselves(kwargs, word):
    args = {"vref": 5.0, "bits": 10, "convention": eq4.PAPER, **kwargs}
    with pytest.raises(ValueError, match=word):
        eq4.lsb_volts(**args)
