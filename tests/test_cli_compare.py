"""`python -m harness compare LOG`: the paper's log, multi-position logs, and every kind of bad log."""
from __future__ import annotations

import math

import pytest

from harness import presets
from harness.gravity import from_values

from cli_helpers import PAPER_LOG, clean_error, harness, one_json

G_N = 9.80665
COUNTS = {"x": 328, "y": 327, "z": 406}  # what the paper reports


def eq4(c: float, s: float, full: int, vref: float = 5.0, vs: float = 3.0) -> float:
    return (c * vref / full - vs / 2) / s


def reading(counts: dict, vs: float, s_ref: float = 0.3, vs_ref: float = 3.0) -> list[float]:
    """Counts -> g under the ratiometric model: the ATmega's truncation centred, zero g at Vs/2."""
    return [((counts[a] + 0.5) * 5 / 1024 - vs / 2) / (s_ref * vs / vs_ref) for a in "xyz"]


@pytest.fixture(scope="module")
def paper():
    p = harness("compare", PAPER_LOG, "--json")
    assert p.returncode == 0, p.stderr
    return one_json(p)


def test_the_paper_log_in_counts_and_both_conventions(paper):
    assert paper["rows"] == 1 and paper["problems"] == []
    st = paper["settings"]
    assert (st["supply"], st["adc_bits"], st["vref"], st["sensitivity"]) == (3.0, 10, 5.0, pytest.approx(0.3))
    assert st["sources"]["supply"] == "log metadata"
    (g,) = paper["groups"]
    assert g["orientation"] == "z-up" and g["orientation_source"] == "log metadata"
    for ax in g["axes"]:
        c = COUNTS[ax["axis"]]
        assert ax["counts_mean"] == c and ax["counts_std"] == 0 and ax["n"] == 1
        assert ax["g_paper_mean"] == pytest.approx(eq4(c, 0.3, 1023), rel=1e-12)
        assert ax["g_atmega_mean"] == pytest.approx(eq4(c, 0.3, 1024), rel=1e-12)
    # the paper's own Table 1
    assert [round(a["g_paper_mean"], 2) for a in g["axes"]] == [0.34, 0.33, 1.61]
    assert round(g["magnitude_g_paper"], 2) == 1.68


def test_the_model_prediction_for_a_typical_device_at_3_v(paper):
    (g,) = paper["groups"]
    g_local = from_values(presets.load("Kyiv").values)
    assert g["g_local"] == pytest.approx(g_local, rel=1e-12)
    for ax in g["axes"]:
        u = g_local / G_N if ax["axis"] == "z" else 0.0
        v = 1.5 + 0.3 * u
        # the ADC truncates (and the UNO preset adds about half a count of noise): within a count below
        assert v * 1024 / 5 - 1.0 < ax["model_counts"] < v * 1024 / 5 + 0.25
        assert ax["model_reading_g"] == pytest.approx(u, abs=0.002)


def test_the_band_holds_the_typical_prediction_and_the_papers_counts(paper):
    (g,) = paper["groups"]
    assert g["band"]["name"] == "corners"
    assert set(g["band"]["members"]) == {"ADXL335_min", "ADXL335_typical", "ADXL335_max"}
    for ax in g["axes"]:
        lo, hi = ax["band_lo_counts"], ax["band_hi_counts"]
        assert lo < ax["model_counts"] < hi
        assert ax["in_band"] is (lo <= ax["counts_mean"] <= hi)
        assert ax["band_lo_g_paper"] == pytest.approx(eq4(lo, 0.3, 1023), rel=1e-9)
    assert paper["all_in_band"] is True


def test_the_supply_estimate_reads_local_gravity_and_points_along_it(paper):
    (g,) = paper["groups"]
    se = g["supply"]
    target = g["g_local"] / G_N
    vs = se["value"]
    r = reading(COUNTS, vs)
    assert math.sqrt(sum(x * x for x in r)) == pytest.approx(target, rel=1e-9)
    assert r[2] > 0.9  # z up: the chosen root reads z along gravity
    assert len(se["roots"]) == 2
    other = [x for x in se["roots"] if abs(x - vs) > 1e-9][0]
    assert reading(COUNTS, other)[2] < r[2]
    assert 3.2 < vs < 3.45
    # one reading: no scatter, only the quantisation (1/sqrt(12) LSB on each axis)
    assert 0 < se["uncertainty"] < 0.02
    # a whole count on Z moves the estimate by about sqrt(12) of its Z contribution
    moved = dict(COUNTS, z=COUNTS["z"] + 1)
    lo, hi = 3.0, 3.6
    for _ in range(60):  # bisection of |a(Vs)| = target near vs (|a| falls with Vs here)
        mid = (lo + hi) / 2
        if math.sqrt(sum(x * x for x in reading(moved, mid))) > target:
            lo = mid
        else:
            hi = mid
    assert abs(lo - vs) == pytest.approx(se["contributions"]["z"] * math.sqrt(12), rel=0.05)
    # the datasheet sensitivity corners bracket it
    s = se["systematic"]
    assert min(s.values()) < vs < max(s.values())


