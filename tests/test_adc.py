"""ArduinoADC.fmu: the ATmega328P transfer function, the paper's counts, noise, state, errors, description."""
from __future__ import annotations

import math
import statistics

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmu_src.adc.definition import ADC
from fmu_src.common.rng import Generator
from harness.fmu import FmuError, Instance

COUNTS = ("x_counts", "y_counts", "z_counts")


def convert(inst, v: float) -> int:
    """The count for a voltage on the x channel (direct feedthrough: no step needed)."""
    inst.set(vx_in=v)
    return inst.get("x_counts")[0]


def test_codes_at_the_ends_and_the_middle(adc):
    inst = adc()  # bits 10, vref 5 V
    lsb = 5.0 / 1024
    assert convert(inst, 0.0) == 0
    assert convert(inst, -0.3) == 0  # below ground clamps
    assert convert(inst, 0.5 * lsb) == 0
    assert convert(inst, lsb) == 1  # the first transition, exactly
    assert convert(inst, 2.5) == 512  # mid-scale: 2^(N-1)
    assert convert(inst, 2.5 - 1e-9) == 511
    assert convert(inst, 5.0) == 1023  # at vref: 2^N clamps to 2^N - 1
    assert convert(inst, 5.0 * (1 - 2.0**-12)) == 1023  # just below vref
    assert convert(inst, 1023 * lsb) == 1023  # the last transition, exactly
    assert convert(inst, 1023 * lsb - 1e-9) == 1022
    assert convert(inst, 7.0) == 1023
    assert convert(inst, 1e308) == 1023  # huge values clamp, they do not overflow


@pytest.mark.parametrize("bits,vref", [(12, 3.3), (8, 1.1), (16, 2.048), (1, 5.0)])
def test_other_resolutions_and_references(adc, bits, vref):
    inst = adc(bits=bits, vref=vref)
    full = 2**bits
    for v in (0.0, vref / 3, vref / 2, 0.9 * vref, vref):
        want = min(max(math.floor(v * full / vref), 0), full - 1)
        assert convert(inst, v) == want, (bits, vref, v)


def test_all_three_channels_convert_on_their_own(adc):
    inst = adc(vx_in=1.0, vy_in=2.0, vz_in=3.0)
    assert inst.get(*COUNTS) == [math.floor(v * 1024 / 5) for v in (1.0, 2.0, 3.0)]


@pytest.mark.parametrize("count,axis", [(328, "X"), (327, "Y"), (406, "Z")])
def test_the_papers_counts_map_back_to_the_voltages_of_eq4(adc, count, axis):
    inst = adc()
    v_eq4 = count * 5.0 / (2**10 - 1)  # the paper's eq. 4 divides by 2^N - 1
    v_low = count * 5.0 / 2**10  # the ATmega convention: the lower edge of the code
    v_mid = (count + 0.5) * 5.0 / 2**10
    for v in (v_eq4, v_low, v_mid):
        assert convert(inst, v) == count, (axis, v)
    # and eq. 4's voltage lies inside the code's ATmega interval [c, c + 1) * vref / 2^N
    assert v_low <= v_eq4 < (count + 1) * 5.0 / 2**10


def test_noise_reproduces_the_shared_generator_draw_for_draw(adc):
    """At initialisation and then every step: x, y, z normals in that order, scaled by noise_lsb."""
    sigma, seed, v = 1.7, 12345, (1.2, 2.5, 3.9)
    inst = adc(noise_lsb=sigma, seed=seed, vx_in=v[0], vy_in=v[1], vz_in=v[2])
    g = Generator(seed)

    def expected():
        return [min(max(math.floor(vi * 1024 / 5.0 + sigma * g.normal()), 0), 1023) for vi in v]

    assert inst.get(*COUNTS) == expected()
    for _ in range(300):
        inst.step(0.01)
        assert inst.get(*COUNTS) == expected()
    # reading again draws nothing
    assert inst.get(*COUNTS) == inst.get(*COUNTS)


def test_noise_statistics_with_a_fixed_seed(adc):
    """E[floor(mu + s Z)] = mu - 1/2 (to e^(-2 pi^2 s^2)) and var = s^2 + 1/12 for s >> 1/(2 pi)."""
    sigma, n = 3.0, 4000
    mu = 512.5  # mid-code
    inst = adc(noise_lsb=sigma, seed=7, vx_in=mu * 5.0 / 1024, vy_in=2.0, vz_in=3.0)
    xs = []
    for _ in range(n):
        inst.step(0.01)
        xs.append(inst.get("x_counts")[0])
    sd = math.sqrt(sigma**2 + 1 / 12)
    assert statistics.fmean(xs) == pytest.approx(mu - 0.5, abs=5 * sd / math.sqrt(n))
    assert statistics.pstdev(xs) == pytest.approx(sd, rel=5 / math.sqrt(2 * n))


