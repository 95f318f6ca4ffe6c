"""The chain's stepping engines (harness.stepping): compiled, python and plain give the same numbers, bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

from harness import chain, montecarlo, presets, stepping
from harness.errors import UserError

ADC = "ArduinoUNO"  # 0.5 LSB of conversion noise: the ADC draws at every step
# a time-dependent gravity: the engines must hand every FMU the same doubles for t
VIBRATING = {**presets.load("Kyiv").values, "vibration_amplitude_x": 2.0, "vibration_amplitude_z": 1.0,
             "vibration_frequency": 37.0}
FAST = ("python", "compiled")
needs_library = pytest.mark.skipif(stepping.library() is None,
                                   reason=f"{stepping.LIBRARY} is not built: run python3 build.py build")


def tables(engine: str, native: bool, pieces, gravity="Kyiv", accelerometer="ADXL335_typical", rate=1000.0):
    """The chain run in `pieces` (sample counts) on one engine: the Real and the Integer column table."""
    if engine == "compiled" and stepping.library() is None:
        pytest.skip(f"{stepping.LIBRARY} is not built")
    with chain.Chain(accelerometer, gravity, ADC, rate, native=native, engine=engine) as ch:
        assert ch.engine == engine
        parts = [ch.tables(n) for n in pieces]
    return np.hstack([p[0] for p in parts]), np.hstack([p[1] for p in parts])


@pytest.mark.parametrize("native, n", [(True, 3000), (False, 300)], ids=["native", "pythonfmu"])
@pytest.mark.parametrize("gravity", ["Kyiv", "vibrating"])
def test_every_engine_gives_the_plain_numbers(native, n, gravity):
    g = VIBRATING if gravity == "vibrating" else "Kyiv"
    real, ints = tables("plain", native, [n], g)
    assert np.std(ints, axis=1).min() > 0 and np.std(real[4:7], axis=1).min() > 0  # noise on: a copy would show
    if gravity == "vibrating":
        assert np.ptp(real[0]) > 3.9  # the vibration is in the samples
    for engine in FAST:
        r, i = tables(engine, native, [n], g)
        assert r.dtype == real.dtype and i.dtype == ints.dtype
        assert np.array_equal(r, real) and np.array_equal(i, ints), engine


@pytest.mark.parametrize("engine", stepping.ENGINES)
def test_a_run_in_pieces_is_the_run_in_one(engine):
    whole = tables(engine, True, [1200])
    pieces = tables(engine, True, [1, 7, 192, 1000])
    assert np.array_equal(whole[0], pieces[0]) and np.array_equal(whole[1], pieces[1])


def test_series_and_samples_are_the_tables():
    with chain.Chain("ADXL335_paper", "Kyiv_paper", ADC, 100.0, native=True) as a, \
            chain.Chain("ADXL335_paper", "Kyiv_paper", ADC, 100.0, native=True) as b:
        series = a.series(*a.tables(500))
        table = b.samples(500)  # the emulator's rows, in the order of `names`
    assert list(series) == ["time", *a.names] and table.shape == (500, len(a.names))
    assert np.array_equal(series["time"], np.arange(500) * (1.0 / 100.0))  # as the chain has always counted it
    for j, name in enumerate(a.names):
        assert np.array_equal(series[name], table[:, j]), name
    assert series["x_counts"].dtype == np.int64 and series["ax_out"].dtype == np.float64


@needs_library
def test_auto_takes_the_compiled_loop_and_simulate_passes_the_engine():
    with chain.Chain("ADXL335_typical", "Kyiv", ADC, 1000.0, native=True) as ch:
        assert ch.engine == "compiled" == stepping.default_engine()
    a = chain.simulate("ADXL335_typical", "Kyiv", ADC, 0.5, 1000.0, native=True)
    b = chain.simulate("ADXL335_typical", "Kyiv", ADC, 0.5, 1000.0, native=True, engine="plain")
    assert all(np.array_equal(a[k], b[k]) and a[k].dtype == b[k].dtype for k in b)


def test_an_unknown_engine_is_refused():
    with pytest.raises(UserError, match=r"engine 'fast': expected auto, compiled, python, plain"):
        chain.Chain("ADXL335_typical", "Kyiv", ADC, 100.0, native=True, engine="fast")


@pytest.mark.parametrize("native", [True, False], ids=["native", "pythonfmu"])
def test_an_fmu_failing_mid_run_stops_every_engine_with_the_same_message(native):
    said = {}
    for engine in stepping.ENGINES:
        if engine == "compiled" and stepping.library() is None:
            continue
        with chain.Chain("ADXL335_typical", "Kyiv", ADC, 100.0, native=native, engine=engine) as ch:
            ch.tables(5)
            ch.nodes["adc"].inst.raw.terminate()  # a terminated FMU refuses fmi2DoStep with fmi2Error
            with pytest.raises(UserError) as e:
                ch.tables(3)
        said[engine] = str(e.value)
    assert said["plain"].startswith("the bench stopped at t = 0.05 s: fmi2DoStep returned fmi2Error: ")
    assert len(set(said.values())) == 1, said


def test_montecarlo_instances_are_the_same_on_the_fast_path():
    """A campaign's task on the fastest path (native FMUs, default engine) and on the plain pythonfmu chain."""
    setup = montecarlo.Setup("ADXL335_typical", presets.load("ADXL335_typical").values, presets.load("Kyiv").values,
                             presets.load(ADC).values, 2.0, 100.0)
    for d in montecarlo.draw_instances(setup, 3, seed=5):
        adc = {**setup.adc, "seed": d.adc_seed}
        fast = montecarlo.simulate_instance(d.index, d.accelerometer, setup.gravity, adc, 2.0, 100.0, native=True)
        plain = montecarlo.simulate_instance(d.index, d.accelerometer, setup.gravity, adc, 2.0, 100.0, native=False,
                                             engine="plain")
        assert fast == plain


