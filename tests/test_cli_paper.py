"""`python -m harness paper`: the paper's study end to end, once at its full 300 s."""
from __future__ import annotations

import csv
import math
import re

import pytest

from harness import presets
from harness.gravity import normal_gravity

from cli_helpers import clean_error, harness, is_png, one_json

from fmu_src.common.variables import G_N
COUNTS = {"x": 328, "y": 327, "z": 406}
# what the paper prints (PAPER.md): Tables 1 and 2
PAPER_MODEL = {"x": 0.22, "y": 0.22, "z": 1.415}
TABLE = {
    1: (0.30, {"x": 0.34, "y": 0.33, "z": 1.61}, {"x": 50, "y": 50, "z": 13}),
    2: (0.33, {"x": 0.313, "y": 0.297, "z": 1.467}, {"x": 32, "y": 32, "z": 3}),
}


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    p = harness("paper", "--out", out, "--json", "--quiet")
    assert p.returncode == 0, p.stderr[-3000:]
    return out, one_json(p)


def rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_the_papers_arithmetic_comes_out(study):
    _, r = study
    for n, (s, printed, _) in TABLE.items():
        got = r["tables"][str(n)]
        for a in "xyz":
            assert got[a] == pytest.approx((COUNTS[a] * 5 / 1023 - 1.5) / s, rel=1e-12)
            assert abs(got[a] - printed[a]) < (0.005 if n == 1 else 0.001)  # the paper's last digit
    assert [round(r["tables"]["1"][a], 2) for a in "xyz"] == [0.34, 0.33, 1.61]
    assert round(r["experiment_magnitude_g"], 2) == 1.68


def test_gravity_with_the_papers_inputs_and_the_corrected_ones(study):
    _, r = study
    gp = r["gravity"]["Kyiv_paper"]
    assert round(gp["by_hand"], 4) == 9.8106 == gp["paper"]
    assert gp["by_hand"] == pytest.approx(normal_gravity(50.27, 0.0, gamma_equator=9.78), rel=1e-12)
    gk = r["gravity"]["Kyiv"]
    assert gk["by_hand"] == pytest.approx(normal_gravity(50.45, 179.0), rel=1e-12)
    for g in (gp, gk):  # the GravitySource FMU computes the same
        assert g["fmu"] == pytest.approx(g["by_hand"], rel=1e-12)


def test_the_simulation_with_the_papers_coefficients_is_eq_3_taken_literally(study):
    _, r = study
    v = r["variants"]["paper"]
    p = {**presets.load("ADXL335_typical").values, **presets.load("ADXL335_paper").values}
    u = {"x": 0.0, "y": 0.0, "z": v["g_local"] / G_N}
    for a in "xyz":
        w = u[a] + sum((p[f"misalignment_{a}{b}"] + p[f"cross_axis_{a}{b}"]) * u[b] for b in "xyz" if b != a)
        expected = (w + p[f"bias_{a}"]) * p[f"sensitivity_{a}"] / p["sensitivity_nominal"]
        # 300 s at 100 Hz: 30 000 nearly independent samples of the noise
        assert v["mean_g"][a] == pytest.approx(expected, abs=5 * v["std_g"][a] / math.sqrt(30_000))
    assert round(v["mean_g"]["x"], 2) == 0.95 and round(v["mean_g"]["z"], 2) == 2.93
    assert v["mean_g"]["x"] != pytest.approx(PAPER_MODEL["x"], abs=0.1)  # nothing tuned to the paper's column


def test_the_typical_device_reads_local_gravity(study):
    _, r = study
    for key in ("typical", "typical_supply"):
        v = r["variants"][key]
        assert v["mean_g"]["z"] == pytest.approx(v["g_local"] / G_N, abs=5 * v["std_g"]["z"] / math.sqrt(30_000))
        assert v["magnitude_g"] == pytest.approx(v["g_local"] / G_N, abs=1e-4)
    assert r["variants"]["typical_supply"]["supply_V"] == 3.3


def test_the_error_definition_is_found_from_the_printed_numbers(study):
    _, r = study
    def reproduces(x, printed):
        return math.floor(x + 0.5) == printed or math.trunc(x) == printed
    score = {"model": 0, "measurement": 0}
    for n, (_, exp, err) in TABLE.items():
        for a in "xyz":
            e, m = exp[a], PAPER_MODEL[a]
            score["model"] += reproduces(100 * (e - m) / m, err[a])
            score["measurement"] += reproduces(100 * (e - m) / e, err[a])
    assert r["error_definition"]["score"] == score
    assert r["error_definition"]["best"] == max(score, key=score.get) == "model"


def test_the_supply_estimate(study):
    _, r = study
    se = r["supply_estimate"]
    vs = se["value_V"]
    a = [((COUNTS[k] + 0.5) * 5 / 1024 - vs / 2) / (0.1 * vs) for k in "xyz"]
    assert math.sqrt(sum(x * x for x in a)) == pytest.approx(r["local_gravity_g"], rel=1e-9)
    assert 0 < se["uncertainty_V"] < 0.02


