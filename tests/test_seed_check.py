"""One seed check for every verb that takes --seed: the FMUs' seed range (an Integer 0..2^31 - 1),
the same words everywhere, exit 3 before anything runs; a seed past 2^32 no longer wraps to
another one (calibrate took 4294967297 as seed 1); the top of the range works where the harness
derives further seeds from it (the ADC's, calibrate's one per position)."""
from __future__ import annotations

import re

import pytest

from cli_helpers import PAPER_LOG, clean_error, harness, one_json
from static_logs import write_log


def _verbs(tmp_path):
    """Every verb with --seed, as a user would call it (short runs)."""
    log = write_log(tmp_path / "six.csv", {})
    return {
        "simulate": ["simulate", "--duration", "0.1", "--out", tmp_path / "sim"],
        "compare": ["compare", PAPER_LOG, "--duration", "0.1"],
        "montecarlo": ["montecarlo", "--n", "2", "--duration", "0.1", "--out", tmp_path / "mc", "--no-progress"],
        "calibrate": ["calibrate", log, "--verify-duration", "0.1"],
        "emulate": ["emulate", "--link", tmp_path / "ttyS", "--samples", "1"],
        "paper": ["paper", "--duration", "0.1", "--out", tmp_path / "paper"],
    }


@pytest.mark.parametrize("seed", ["4294967297", "-1"])
def test_every_verb_refuses_a_seed_outside_the_fmus_range_in_the_same_words(tmp_path, seed):
    messages = {}
    for verb, args in _verbs(tmp_path).items():
        p = harness(*args, "--seed", seed, "--json", timeout=60)
        clean_error(p, 3, seed)
        d = one_json(p)
        assert d["ok"] is False, verb
        messages[verb] = d["error"]
    assert len(set(messages.values())) == 1, messages  # one check, one sentence
    text = messages["simulate"]
    assert "--seed" in text and re.search(r"0\.\.2147483647\b", text), text
    for out in ("sim", "mc", "paper"):
        assert not (tmp_path / out).exists(), f"{out}: written before the seed was checked"
    assert not (tmp_path / "ttyS").exists()


def test_the_top_seed_runs_where_seeds_are_derived_from_it(tmp_path):
    """The FMUs take 2147483647; calibrate re-simulates each position with a seed of its own
    and simulate gives the ADC another: both stay in the range."""
    p = harness("calibrate", write_log(tmp_path / "six.csv", {}), "--verify-duration", "0.1", "--seed", "2147483647",
                "--json")
    assert p.returncode == 0, p.stderr[-2000:]
    assert one_json(p)["ok"] is True
    p = harness("simulate", "--duration", "0.1", "--seed", "2147483647", "--out", tmp_path / "sim", "--json")
    assert p.returncode == 0, p.stderr[-2000:]
    assert one_json(p)["scenario"]["seed"] == 2147483647
