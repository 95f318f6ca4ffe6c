"""Both builds answer alike after an error, at instantiation too (issue 14, item 8).

After fmi2Error from GetDirectionalDerivative, CancelStep, GetStatus, SetFMUstate(NULL) or
SerializedFMUstateSize(NULL) the native instance was in the error state and the pythonfmu one
was not; the pythonfmu FMU accepted a wrong or NULL GUID where the native one refuses; and its
ModelExchange refusal logged the literal text "%s".
"""
from __future__ import annotations

import ctypes
import pathlib

import pytest

from native_helpers import Raw, native, pythonfmu

BUILDS = {"pythonfmu": pythonfmu, "native": native}
c_void_p, c_size_t, c_double, c_int = ctypes.c_void_p, ctypes.c_size_t, ctypes.c_double, ctypes.c_int

# the call and its arguments after the component, as raw ctypes values
CALLS = {
    "fmi2GetDirectionalDerivative": lambda: (None, c_size_t(0), None, c_size_t(0), None, None),
    "fmi2CancelStep": lambda: (),
    "fmi2GetStatus": lambda: (c_int(0), ctypes.byref(c_int())),
    "fmi2SetFMUstate": lambda: (None,),
    "fmi2SerializedFMUstateSize": lambda: (None, ctypes.byref(c_size_t())),
    "fmi2GetIntegerStatus": lambda: (c_int(0), ctypes.byref(c_int())),
    "fmi2SetRealInputDerivatives": lambda: (None, c_size_t(0), None, None),
}


def _after(build: str, call: str):
    r = Raw(BUILDS[build]("Accelerometer"), "e")
    for step in (("setupExperiment", None, 0.0), ("enterInitializationMode",), ("exitInitializationMode",)):
        assert r.call(*step)[0]
    fn = getattr(r.slave.dll, call)
    fn.restype = c_int
    before = len(r.messages)
    status = fn(c_void_p(r.slave.component), *CALLS[call]())
    said = r.messages[before:]
    ok, _, next_messages = r.call("doStep", 0.0, 0.001)  # refused in the error state
    r.free()
    return status, said, ok, next_messages


@pytest.mark.parametrize("call", list(CALLS))
def test_every_error_leaves_both_builds_in_the_error_state(call):
    got = {build: _after(build, call) for build in BUILDS}
    assert got["pythonfmu"] == got["native"]
    status, said, ok, next_messages = got["native"]
    assert status == 3 and said
    assert not ok and next_messages == ["fmi2DoStep is not allowed in state error (after an fmi2Error: "
                                        "reset, restore a state or free the instance)"]


def _instantiate(build: str, guid, kind: int = 1):
    """fmi2Instantiate with the given GUID (bytes or None) and fmuType: (NULL returned, messages)."""
    r = Raw(BUILDS[build]("Accelerometer"), "g")
    uri = pathlib.Path(r.slave.unzipDirectory, "resources").as_uri().encode()
    r.messages.clear()
    c = r.slave.fmi2Instantiate(b"g2", kind, guid, uri, ctypes.byref(r.callbacks), 0, 0)
    if c:
        r.slave.fmi2FreeInstance(c)
    messages = list(r.messages)
    r.free()
    return not c, messages


@pytest.mark.parametrize("guid", [b"{00000000-0000-0000-0000-000000000000}", None, b""])
def test_a_wrong_or_null_guid_is_refused_by_both_builds(guid):
    got = {build: _instantiate(build, guid) for build in BUILDS}
    assert got["pythonfmu"] == got["native"]
    refused, messages = got["pythonfmu"]
    assert refused and len(messages) == 1 and "the GUID given is not this FMU's {" in messages[0]


def test_the_model_exchange_refusal_reads_the_same_and_has_no_format_left():
    got = {build: _instantiate(build, None, kind=0) for build in BUILDS}
    assert got["pythonfmu"] == got["native"]
    refused, messages = got["pythonfmu"]
    assert refused and messages == ["this FMU supports co-simulation only (fmuType must be fmi2CoSimulation)"]
