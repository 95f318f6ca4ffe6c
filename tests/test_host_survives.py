"""Calls that crashed the host or read foreign memory now answer fmi2Error (issue 14, items 4 and 7).

Each case runs in a child process, so that a crash (SIGSEGV, SIGABRT) is a failed test, not a
dead test run: a NULL instanceName (SIGABRT inside pythonfmu before), a native FMU state handle
given to the pythonfmu FMU's fmi2SetFMUstate (SIGSEGV in its guard before), and a handle of
another model given to a native FMU (accepted before: it read 712 bytes past a GravitySource
state and ran with channels = 0 and NaN outputs).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from native_helpers import ROOT

CHILD = r'''
import ctypes, json, sys
sys.path[:0] = [sys.argv[1], sys.argv[1] + "/tests"]
from native_helpers import Raw, native, pythonfmu
case = json.loads(sys.argv[2])
paths = {"pythonfmu": pythonfmu, "native": native}
if case["kind"] == "null_name":
    r = Raw(paths[case["build"]](case["model"]), "null")
    s = r.slave
    import pathlib
    uri = pathlib.Path(s.unzipDirectory, "resources").as_uri().encode()
    c = s.fmi2Instantiate(None, 1, r.md.guid.encode(), uri, ctypes.byref(r.callbacks), 0, 0)
    print(json.dumps({"null": not c, "messages": r.messages}))
    r.free()
else:
    src = Raw(paths[case["src_build"]](case["src_model"]), "source")
    dst = Raw(paths[case["build"]](case["model"]), "target")
    for r in (src, dst):
        r.call("setupExperiment", None, 0.0); r.call("enterInitializationMode"); r.call("exitInitializationMode")
    foreign = src.slave.getFMUstate()
    good = dst.slave.getFMUstate()
    ok, _, messages = dst.call("setFMUstate", foreign)
    restored, _, _ = dst.call("setFMUstate", good)
    stepped, _, _ = dst.call("doStep", 0.0, 0.001)
    out = dst.call("getReal", [dst.vr[n] for n in case["outputs"]])[1]
    freed, _, free_messages = dst.call("freeFMUstate", foreign)  # not its state: left alone
    still, _, _ = src.call("setFMUstate", foreign)  # so its owner can still use it
    print(json.dumps({"ok": ok, "messages": messages, "restored": restored, "stepped": stepped, "out": out,
                      "freed": freed, "free_messages": free_messages, "still": still}))
'''


def _child(case: dict) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run([sys.executable, "-c", CHILD, str(ROOT), json.dumps(case)], capture_output=True, text=True,
                       timeout=120, env=env)
    assert p.returncode == 0, f"the host died (exit {p.returncode}): {p.stderr[-2000:]}"
    return json.loads(p.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("build", ["pythonfmu", "native"])
def test_null_instance_name_is_refused_without_a_crash(build):
    got = _child({"kind": "null_name", "build": build, "model": "Accelerometer"})
    assert got["null"], "fmi2Instantiate(NULL name) must return NULL"
    assert any("instanceName is NULL" in m for m in got["messages"])


ACCEL = ["az_out", "vz_out"]
FOREIGN = [  # (target build, target model, source build, source model)
    ("pythonfmu", "Accelerometer", "native", "Accelerometer"),
    ("pythonfmu", "Accelerometer", "native", "GravitySource"),
    ("pythonfmu", "Accelerometer", "pythonfmu", "GravitySource"),
    ("native", "Accelerometer", "native", "GravitySource"),
    ("native", "Accelerometer", "pythonfmu", "Accelerometer"),
    ("native", "ArduinoADC", "native", "Accelerometer"),
]


@pytest.mark.parametrize("build,model,src_build,src_model", FOREIGN)
def test_a_state_handle_of_another_fmu_is_refused(build, model, src_build, src_model):
    outputs = ACCEL if model == "Accelerometer" else []
    got = _child({"kind": "foreign", "build": build, "model": model, "src_build": src_build, "src_model": src_model,
                  "outputs": outputs})
    assert not got["ok"], "another FMU's state was accepted"
    assert got["messages"] and "no state of this FMU given" in got["messages"][0]
    assert got["restored"] and got["stepped"]  # its own state brings it back from the error state
    assert all(abs(v) < 10 for v in got["out"])  # finite, sane outputs (NaN fails this too)
    assert not got["freed"] and "not a state of this FMU (left alone)" in got["free_messages"][0]
    assert got["still"]