def test_files_exist_and_hold_what_they_claim(study):
    out, r = study
    for path in r["files"].values():
        assert (out / path.split("/")[-1]).exists(), path
    for name in ("fig4_paper", "fig4_typical", "fig4_typical_supply", "tables_model_vs_experiment", "magnitude",
                 "supply_estimate"):
        assert is_png(out / f"{name}.png"), name
    t = rows(out / "tables_1_2_recomputed.csv")
    assert len(t) == 6
    for row in t:
        s = float(row["sensitivity"])
        assert float(row["g_recomputed"]) == pytest.approx((int(row["counts"]) * 5 / 1023 - 1.5) / s, rel=1e-9)
    summary = {(row["variant"], row["axis"]): row for row in rows(out / "simulation_summary.csv")}
    for key, v in r["variants"].items():
        for a in "xyz":
            assert float(summary[(key, a)]["mean_g"]) == pytest.approx(v["mean_g"][a], rel=1e-9)
    with open(out / "simulation_paper.csv") as f:
        header = f.readline().strip().split(",")
        n = sum(1 for _ in f)
    assert header[0] == "time" and "az_out" in header and "z_counts" in header
    assert n == 30_000
    mags = rows(out / "magnitude.csv")
    assert float(mags[0]["magnitude_g"]) == pytest.approx(r["experiment_magnitude_g"])


def test_the_report_reads_on_its_own(study):
    out, r = study
    text = (out / "report.md").read_text(encoding="utf-8")
    for heading in ("## Findings", "## 1. Gravity", "## 2. Tables 1 and 2", "## 3.", "## 4.", "## 5.", "## 6.",
                    "## 7.", "## 8. What disagrees"):
        assert heading in text
    for number in ("0.3438", "1.6145", "0.3125", "0.2977", "1.4678", "9.81062", "1.683", "(experiment - model) / model",
                   f"{r['supply_estimate']['value_V']:.3f}"):
        assert number in text, number
    for img in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (out / img).exists(), img
    assert "-0.0000" not in text


def test_bad_out_and_help(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    clean_error(harness("paper", "--out", f), 3, "not a directory")
    p = harness("paper", "--help")
    assert p.returncode == 0 and "examples:" in p.stdout and "--duration" in p.stdout


def test_an_out_that_cannot_be_made_is_a_clean_error_with_json(tmp_path):
    p = harness("paper", "--out", "/proc/adxl_no_such_dir", "--duration", "1", "--quiet", "--json")
    clean_error(p, 3, "/proc/adxl_no_such_dir")
    r = one_json(p)
    assert r["ok"] is False and "/proc/adxl_no_such_dir" in r["error"]


def test_the_magnitude_legend_covers_no_bar_and_no_label(study):
    """paper/magnitude.png: the legend lies outside the axes, clear of every bar and its value."""
    from harness.paper import figures

    out, _ = study
    mrows = rows(out / "magnitude.csv")
    for r in mrows:
        r["magnitude_g"], r["local_gravity_g"] = float(r["magnitude_g"]), float(r["local_gravity_g"])
    fig = figures.magnitude_figure(mrows, "title")
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        (ax,) = fig.axes
        legends = fig.legends + ([ax.get_legend()] if ax.get_legend() else [])
        assert len(legends) == 1
        box = legends[0].get_window_extent(renderer)
        assert not box.overlaps(ax.get_window_extent(renderer))
        things = list(ax.patches) + list(ax.texts) + list(ax.get_yticklabels()) + [ax.xaxis.label]
        assert len(ax.texts) == len(mrows)
        for t in things:
            assert not box.overlaps(t.get_window_extent(renderer)), t
        fig_box = fig.bbox
        assert fig_box.x0 <= box.x0 and box.x1 <= fig_box.x1 and fig_box.y0 <= box.y0  # inside the image
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_tables_1_2_say_rounded_or_truncated_when_both_give_the_papers_digits(study):
    """Each recomputed value against the paper's digits (2 decimals in Table 1, 3 in Table 2):
    the label says which of rounding and truncation gives them, both when both do."""
    out, _ = study
    seen = set()
    for r in rows(out / "tables_1_2_recomputed.csv"):
        g, printed = float(r["g_recomputed"]), float(r["g_paper"])
        scale = 10 ** (2 if r["table"] == "1" else 3)
        by_round = math.floor(g * scale + 0.5) == round(printed * scale)
        by_trunc = math.trunc(g * scale) == round(printed * scale)
        expected = {(True, True): "rounded or truncated", (True, False): "rounded",
                    (False, True): "truncated", (False, False): "no"}[(by_round, by_trunc)]
        assert r["agrees"] == expected, r
        seen.add(expected)
    # Table 1: X 0.3438 and Z 1.6145 give 0.34 and 1.61 both ways; Y 0.3275 only rounded gives 0.33
    assert {"rounded or truncated", "rounded", "truncated"} <= seen
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "| 1 | 0.3 | X | 328 |" in text and "| rounded or truncated |" in text
