"""The one end-to-end reproduction of the test suite, shared by the tests that need it."""

from __future__ import annotations

import pytest

from symsusp import cli

#: Seed of the shared run (not the default 0, so a seed that is not passed through shows).
SEED = 3


@pytest.fixture(scope="session")
def quick_run(tmp_path_factory):
    """``symsusp reproduce --quick --seed 3`` into a fresh folder (about two minutes): the
    only end-to-end reproduction of the suite; tests that use it are marked ``slow``."""
    out = tmp_path_factory.mktemp("reproduce") / "out"
    assert cli.main(["-q", "reproduce", "--quick", "--seed", str(SEED), "--out", str(out)]) == 0
    return out
