"""GravitySource.fmu: GRS 1980 normal gravity, orientations, vibration, state, errors, description."""
from __future__ import annotations

import math
import zipfile
import xml.etree.ElementTree as ET

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmu_src.gravity.definition import GRAVITY
from fmu_src.gravity.model import sincos_deg
from harness import orientations, presets
from harness.fmu import FmuError, Instance

GRS80 = dict(gamma_equator=9.780327, beta1=0.0053024, beta2=5.8e-6, free_air_gradient=3.086e-6)


def formula(lat, h, gamma_equator, beta1, beta2, free_air_gradient):
    """The normal gravity formula written out independently (radians, math.sin)."""
    phi = math.radians(lat)
    return gamma_equator * (1 + beta1 * math.sin(phi) ** 2 - beta2 * math.sin(2 * phi) ** 2) - free_air_gradient * h


def test_the_papers_preset_gives_9_8106(gravity):
    p = presets.load("Kyiv_paper").values
    g = gravity(**p).get("g_local")[0]
    assert abs(g - 9.8106) < 1e-4  # the paper's result, to its 4 decimals
    assert g == pytest.approx(formula(p["latitude"], p["height"], *(p[k] for k in GRS80)), abs=1e-12)


def test_equator_and_pole_of_grs1980(gravity):
    assert gravity(latitude=0.0).get("g_local")[0] == pytest.approx(9.780327, abs=1e-12)
    pole = 9.780327 * (1 + 0.0053024)  # sin^2(90) = 1, sin^2(180) = 0
    for lat in (90.0, -90.0):
        g = gravity(name=f"pole{lat}", latitude=lat).get("g_local")[0]
        assert g == pytest.approx(pole, abs=1e-12)
        assert abs(g - 9.832186) < 1e-6


@pytest.mark.parametrize("height", [179.0, 1000.0, 8848.0, -400.0])
def test_free_air_term(gravity, height):
    g0 = gravity(name="h0", latitude=50.45, height=0.0).get("g_local")[0]
    gh = gravity(name="h", latitude=50.45, height=height).get("g_local")[0]
    assert gh - g0 == pytest.approx(-3.086e-6 * height, rel=1e-9, abs=1e-13)


@pytest.mark.parametrize("lat", [-63.2, 12.5, 50.45, 77.0])
def test_normal_gravity_matches_the_formula(gravity, lat):
    g = gravity(latitude=lat, height=250.0).get("g_local")[0]
    assert g == pytest.approx(formula(lat, 250.0, **GRS80), abs=1e-12)


@pytest.mark.parametrize("name", orientations.NAMES)
def test_each_named_orientation_reads_plus_or_minus_g_on_its_axis(gravity, name):
    inst = gravity(**presets.load("Kyiv").values, **orientations.angles(name))
    ax, ay, az, g = inst.get("ax", "ay", "az", "g_local")
    axis, sign = orientations.UP_AXIS[name]
    f = (ax, ay, az)
    assert f[axis] == pytest.approx(sign * g, rel=1e-15)
    for i in range(3):
        if i != axis:
            assert abs(f[i]) < 1e-12 * g, (name, f)
    assert f == pytest.approx(orientations.expected_force(name, g), abs=1e-12)


def test_unknown_orientation_lists_the_known_ones():
    from harness.errors import UserError

    with pytest.raises(UserError) as e:
        orientations.angles("upside-down")
    assert all(n in str(e.value) for n in orientations.NAMES)


@pytest.mark.parametrize("roll,pitch,yaw", [(30.0, 20.0, 0.0), (-75.0, 10.0, 45.0), (10.0, -140.0, -170.0)])
def test_general_orientation_is_the_rotated_vertical(gravity, roll, pitch, yaw):
    inst = gravity(roll=roll, pitch=pitch, yaw=yaw)
    ax, ay, az, g = inst.get("ax", "ay", "az", "g_local")
    # R = Rz(yaw) Ry(pitch) Rx(roll) maps sensor to world; the sensor sees R^T (0, 0, g)
    r, p = math.radians(roll), math.radians(pitch)
    expected = (-g * math.sin(p), g * math.cos(p) * math.sin(r), g * math.cos(p) * math.cos(r))
    assert (ax, ay, az) == pytest.approx(expected, abs=1e-12)
    assert math.sqrt(ax * ax + ay * ay + az * az) == pytest.approx(g, rel=1e-14)