def test_the_bench_verbs_hand_loop_is_the_same_bench():
    """`harness bench` times the chain beside a hand-written loop: both must compute the same samples."""
    from harness import chain_timing

    with chain.Chain(*chain_timing.PRESETS, chain_timing.RATE, native=True, engine="plain") as a, \
            chain.Chain(*chain_timing.PRESETS, chain_timing.RATE, native=True, engine="plain") as b:
        a.tables(1)
        b.tables(1)
        hand = chain_timing.HandLoop(a).run(400)
        real, ints = b.tables(400)
    assert np.array_equal(hand, np.vstack([real, ints]).T)
    r = chain_timing.measure(1, 20, engines=["plain"])
    assert set(r["us_per_step"]) == {"hand", "chain/plain"} and r["vs_hand"]["chain/plain"] > 0


def test_montecarlo_takes_the_native_fmus_unless_told_otherwise():
    from harness.fmu import BUILD

    base = ("ADXL335_typical", {}, {}, {}, 1.0, 100.0)
    built = all((BUILD / "native" / f"{m}.fmu").exists() for m in chain.COMPONENTS.values())
    assert montecarlo.runs_native(montecarlo.Setup(*base)) is built
    assert montecarlo.runs_native(montecarlo.Setup(*base, fastest=False)) is False  # --pythonfmu
    assert montecarlo.runs_native(montecarlo.Setup(*base, native=True, fastest=False)) is True  # --native


def test_fmi3_fmus_step_on_the_plain_engine():
    """The loops call FMI 2.0 functions; an FMI 3.0 chain (`--fmi 3`) takes the plain engine, same numbers."""
    from harness.fmu import BUILD

    if not all((BUILD / "fmi3" / f"{m}.fmu").exists() for m in chain.COMPONENTS.values()):
        pytest.skip("build/fmi3/ is not built: run python3 build.py build")
    with chain.Chain("ADXL335_typical", "Kyiv", ADC, 1000.0, fmi=3) as ch:
        assert ch.engine == "plain"
        fmi3 = ch.series(*ch.tables(300))
    with pytest.raises(UserError, match="no FMI 2.0 C functions"):
        chain.Chain("ADXL335_typical", "Kyiv", ADC, 1000.0, fmi=3, engine="compiled")
    fmi2 = chain.simulate("ADXL335_typical", "Kyiv", ADC, 0.3, 1000.0, native=True)
    assert all(np.array_equal(fmi2[k], fmi3[k]) for k in fmi2)
