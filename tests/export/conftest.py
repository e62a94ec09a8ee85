"""The export tests need a C compiler; on CI (``SYMSUSP_REQUIRE_CC=1``, set by ``.ci/run``,
which installs gcc) a missing one fails them instead of skipping them."""

import pytest

from .compiler import compiler


@pytest.fixture
def c_compiler():
    return compiler()