def test_text_output_is_a_table_with_the_supply(tmp_path):
    p = harness("compare", PAPER_LOG)
    assert p.returncode == 0, p.stderr
    assert "328.00" in p.stdout and "406.00" in p.stdout
    assert "in band" in p.stdout and "supply that makes |reading| = local gravity" in p.stdout


MULTI = """\
# device: ADXL335
# adc_bits: 10
# vref: 5
# supply: 3
t_s,x,y,z,orientation
0.00,307,307,368,z-up
0.01,307,306,368,z-up
0.02,abc,307,368,z-up
0.03,307,307
0.04,246,307,307,x-down
0.05,246,307,306,x-down
0.06,247,306,307,x-down
"""


def test_a_multi_position_log_with_bad_lines_skips_them_by_line_number(tmp_path):
    log = tmp_path / "multi.csv"
    log.write_text(MULTI)
    p = harness("compare", log, "--json")
    r = one_json(p)
    assert p.returncode == 0
    assert [(x["line"], x["reason"]) for x in r["problems"]] == [(8, "non-numeric"), (9, "wrong field count")]
    groups = {g["orientation"]: g for g in r["groups"]}
    assert set(groups) == {"z-up", "x-down"}
    assert groups["z-up"]["n_rows"] == 2 and groups["x-down"]["n_rows"] == 3
    assert groups["x-down"]["first_line"] == 10
    xd = {a["axis"]: a for a in groups["x-down"]["axes"]}
    assert xd["x"]["counts_mean"] == pytest.approx((246 + 246 + 247) / 3)
    assert xd["x"]["counts_std"] == pytest.approx(math.sqrt(((246 - 739 / 3) ** 2 * 2 + (247 - 739 / 3) ** 2) / 2))
    assert xd["x"]["model_g_paper"] < -0.9  # the model turned x down
    text = harness("compare", log)
    assert "skipped line 8" in text.stdout and "skipped line 9" in text.stdout


@pytest.mark.parametrize(
    "content, words",
    [
        ("", ["empty"]),
        ("# device: ADXL335\n0.0,1,2,3\n", ["line 2", "expected the header"]),
        ("t_s,x,y,z\n0.0,a,b,c\n0.1,1.5,2,3\n", ["no valid rows", "line 2", "line 3"]),
        ("# orientation: sideways\nt_s,x,y,z\n0,307,307,368\n", ["line 1", "sideways", "z-up"]),
        ("# supply: lots\nt_s,x,y,z\n0,307,307,368\n", ["line 1", "supply", "volts"]),
        ("t_s,x,y,z,orientation\n0,307,307,368,upside\n", ["line 2", "upside", "z-up"]),
    ],
    ids=["empty", "no-header", "non-numeric", "unknown-orientation", "bad-supply", "unknown-orientation-row"],
)
def test_bad_logs_are_clean_errors_naming_file_and_line(tmp_path, content, words):
    log = tmp_path / "bad.csv"
    log.write_text(content)
    p = harness("compare", log)
    msg = clean_error(p, 3, *words)
    assert str(log) in msg


def test_a_missing_file_unknown_band_and_preset(tmp_path):
    clean_error(harness("compare", tmp_path / "nope.csv"), 3, "nope.csv", "cannot read")
    clean_error(harness("compare", PAPER_LOG, "--band", "astrology"), 3, "astrology", "corners")
    p = harness("compare", PAPER_LOG, "--preset", "ADXL9", "--json")
    clean_error(p, 3, "ADXL9", "ADXL335_typical")
    assert one_json(p)["ok"] is False


def test_check_fails_when_a_mean_lies_outside_the_band(tmp_path):
    log = tmp_path / "off.csv"
    log.write_text("# supply: 3\n# orientation: z-up\nt_s,x,y,z\n0,100,307,368\n")
    p = harness("compare", log, "--check", "--json")
    assert p.returncode == 1, p.stderr
    r = one_json(p)
    assert r["all_in_band"] is False
    assert [a["in_band"] for a in r["groups"][0]["axes"]] == [False, True, True]


def test_help_has_examples():
    p = harness("compare", "--help")
    assert p.returncode == 0 and "examples:" in p.stdout and "LOG" in p.stdout