def test_yaw_does_not_change_the_static_reading(gravity):
    a = gravity(name="a", roll=12.0, pitch=-33.0, yaw=0.0).get("ax", "ay", "az")
    b = gravity(name="b", roll=12.0, pitch=-33.0, yaw=77.0).get("ax", "ay", "az")
    assert a == b


def test_sincos_deg_is_exact_at_quadrants_and_libm_elsewhere():
    for d, want in [(0.0, (0.0, 1.0)), (90.0, (1.0, 0.0)), (180.0, (0.0, -1.0)), (-90.0, (-1.0, 0.0)),
                    (270.0, (-1.0, 0.0)), (-270.0, (1.0, 0.0)), (360.0, (0.0, 1.0)), (-180.0, (0.0, -1.0))]:
        assert sincos_deg(d) == want, d
    assert sincos_deg(50.45) == (math.sin(50.45 * (math.pi / 180.0)), math.cos(50.45 * (math.pi / 180.0)))


def test_vibration_is_a_sine_along_the_sensor_axes(gravity):
    h, f = 0.001, 7.0
    inst = gravity(vibration_amplitude_x=2.0, vibration_amplitude_y=-0.5, vibration_amplitude_z=1.0, vibration_frequency=f)
    g = inst.get("g_local")[0]
    t = 0.0
    assert inst.get("ax", "ay", "az") == pytest.approx((0.0, 0.0, g), abs=1e-15)  # sin(0) = 0
    for _ in range(60):
        inst.step(h)
        t += h
        s = math.sin(2 * math.pi * f * t)
        assert inst.get("ax", "ay", "az") == pytest.approx((2.0 * s, -0.5 * s, g + s), abs=1e-12)


def test_parameters_are_tunable_between_steps(gravity):
    inst = gravity()
    inst.step(0.01)
    inst.set(pitch=90.0)
    inst.step(0.01)
    ax, ay, az, g = inst.get("ax", "ay", "az", "g_local")
    assert (ax, ay, az) == pytest.approx((-g, 0.0, 0.0), abs=1e-12)


def test_state_get_set_and_serialize(gravity):
    inst = gravity(vibration_amplitude_z=1.0, vibration_frequency=3.0)
    for _ in range(5):
        inst.step(0.01)
    state, t = inst.get_state(), inst.time
    blob = inst.serialize(state)
    inst.step(0.01)
    first = inst.get("ax", "ay", "az")
    inst.set(vibration_frequency=11.0)  # the restore must also bring back the parameters
    inst.set_state(inst.deserialize(blob))
    inst.time = t  # the host's communication point goes back with the state (Instance does not track it)
    inst.step(0.01)
    assert inst.get("ax", "ay", "az") == first
    inst.free_state(state)


@pytest.mark.parametrize(
    "name,value,why",
    [("latitude", 90.5, ">= -90 and <= 90"), ("latitude", math.nan, "not finite"), ("height", 2e5, "<= 100000"),
     ("roll", 400.0, "<= 360"), ("gamma_equator", -0.1, ">= 0"), ("vibration_frequency", -1.0, ">= 0"),
     ("vibration_amplitude_y", math.inf, "not finite")],
)
def test_bad_values_are_refused_naming_the_variable(gravity_fmu, name, value, why):
    with pytest.raises(FmuError) as e:
        Instance(gravity_fmu, name="bad", start={name: value})
    text = " ".join(e.value.messages)
    assert e.value.status == "error" and name in text and why in text
    inst = Instance(gravity_fmu, name="ok")
    try:
        inst.set(**{name: value})  # tunable: refused at set time after initialisation, value kept
        raise AssertionError("the set should have failed")
    except FmuError as e2:
        assert name in " ".join(e2.messages)
    finally:
        inst.close()


def test_description_is_valid_and_the_definition(gravity_fmu):
    assert validate_fmu(str(gravity_fmu)) == []
    md = read_model_description(str(gravity_fmu))
    assert [v.name for v in md.modelVariables] == [v.name for v in GRAVITY.variables]
    for sv, var in zip(md.modelVariables, GRAVITY.variables):
        assert sv.description and sv.unit == var.unit and sv.causality == var.causality
        if var.causality == "parameter":
            assert sv.min is not None and sv.max is not None, var.name
    with zipfile.ZipFile(gravity_fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    units = {u.get("name") for u in root.iter("Unit")}
    assert {"m/s2", "deg", "m", "1/s2", "Hz", "1"} <= units
    assert {v.name for v in md.modelVariables if v.causality == "output"} == {"ax", "ay", "az", "g_local"}
