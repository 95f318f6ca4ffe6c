"""Helpers of the FMI 3.0 tests: where the FMI 3.0 FMUs are, and FMI 2.0 words in FMI 3.0's names.

The FMI 3.0 FMUs are driven by harness.fmu.Instance, the same class (and code path)
as the FMI 2.0 ones: it reads the FMI version from modelDescription.xml.
"""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "build"
MODELS = ("Accelerometer", "GravitySource", "ArduinoADC")
PLATFORMS = ("x86_64-linux", "aarch64-linux", "x86_64-windows", "x86_64-darwin", "aarch64-darwin")


def fmi3(model: str) -> Path:
    path = BUILD / "fmi3" / f"{model}.fmu"
    assert path.exists(), f"{path} is missing: run `python3 build.py build`"
    return path


# FMI 2.0 call -> the FMI 3.0 call that does its work
CALLS = {
    "fmi2SetupExperiment": "fmi3EnterInitializationMode",
    "fmi2GetReal": "fmi3GetFloat64", "fmi2SetReal": "fmi3SetFloat64",
    "fmi2GetInteger": "fmi3GetInt32", "fmi2SetInteger": "fmi3SetInt32",
    "fmi2GetFMUstate": "fmi3GetFMUState", "fmi2SetFMUstate": "fmi3SetFMUState",
    "fmi2FreeFMUstate": "fmi3FreeFMUState", "fmi2SerializedFMUstateSize": "fmi3SerializedFMUStateSize",
    "fmi2SerializeFMUstate": "fmi3SerializeFMUState", "fmi2DeSerializeFMUstate": "fmi3DeserializeFMUState",
    "fmi2Instantiate": "fmi3InstantiateCoSimulation",
}
TYPES = {"Real": "Float64", "Integer": "Int32"}


def in_fmi3_words(message: str) -> str:
    """An FMI 2.0 FMU's message as its FMI 3.0 sibling says it: the same sentence, FMI 3.0's call and type names."""
    text = re.sub(r"\bfmi2[A-Za-z]+\b", lambda m: CALLS.get(m.group(0), "fmi3" + m.group(0)[4:]), message)
    text = re.sub(r"\b(get|set)(Real|Integer)\b", lambda m: m.group(1) + TYPES[m.group(2)], text)
    return re.sub(r"\b(is|not) (Real|Integer)\b", lambda m: f"{m.group(1)} {TYPES[m.group(2)]}", text)


# ---- until harness/fmu.py reads FMI 3.0 itself (after the harness restructure) -----------------
from fmpy.fmi3 import FMU3Slave  # noqa: E402

from harness.fmu import FmuError, Instance, SavedState, _description, _unzipped  # noqa: E402,F401

KINDS = {"Float64": float, "Int32": int, "Boolean": bool}


class Instance3(Instance):
    """harness.fmu.Instance over an FMI 3.0 FMU (fmpy's FMU3Slave)."""

    def __init__(self, path, name="instance", start=None, logging=False, start_time=0.0):
        path = str(Path(path).resolve())
        self.path = path
        self.md = _description(path)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.messages = []
        self.time = start_time
        self._slave = FMU3Slave(guid=self.md.guid, unzipDirectory=_unzipped(path),
                                modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self._open = False
        self._call("fmi3InstantiateCoSimulation", self._slave.instantiate, loggingOn=logging, logMessage=self._log3)
        self._open = True
        self._call("fmi3EnterInitializationMode", self._slave.enterInitializationMode, startTime=start_time)
        if start:
            self.set(**start)
        self._call("fmi3ExitInitializationMode", self._slave.exitInitializationMode)

    def _log3(self, env, status, category, message):
        self.messages.append(message.decode("utf-8", "replace") if message else "")

    def set(self, **values):
        groups = {}
        for name, value in values.items():
            kind = self.variables[name].type
            groups.setdefault(kind, ([], []))
            groups[kind][0].append(self.vr(name))
            groups[kind][1].append(KINDS[kind](value))
        for kind, (vrs, vals) in groups.items():
            self._call(f"fmi3Set{kind}", getattr(self._slave, f"set{kind}"), vrs, vals)

    def get(self, *names):
        out = [None] * len(names)
        groups = {}
        for i, name in enumerate(names):
            groups.setdefault(self.variables[name].type, []).append((i, self.vr(name)))
        for kind, items in groups.items():
            got = self._call(f"fmi3Get{kind}", getattr(self._slave, f"get{kind}"), [vr for _, vr in items])
            for (i, _), value in zip(items, got):
                out[i] = value
        return out

    def step(self, h):
        self._call("fmi3DoStep", self._slave.doStep, self.time, h)
        self.time += h

    def get_state(self):
        return SavedState(self._call("fmi3GetFMUState", self._slave.getFMUState), self.time)

    def set_state(self, state):
        self._call("fmi3SetFMUState", self._slave.setFMUState, state.handle)
        if state.time is not None:
            self.time = state.time

    def free_state(self, state):
        self._call("fmi3FreeFMUState", self._slave.freeFMUState, state.handle)

    def serialize(self, state):
        return bytes(self._call("fmi3SerializeFMUState", self._slave.serializeFMUState, state.handle))

    def deserialize(self, data):
        return SavedState(self._call("fmi3DeserializeFMUState", self._slave.deserializeFMUState, bytes(data)), None)
