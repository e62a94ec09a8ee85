"""The export tests need a C compiler; on CI (``SYMSUSP_REQUIRE_CC=1``, set by ``.ci/run``,
which installs gcc) a missing one fails them instead of skipping them."""

import pytest

from .compiler import compiler


@pytest.fixture
def c_compiler():
    return compiler()


@pytest.fixture(scope="session")
def controlled(tmp_path_factory):
    """The full-active car with its design inside: (model, FMU path, discrete controller)."""
    import symsusp
    from symsusp.export.fmu import build_fmu, discrete_controller

    compiler()
    model = symsusp.model("full-active")
    path = build_fmu(model, tmp_path_factory.mktemp("ctrl") / "loop.fmu", design="full-active")
    return model, path, discrete_controller(model, "full-active")