def test_no_noise_no_draws(adc):
    inst = adc(vx_in=1.234)
    seen = set()
    for _ in range(50):
        inst.step(0.01)
        seen.add(inst.get("x_counts")[0])
    assert seen == {math.floor(1.234 * 1024 / 5)}


def test_seeds_give_different_streams_and_the_same_seed_the_same(adc):
    def run(seed, name):
        inst = adc(name=name, noise_lsb=2.0, seed=seed, vx_in=2.5)
        out = []
        for _ in range(50):
            inst.step(0.01)
            out.append(inst.get("x_counts")[0])
        return out

    assert run(3, "a") == run(3, "b")
    assert run(3, "c") != run(4, "d")


def test_state_get_set_and_serialize(adc):
    inst = adc(noise_lsb=1.0, vx_in=1.0, vy_in=2.0, vz_in=3.0)
    for _ in range(7):
        inst.step(0.01)
    state, t = inst.get_state(), inst.time
    blob = inst.serialize(state)
    after = []
    for _ in range(5):
        inst.step(0.01)
        after.append(inst.get(*COUNTS))
    inst.set_state(inst.deserialize(blob))
    inst.time = t
    again = []
    for _ in range(5):
        inst.step(0.01)
        again.append(inst.get(*COUNTS))
    assert again == after
    inst.free_state(state)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("pin", ["vx_in", "vy_in", "vz_in"])
def test_non_finite_input_is_an_error_naming_it(adc, pin, bad):
    """Refused at the set call itself (issue 14; at the next step before)."""
    inst = adc()
    inst.step(0.01)
    with pytest.raises(FmuError) as e:
        inst.set(**{pin: bad})
    text = " ".join(e.value.messages)
    assert e.value.call == "fmi2SetReal" and e.value.status == "error"
    assert pin in text and "not finite" in text and repr(bad) in text


@pytest.mark.parametrize(
    "name,value,why",
    [("bits", 0, ">= 1 and <= 24"), ("bits", 25, ">= 1 and <= 24"), ("vref", 0.0, ">= 0.001"), ("vref", math.nan, "not finite"),
     ("noise_lsb", -0.1, ">= 0"), ("seed", -1, ">= 0"), ("vx_in", math.nan, "not finite")],
)
def test_bad_values_are_refused_at_initialisation(adc_fmu, name, value, why):
    with pytest.raises(FmuError) as e:
        Instance(adc_fmu, name="bad", start={name: value})
    text = " ".join(e.value.messages)
    # at the set call itself (issue 14; at exitInitializationMode before)
    assert e.value.call.startswith("fmi2Set") and name in text and why in text


def test_fixed_parameters_cannot_change_after_initialisation(adc):
    inst = adc()
    with pytest.raises(FmuError) as e:
        inst.set(bits=12)
    assert "bits is a fixed parameter" in " ".join(e.value.messages)
    inst = adc(name="tunable")
    inst.step(0.01)
    inst.set(vref=3.3)  # tunable
    inst.set(vx_in=3.3)
    inst.step(0.01)
    assert inst.get("x_counts")[0] == 1023


def test_description_is_valid_and_the_definition(adc_fmu):
    assert validate_fmu(str(adc_fmu)) == []
    md = read_model_description(str(adc_fmu))
    assert [v.name for v in md.modelVariables] == [v.name for v in ADC.variables]
    by = {v.name: v for v in md.modelVariables}
    for c in COUNTS:
        assert by[c].type == "Integer" and by[c].causality == "output" and by[c].variability == "discrete"
    for v in md.modelVariables:
        assert v.description, v.name
        if v.causality == "parameter":
            assert v.min is not None and v.max is not None, v.name
    assert by["vref"].unit == "V" and by["noise_lsb"].unit == "LSB"
    # outputs depend directly on their own channel's input (direct feedthrough)
    deps = {md.modelVariables.index(u.variable): [md.modelVariables.index(d) for d in u.dependencies] for u in md.outputs}
    for axis, c in zip("xyz", COUNTS):
        assert deps[ADC.vr(c)] == [ADC.vr(f"v{axis}_in")]
