"""`python -m harness allan`: logs and simulations in, the fit, warnings, the .ssv and clear errors out.

Logs are written by the bench (native FMUs, fixed seeds) through harness.logfile, as the logger writes them.
"""
from __future__ import annotations

import math
from pathlib import Path

import pytest
from fmpy.ssp.ssd import read_ssv

from cli_helpers import harness, is_png, one_json
from harness import logfile, presets, scenario
from harness.__main__ import main

DENSITY = {"x": 150e-6, "y": 150e-6, "z": 300e-6}  # the ADXL335 typical preset's


def make_log(path: Path, duration: float, bits: int, seed: int = 1, rate: float = 100.0, vref: float = 5.0,
             supply: float = 3.0) -> Path:
    s = scenario.Scenario(duration=duration, rate=rate, seed=seed, native=True, supply=supply,
                          adc_overrides={"bits": bits, "vref": vref})
    series = scenario.run(s, progress=False)
    meta = {"device": "ADXL335", "adc_bits": bits, "vref": vref, "supply": supply, "orientation": "z-up"}
    with logfile.Writer(path, meta) as w:
        for t, x, y, z in zip(series["time"], series["x_counts"], series["y_counts"], series["z_counts"]):
            w.row(t, x, y, z)
    return path


@pytest.fixture(scope="module")
def log16(tmp_path_factory) -> Path:
    """300 s at 100 Hz through a 16-bit ADC (one count 0.25 mg: the sensor's noise dithers it)."""
    return make_log(tmp_path_factory.mktemp("allan") / "still16.csv", 300.0, 16, seed=4)


@pytest.fixture(scope="module")
def log10(tmp_path_factory) -> Path:
    """60 s at 100 Hz through the UNO's 10-bit ADC (one count 16 mg, the sensor's noise 1.3 mg rms)."""
    return make_log(tmp_path_factory.mktemp("allan") / "uno.csv", 60.0, 10, seed=5)


def _axes(record: dict) -> dict:
    return {a["axis"]: a for a in record["axes"]}


def test_simulate_recovers_the_model_density(tmp_path):
    p = harness("allan", "--simulate", "ADXL335_typical", "--duration", "120", "--native", "--json", "--no-plot")
    r = one_json(p)
    assert p.returncode == 0 and r["ok"] and r["ssv"] is None
    rec = r["records"][0]
    assert rec["rows"] == 12000 and rec["rate_hz"] == 100.0 and rec["quantum_g"] is None
    for a, ax in _axes(rec).items():
        assert ax["fit"]["noise_density"] == pytest.approx(DENSITY[a], rel=0.05)
        assert ax["datasheet_density"] == DENSITY[a]
        assert ax["fit"]["sampling_correction"] == pytest.approx(1.7127, abs=1e-4)
        c = ax["curve"]
        assert len(c["tau"]) > 30 and all(lo < d < hi for lo, d, hi in zip(c["lo"], c["adev"], c["hi"]))
    assert any("the longest tau" in w for w in rec["warnings"])  # 120 s cannot show slow drift


def _truth_ssv(path: Path) -> Path:
    values = {"random_walk_x": 1e-3, "bias_drift_z": 1e-3, "bias_drift_time_z": 1.0}
    path.write_text(presets.render_ssv(path.stem, values, {k: "the test's known value" for k in values},
                                       "known drift", "known drift terms for the round trip"))
    return path


def test_fit_ssv_simulate_fit_round_trip(tmp_path):
    """Known noise -> allan -> .ssv -> the model with it -> allan: the same parameters back."""
    truth = _truth_ssv(tmp_path / "truth.ssv")
    out = tmp_path / "fit.ssv"
    common = ["--simulate", "ADXL335_typical", "--duration", "400", "--native", "--json", "--no-plot"]
    first = one_json(harness("allan", *common, "--parameters", truth, "--out", out))
    assert first["ssv"] == str(out)
    read_ssv(str(out), validate=True)  # an SSP 1.0 parameter set
    v = presets.read_values(out)
    for a in "xyz":
        assert v[f"noise_density_{a}"] == pytest.approx(DENSITY[a], rel=0.05)
    assert v["random_walk_x"] == pytest.approx(1e-3, rel=0.20)
    assert v["bias_drift_z"] == pytest.approx(1e-3, rel=0.25) and v["bias_drift_time_z"] == pytest.approx(1.0, rel=0.25)
    assert v["bias_drift_x"] == 0.0 and v["random_walk_y"] < 2e-5  # nothing where there is nothing
    again = one_json(harness("allan", *common, "--parameters", out, "--seed", "2"))
    f1 = {a["axis"]: a["fit"] for a in first["records"][0]["axes"]}
    f2 = {a["axis"]: a["fit"] for a in again["records"][0]["axes"]}
    for a in "xyz":
        assert f2[a]["noise_density"] == pytest.approx(f1[a]["noise_density"], rel=0.05)
    assert f2["x"]["random_walk"] == pytest.approx(f1["x"]["random_walk"], rel=0.20)
    assert f2["z"]["gauss_markov_rms"] == pytest.approx(f1["z"]["gauss_markov_rms"], rel=0.25)
    assert f2["z"]["gauss_markov_time_s"] == pytest.approx(f1["z"]["gauss_markov_time_s"], rel=0.25)


