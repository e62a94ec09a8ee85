"""The worker pool of ``symsusp reproduce``: the same numbers in a worker as here, errors
named, loops and parameters carried across processes unchanged."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from symsusp.errors import SymsuspError
from symsusp.models.params import VehicleParams
from symsusp.study import evaluation, margins, parallel

#: A small grid around the passive car's wheel-hop peak (the module example of
#: symsusp.robustness): enough to find the peak, cheap enough for the fast suite.
OMEGA = np.linspace(80.0, 90.0, 6)


def test_parameters_pickle_by_value():
    p = VehicleParams(M_b=900.0)
    q = pickle.loads(pickle.dumps(p))
    assert q == p and q.M_b == 900.0 and q.family is p.family
    assert dict(q.uncertainty) == dict(p.uncertainty) and dict(q.noise) == dict(p.noise)


def test_a_packed_loop_is_the_same_loop():
    loop = evaluation.default_loop("slow-active")
    back = parallel.unpack_loop(pickle.loads(pickle.dumps(parallel.pack_loop(loop))))
    for name in ("A", "B", "C", "D"):
        assert np.array_equal(getattr(back, name), getattr(loop, name)), name
    assert list(back.input_labels) == list(loop.input_labels)
    assert list(back.output_labels) == list(loop.output_labels)
    assert back.model.name == loop.model.name and back.parameters == loop.parameters
    assert parallel.unpack_loop(parallel.pack_loop(evaluation.default_loop("passive"))).K is None


# worker processes import numpy, scipy, slycot and control first (seconds on a loaded
# machine): the tests that start them are slow ones
@pytest.mark.parametrize("workers", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_results_in_submission_order_and_errors_named(workers):
    with parallel.Pool(workers) as pool:
        tasks = [pool.submit(f"task {i}", divmod, 7 * i, 3) for i in range(4)]
        failing = pool.submit("stage x, model y", math.sqrt, -1.0)
        refused = pool.submit("stage z", evaluation.mc_seeds, 0, 1)
        assert [t.result() for t in tasks] == [divmod(7 * i, 3) for i in range(4)]
        with pytest.raises(SymsuspError, match=r"^stage x, model y failed with ValueError"):
            failing.result()
        with pytest.raises(SymsuspError, match=r"^stage z: n = 1 seeds is not allowed"):
            refused.result()
        assert all(t.cpu is not None and t.cpu >= 0 for t in tasks)


@pytest.mark.slow
def test_a_part_in_a_worker_gives_the_numbers_of_this_process():
    model, params, design, loop = margins.setup("passive")
    here = margins.run_part("parametric", model, loop, design, omega=OMEGA, samples=50)
    with parallel.Pool(2) as pool:
        there = pool.submit("passive", margins.run_part_packed, "parametric",
                            parallel.pack_loop(loop), None, None, omega=OMEGA,
                            samples=50).result()
    assert pickle.dumps(there) == pickle.dumps(here)  # bit for bit
    assert here["margin"] == pytest.approx(2.01, abs=0.01)  # the module example's margin


@pytest.mark.parametrize("value", ["0", "-1", "two", ""])
def test_a_bad_job_count_is_refused(monkeypatch, value):
    monkeypatch.setenv("SYMSUSP_JOBS", value)
    with pytest.raises(SymsuspError, match=f"SYMSUSP_JOBS = '{value}' is not allowed"):
        parallel.jobs()
    monkeypatch.setenv("SYMSUSP_JOBS", "3")
    assert parallel.jobs() == 3
