"""Shared fixtures: the FMUs that `python3 build.py build` put in build/."""
from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from harness.fmu import Instance, fmu_path  # noqa: E402  (after sys.path has this checkout)


def _instances(path: Path, default_name: str):
    """A factory of instances of one FMU, all closed when the test ends."""
    made = []

    def make(name=default_name, **start):
        inst = Instance(path, name=name, start=start)
        made.append(inst)
        return inst

    yield make
    for inst in made:
        inst.close()


@pytest.fixture(scope="session")
def accelerometer_fmu() -> Path:
    return fmu_path("Accelerometer")


@pytest.fixture(scope="session")
def gravity_fmu() -> Path:
    return fmu_path("GravitySource")


@pytest.fixture(scope="session")
def adc_fmu() -> Path:
    return fmu_path("ArduinoADC")


@pytest.fixture
def accelerometer(accelerometer_fmu):
    yield from _instances(accelerometer_fmu, "accel")


@pytest.fixture
def gravity(gravity_fmu):
    yield from _instances(gravity_fmu, "gravity")


@pytest.fixture
def adc(adc_fmu):
    yield from _instances(adc_fmu, "adc")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Where CI requires every Debian package (tests/system_packages.py), a skip for one fails."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and os.environ.get("ADXL_REQUIRE_SYSTEM_PACKAGES") and "needs the Debian package" in str(report.longrepr):
        report.outcome = "failed"
