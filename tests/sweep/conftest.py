"""Tiny sweep specs on the cheapest model (quarter-car-active: one SB10AD solve ~15 ms)."""

import pytest

TINY = {
    "name": "tiny",
    "models": ["quarter-car-active"],
    "seed": 7,
    "roads": ["smooth", "rough"],
    "objectives": ["comfort", "tyre", "travel", "power"],
    "sampling": {"method": "lhs", "samples": 5},
    "parameters": {"m_s": {"min": 450.0, "max": 650.0}},
    "weights": {"effort": {"log10": [-4.0, -2.0]}, "tyre": {"log10": [1.0, 3.0]}},
    "constraints": {"command": {"max": 1.0}},
}


@pytest.fixture
def tiny():
    from symsusp.sweep.spec import from_mapping

    return from_mapping(TINY)


@pytest.fixture(scope="session")
def serial_run(tmp_path_factory):
    """The tiny sweep run serially once: ``(spec, folder, summary, rows, info)``."""
    from symsusp.sweep import runner
    from symsusp.sweep.spec import from_mapping

    spec = from_mapping(TINY)
    out = tmp_path_factory.mktemp("serial")
    summary = runner.run(spec, out, serial=True)
    rows, info = runner.read_rows(out)
    return spec, out, summary, rows, info


@pytest.fixture(scope="session")
def cluster():
    """One LocalCluster of 2 single-threaded worker processes for the slow tests (its start
    and the workers' first imports cost most of a small test's time on this machine)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as c:
        yield c


@pytest.fixture
def client(cluster):
    from distributed import Client

    with Client(cluster) as c:
        yield c
