"""`--fmi 3` on simulate, paper, compare and montecarlo: the bench on the FMI 3.0 FMUs (build/fmi3/).

The FMI 3.0 FMUs run the same C model as the native FMI 2.0 ones through the same
harness code (harness.fmu.Instance reads the version), so every number must equal
the `--native` run's to the last digit; only the record of which FMUs ran differs.
"""
from __future__ import annotations

import json

import pytest
from cli_helpers import PAPER_LOG, harness, one_json

from harness.__main__ import main


def _without(d, *keys):
    """A JSON record without the keys that name the FMUs (at any depth)."""
    if isinstance(d, dict):
        return {k: _without(v, *keys) for k, v in d.items() if k not in keys}
    if isinstance(d, list):
        return [_without(v, *keys) for v in d]
    return d


def test_simulate_fmi3_is_native_bit_for_bit(tmp_path):
    from harness import scenario
    from harness.outputs import write_series

    p = harness("simulate", "--duration", "2", "--orientation", "x-up", "--seed", "4", "--fmi", "3", "--out", tmp_path, "--json")
    j3 = one_json(p)
    s = scenario.Scenario(orientation="x-up", duration=2.0, seed=4, native=True)  # the same run, native FMI 2.0
    write_series(tmp_path / "native.csv", scenario.run(s))
    csv3 = (tmp_path / "simulation.csv").read_text()
    assert csv3 == (tmp_path / "native.csv").read_text() and len(csv3.splitlines()) == 201
    assert (j3["scenario"]["fmi"], j3["scenario"]["native"]) == (3, False)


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
    from harness.paper.study import run_study
    from harness.verbs.paper import summary

    three = one_json(harness("paper", "--out", tmp_path / "fmi3", "--duration", "1", "--quiet", "--fmi", "3", "--json"))
    two = summary(run_study(tmp_path / "native", duration=1.0, native=True, progress=False))  # the study's numbers only
    keep = ("seconds", "files", "out", "wall_s", "report", "native", "fmi")
    assert _without(three, *keep) == _without(json.loads(json.dumps(two)), *keep)
    report = (tmp_path / "fmi3" / "report.md").read_text()
    assert "FMI 3.0 co-simulation through fmpy" in report and "--fmi 3" in report and "build/fmi3/" in report


def test_fmi_option_is_checked_and_documented(capsys):
    for verb in ("simulate", "paper", "compare", "montecarlo"):
        args = [str(PAPER_LOG)] if verb == "compare" else []
        assert main([verb, *args, "--fmi", "4"]) == 2
        assert "--fmi: invalid choice: 4" in capsys.readouterr().err
        with pytest.raises(SystemExit):
            main([verb, "--help"])
        assert "--fmi {2,3}" in capsys.readouterr().out
