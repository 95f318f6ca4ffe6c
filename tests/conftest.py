"""Shared fixtures: the FMUs that `python3 build.py build` put in build/."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from harness.fmu import BUILD, Instance, fmu_path  # noqa: E402

G_N = 9.80665


@pytest.fixture(scope="session")
def accelerometer_fmu() -> Path:
    return fmu_path("Accelerometer")


@pytest.fixture
def accelerometer(accelerometer_fmu):
    """A factory of Accelerometer instances, all closed at the end of the test."""
    made = []

    def make(name="accel", **start):
        inst = Instance(accelerometer_fmu, name=name, start=start)
        made.append(inst)
        return inst

    yield make
    for inst in made:
        inst.close()
