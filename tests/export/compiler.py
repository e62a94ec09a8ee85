"""The C compiler of the export tests (see conftest.py)."""

import os
import shutil

import pytest


def compiler():
    """The C compiler the exporter would use, or skip (fail on CI) saying why."""
    found = shutil.which(os.environ.get("CC") or "cc") or shutil.which("gcc")
    if found:
        return found
    message = "no C compiler on this machine (apt-get install gcc)"
    if os.environ.get("SYMSUSP_REQUIRE_CC"):
        pytest.fail(message + "; SYMSUSP_REQUIRE_CC is set, so the test must run")
    pytest.skip(message)