def test_a_16_bit_log_resolves_the_sensor_and_draws_the_plot(log16, tmp_path):
    p = harness("allan", log16, "--plot-dir", tmp_path, "--json")
    rec = one_json(p)["records"][0]
    assert rec["settings"]["sources"]["adc_bits"] == "log metadata" and rec["quantum_g"] == pytest.approx(5 / 65536 / 0.3)
    for a, ax in _axes(rec).items():
        assert ax["warning"] is None and ax["fit"]["dithered"]
        assert ax["fit"]["noise_density"] == pytest.approx(DENSITY[a], rel=0.05)
    assert is_png(tmp_path / "still16.png") and rec["plot"] == str(tmp_path / "still16.png")


def test_a_10_bit_uno_log_is_quantisation_limited(log10, tmp_path):
    p = harness("allan", log10, "--json", "--no-plot")
    rec = one_json(p)["records"][0]
    assert p.returncode == 0
    for a, ax in _axes(rec).items():
        assert ax["fit"]["noise_density"] is None  # the ADC is not reported as the sensor
        assert "quantisation-limited" in ax["warning"] and "16.3 mg" in ax["warning"]
        assert ax["fit"]["quantisation_density"] == pytest.approx(5 / 1024 / 0.3 / math.sqrt(600), rel=1e-9)
    text = harness("allan", log10, "--no-plot")
    assert text.returncode == 0 and "N ug/rtHz" in text.stdout and "datasheet" in text.stdout
    assert "warning: x: quantisation-limited" in text.stdout


def test_no_parameter_set_from_a_quantisation_limited_log(log10, tmp_path, capsys):
    code, _, err = _in_process(capsys, log10, "--no-plot", "--out", tmp_path / "no.ssv")
    assert code == 3 and "not resolved" in err and "no parameter set is written" in err
    assert not (tmp_path / "no.ssv").exists()


def test_compare_reports_the_logs_white_noise_when_it_resolves_it(log16, log10):
    r = one_json(harness("compare", log16, "--json", "--native"))
    wn = r["groups"][0]["white_noise"]
    for a in "xyz":
        assert wn[a]["noise_density"] == pytest.approx(DENSITY[a], rel=0.05) and wn[a]["datasheet_density"] == DENSITY[a]
    assert one_json(harness("compare", log10, "--json", "--native"))["groups"][0]["white_noise"] is None


def _in_process(capsys, *args) -> tuple[int, str, str]:
    """The verb through the command line's own main() in this process (errors need no subprocess each)."""
    capsys.readouterr()
    code = main(["allan", *map(str, args)])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def _error(capsys, *args) -> str:
    code, _, err = _in_process(capsys, *args)
    assert code == 3, err
    return err


def _write(path: Path, rows: list[tuple], meta: str = "# device: ADXL335\n# adc_bits: 16\n") -> Path:
    path.write_text(meta + "t_s,x,y,z\n" + "".join(f"{t!r},{x},{y},{z}\n" for t, x, y, z in rows))
    return path


def test_bad_logs_get_clear_errors(tmp_path, capsys):
    one = _write(tmp_path / "one.csv", [(0.0, 19660, 19660, 23600)])
    assert "one.csv: 1 row" in _error(capsys, one, "--no-plot")
    short = _write(tmp_path / "short.csv", [(k * 0.01, 19660 + k % 3, 19660, 23600) for k in range(10)])
    err = _error(capsys, short, "--no-plot")
    assert "short.csv: 10 rows" in err and "too short for any averaging time" in err and "at least 32" in err
    rows = [(k * 0.01 + (0.5 if k >= 60 else 0.0), 19660 + k % 3, 19660, 23600) for k in range(100)]
    gap = _write(tmp_path / "gap.csv", rows)  # rows from line 4: the row after the gap is line 64
    err = _error(capsys, gap, "--no-plot")
    assert "gap.csv: the rate is not constant: a step of 0.51 s at line 64" in err
    mixed = tmp_path / "mixed.csv"
    mixed.write_text("t_s,x,y,z,orientation\n" + "".join(f"{k * 0.01!r},512,512,{600 + k % 2},{'z-up' if k < 50 else 'x-up'}\n"
                                                        for k in range(100)))
    err = _error(capsys, mixed, "--no-plot")
    assert "2 orientations" in err and "one static position" in err
    p = harness("allan", one, "--no-plot", "--json")  # as a user runs it: one JSON object, exit 3
    assert one_json(p) == {"ok": False, "error": p.stderr.split("error: ", 1)[1].strip()} and p.returncode == 3


def test_usage_errors(tmp_path, capsys):
    assert "give one or more LOG files, or --simulate PRESET" in _error(capsys)
    log = _write(tmp_path / "l.csv", [(k * 0.01, 512, 512, 600) for k in range(100)])
    assert "not both" in _error(capsys, log, "--simulate", "ADXL335_typical")
    assert "ADXL999" in _error(capsys, "--simulate", "ADXL999", "--no-plot")
    err = _error(capsys, log, log, "--out", tmp_path / "x.ssv", "--no-plot")
    assert "one parameter set" in err and "got 2" in err
