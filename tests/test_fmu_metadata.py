"""What importers read from the files (issue 14, item 9): DefaultExperiment's tolerance, SSP modes.

The FMI Library (2.4, the FMU Compliance Checker's) warned on every FMU that DefaultExperiment
had no tolerance; build/KyivBench.ssp and build/native/KyivBench.ssp were written with mode
0600 (tempfile.mkstemp), unreadable to other users.
"""
from __future__ import annotations

import stat
import zipfile
from xml.etree import ElementTree

import pytest

from fmu_src.models import MODELS
from harness import ssp_pack
from native_helpers import BUILD, native, pythonfmu


@pytest.mark.parametrize("build", ["pythonfmu", "native"])
@pytest.mark.parametrize("model", MODELS, ids=[m.identifier for m in MODELS])
def test_default_experiment_has_the_definitions_tolerance(build, model):
    path = (pythonfmu if build == "pythonfmu" else native)(model.identifier)
    with zipfile.ZipFile(path) as z:
        root = ElementTree.fromstring(z.read("modelDescription.xml"))
    de = root.find("DefaultExperiment")
    assert float(de.get("tolerance")) == model.definition.tolerance > 0


@pytest.mark.parametrize("ssp", ["KyivBench.ssp", "native/KyivBench.ssp"])
def test_the_built_ssps_are_readable_by_everyone(ssp):
    assert stat.S_IMODE((BUILD / ssp).stat().st_mode) == 0o644


def test_pack_writes_mode_0644(tmp_path):
    out = tmp_path / "Bench.ssp"
    names = {m.identifier: pythonfmu(m.identifier) for m in MODELS}
    ssp_pack.pack_ssp(names, out)
    assert stat.S_IMODE(out.stat().st_mode) == 0o644
