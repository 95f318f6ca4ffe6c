"""`--fmi 3` on simulate, paper, compare and montecarlo: the bench on the FMI 3.0 FMUs (build/fmi3/).

The FMI 3.0 FMUs run the same C model as the native FMI 2.0 ones through the same
harness code (harness.fmu.Instance reads the version), so every number must equal
the `--native` run's to the last digit; only the record of which FMUs ran differs.
"""
from __future__ import annotations

import json

import pytest
from cli_helpers import PAPER_LOG, clean_error, harness, one_json

from harness.__main__ import main


def _without(d, *keys):
    """A JSON record without the keys that name the FMUs (at any depth)."""
    if isinstance(d, dict):
        return {k: _without(v, *keys) for k, v in d.items() if k not in keys}
    if isinstance(d, list):
        return [_without(v, *keys) for v in d]
    return d


def test_simulate_fmi3_is_native_bit_for_bit(tmp_path):
    runs = {}
    for flag in ("--native", "--fmi=3"):
        out = tmp_path / flag.strip("-=")
        p = harness("simulate", "--duration", "2", "--orientation", "x-up", "--seed", "4", flag, "--out", out, "--json")
        runs[flag] = (one_json(p), (out / "simulation.csv").read_text())
    (j2, csv2), (j3, csv3) = runs["--native"], runs["--fmi=3"]
    assert csv3 == csv2 and len(csv3.splitlines()) == 201
    assert (j2["scenario"]["fmi"], j3["scenario"]["fmi"], j3["scenario"]["native"]) == (2, 3, False)
    assert _without(j3, "native", "fmi", "files") == _without(j2, "native", "fmi", "files")


def test_compare_fmi3_is_native():
    j = {flag: one_json(harness("compare", PAPER_LOG, flag, "--json")) for flag in ("--native", "--fmi=3")}
    assert _without(j["--fmi=3"], "native", "fmi") == _without(j["--native"], "native", "fmi")


def test_montecarlo_fmi3_is_native(tmp_path, capsys):
    rows = {}
    for flag in ("--native", "--fmi=3"):
        out = tmp_path / flag.strip("-=")
        code = main(["montecarlo", "--n", "3", "--seed", "5", "--duration", "0.5", "--workers", "1", flag,
                     "--out", str(out), "--json", "--no-progress"])
        assert code == 0
        d = json.loads(capsys.readouterr().out)
        rows[flag] = (d, (out / "instances.csv").read_text())
    assert rows["--fmi=3"][1] == rows["--native"][1]
    assert rows["--fmi=3"][0]["setup"]["fmi"] == 3


def test_paper_fmi3_is_native_and_says_so(tmp_path):
    j = {}
    for flag in ("--native", "--fmi=3"):
        out = tmp_path / flag.strip("-=")
        j[flag] = one_json(harness("paper", "--out", out, "--duration", "1", "--quiet", flag, "--json"))
    keep = ("seconds", "files", "out", "wall_s", "report", "native", "fmi")
    assert _without(j["--fmi=3"], *keep) == _without(j["--native"], *keep)
    report = (tmp_path / "fmi=3" / "report.md").read_text()
    assert "FMI 3.0 co-simulation through fmpy" in report and "--fmi 3" in report and "build/fmi3/" in report


@pytest.mark.parametrize("verb", ["simulate", "paper", "compare", "montecarlo"])
def test_fmi_option_is_checked_and_documented(verb):
    args = [PAPER_LOG] if verb == "compare" else []
    clean_error(harness(verb, *args, "--fmi", "4"), 2, "--fmi")
    assert "--fmi {2,3}" in harness(verb, "--help").stdout
