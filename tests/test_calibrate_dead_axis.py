"""calibrate on a device with an axis that does not respond (a stuck, unplugged or clipped output:
the same count in every position, mid-scale or at a rail): exit 3 naming the axis, in JSON
with --json, never a traceback; whatever --magnitude-tolerance says; one- and three-axis devices.
(the logs: tests/static_logs.py)."""
from __future__ import annotations

import pytest

from cli_helpers import clean_error, harness, one_json
from static_logs import write_log

def test_a_responding_device_calibrates(tmp_path):
    """The same log with every axis alive is fitted (so the refusals below are about the dead axis)."""
    p = harness("calibrate", write_log(tmp_path / "ok.csv", {}), "--no-verify", "--json")
    assert p.returncode == 0, p.stderr
    d = one_json(p)
    assert d["ok"] is True and set(d["axes"]) == {"x", "y", "z"}
    for a in "xyz":
        assert d["axes"][a]["sensitivity_v_per_g"]["value"] == pytest.approx(0.3, rel=0.01)


@pytest.mark.parametrize("axis, count, repeats", [("x", 307, 2), ("x", 0, 1), ("y", 307, 1), ("z", 1023, 2),
                                                   ("y", 1023, 1)])
def test_a_dead_axis_is_named(tmp_path, axis, count, repeats):
    log = write_log(tmp_path / "dead.csv", {axis: count}, repeats=repeats)
    err = clean_error(harness("calibrate", log, "--no-verify"), 3, f"the {axis} axis does not respond")
    assert str(count) in err
    d = one_json(p := harness("calibrate", log, "--no-verify", "--json"))
    assert p.returncode == 3 and d["ok"] is False and f"the {axis} axis does not respond" in d["error"]
    assert "Traceback" not in p.stderr


def test_a_dead_axis_is_refused_whatever_the_magnitude_tolerance(tmp_path):
    """A wide --magnitude-tolerance must not let a dead axis through as a calibration."""
    log = write_log(tmp_path / "dead.csv", {"x": 307})
    clean_error(harness("calibrate", log, "--no-verify", "--magnitude-tolerance", "5"), 3, "the x axis does not respond")


def test_two_dead_axes_are_both_named(tmp_path):
    log = write_log(tmp_path / "dead.csv", {"x": 307, "z": 0})
    err = clean_error(harness("calibrate", log, "--no-verify"), 3, "does not respond")
    assert "x" in err and "z" in err


def test_a_dead_single_axis_device(tmp_path):
    """ADXL1001 (one channel, x): no magnitude check to catch it; the response check does."""
    log = write_log(tmp_path / "dead.csv", {"x": 307}, device="ADXL1001")
    clean_error(harness("calibrate", log, "--no-verify", "--supply", "3.0"), 3, "the x axis does not respond")
