"""Instantiating and freeing an FMU 1000 times leaves the process's memory flat (issue 14, item 6).

pythonfmu 0.7.0 re-runs the FMU's entry script at every fmi2Instantiate and leaked, per
instance, the new slave class the script defined and the bookkeeping of its base classes:
about 4.4 MB over 1000 cycles.  The entry script now defines no class
(fmu_src/common/pythonfmu_entry.py).  Measured on the resident set size of a fresh process
(so the test run's own allocations do not count), after 100 cycles of warm-up, for the
pythonfmu FMUs and (as a reference) the native ones.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from fmu_src.models import MODELS
from native_helpers import ROOT, native, pythonfmu

CYCLES = 2000  # twice the 1000, for the same 1 MB: the allocator's one step of about 0.5 MB
LIMIT_KB = 1024  # (once, then flat for 10 000 cycles, measured) fits, a leak of 0.5 kB per cycle does not

CHILD = r'''
import ctypes, json, pathlib, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

def rss_kb():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))

out = {}
for path in sys.argv[2:]:
    md = read_model_description(path)
    unzipped = extract(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda *a: None)
    cb.allocateMemory, cb.freeMemory = defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory
    uri = pathlib.Path(unzipped, "resources").as_uri().encode()
    def cycle():
        c = s.fmi2Instantiate(b"x", 1, md.guid.encode(), uri, ctypes.byref(cb), 0, 0)
        assert c, "fmi2Instantiate failed"
        s.fmi2FreeInstance(c)
    for _ in range(100):
        cycle()
    before = rss_kb()
    for _ in range(int(sys.argv[1])):
        cycle()
    out[path] = rss_kb() - before
print(json.dumps(out))
'''


@pytest.mark.parametrize("build", ["pythonfmu", "native"])
def test_instantiate_and_free_leave_memory_flat(build):
    paths = [str((pythonfmu if build == "pythonfmu" else native)(m.identifier)) for m in MODELS]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run([sys.executable, "-c", CHILD, str(CYCLES), *paths], capture_output=True, text=True, timeout=300,
                       env=env)
    assert p.returncode == 0, p.stderr[-2000:]
    growth = json.loads(p.stdout.strip().splitlines()[-1])
    print(f"RSS growth over {CYCLES} instantiate/free cycles (kB): {growth}")
    for path, kb in growth.items():
        assert kb < LIMIT_KB, f"{path}: {kb} kB over {CYCLES} cycles"
