"""symsusp.workers: SYMSUSP_JOBS read in one place, independent calls in forked processes
with their results in call order."""

import multiprocessing
import os

import pytest

from symsusp import workers
from symsusp.errors import SymsuspError

HAS_FORK = "fork" in multiprocessing.get_all_start_methods()


def _pid_and_square(x):
    return os.getpid(), x * x


def test_results_come_in_call_order_whatever_the_workers():
    calls = [(k,) for k in range(7)]
    serial = [r[1] for r in workers.map_forked(_pid_and_square, calls, workers=1)]
    forked = [r[1] for r in workers.map_forked(_pid_and_square, calls, workers=2)]
    assert serial == forked == [k * k for k in range(7)]


@pytest.mark.skipif(not HAS_FORK, reason="no fork start method on this platform")
def test_two_workers_run_the_calls_in_other_processes():
    pids = {r[0] for r in workers.map_forked(_pid_and_square, [(k,) for k in range(4)],
                                             workers=2)}
    assert os.getpid() not in pids


def test_one_worker_or_one_call_stays_in_this_process():
    assert {r[0] for r in workers.map_forked(_pid_and_square, [(1,), (2,)], workers=1)} == {
        os.getpid()}
    assert [r[0] for r in workers.map_forked(_pid_and_square, [(3,)], workers=2)] == [
        os.getpid()]


def test_an_error_in_a_worker_is_raised_here():
    with pytest.raises(ValueError, match="invalid literal"):
        list(workers.map_forked(int, [("1",), ("x",)], workers=2))


@pytest.mark.parametrize("value", ["0", "-1", "two", ""])
def test_bad_jobs_setting_is_a_clear_error(monkeypatch, value):
    monkeypatch.setenv("SYMSUSP_JOBS", value)
    with pytest.raises(SymsuspError, match=f"SYMSUSP_JOBS = '{value}' is not allowed"):
        workers.jobs()
    with pytest.raises(SymsuspError, match="SYMSUSP_JOBS"):  # before any work is done
        list(workers.map_forked(_pid_and_square, [(1,), (2,)]))
