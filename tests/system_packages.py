"""Tests that need a Debian package: skip naming it, or fail where CI requires every package.

`.ci/run` sets ADXL_REQUIRE_SYSTEM_PACKAGES, so in CI a missing package is a failure, never a
silent skip; on a developer's machine without root the test skips and says what to install.
"""
from __future__ import annotations

import os
import shutil

import pytest

REQUIRED = bool(os.environ.get("ADXL_REQUIRE_SYSTEM_PACKAGES"))


def reason(package: str) -> str:
    """The skip reason every such test gives (conftest.py recognises it)."""
    return f"needs the Debian package {package} (apt-get install {package})"


def need(package: str, present: bool) -> None:
    """Inside a test or fixture: go on if `present`, else skip (fail when required)."""
    if present:
        return
    if REQUIRED:
        pytest.fail(reason(package) + ", which CI requires", pytrace=False)
    pytest.skip(reason(package))


def need_command(package: str, command: str) -> str:
    """The path of `command`, which `package` provides; skips (or fails) as `need` does."""
    path = shutil.which(command)
    need(package, path is not None)
    return path or ""


def mark(package: str, present: bool) -> pytest.MarkDecorator:
    """A skipif mark for a whole module or test; conftest.py turns it into a failure when required."""
    return pytest.mark.skipif(not present, reason=reason(package))
