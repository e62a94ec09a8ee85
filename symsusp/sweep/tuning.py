"""The designs' weight search on the sweep engine, as their declarations declare it.

A design declaration's ``[search]`` (:class:`symsusp.design.problem.Search`) gives the
start, the steps and the constraints of the compass search of
:func:`symsusp.study.designs.tune`; :func:`tune_named` runs that search with the new
candidates of each step (up to six) evaluated as tasks on dask.distributed (or serially),
so ``symsusp synthesize --tune`` reproduces the records of ``symsusp/data/designs.json``
from the built-in declarations.  The search and its result do not depend on where the
trials run (each trial is a pure function of plain data, :func:`symsusp.study.designs.trial`).

Examples
--------
>>> problem = search_problem("slow-active-lpf-effort")
>>> problem.model, problem.spec.effort_corner_hz, problem.search.start_log10
('slow-active', 0.9231, (1.0, 2.0, 1.0))
"""

from __future__ import annotations

from ..design import catalog
from ..design.problem import DesignProblem
from ..log import logger

__all__ = ["search_problem", "tune_named", "dask_batch"]


def search_problem(name: str, generated=None) -> DesignProblem:
    """The problem whose weights the search of ``name`` varies: the declaration ``name``,
    or, for a model without one, its default design."""
    known = catalog.designs(generated)
    if name in known:
        return known[name]
    from ..models.model import as_model

    return catalog.default_problem(as_model(name, generated))


def dask_batch(client, retries: int = 2):
    """An ``evaluate_batch`` running each call as a dask task (deterministic keys: a trial
    asked for twice is computed once) and returning the results in order."""
    def run(function, arguments):
        futures = [client.submit(function, *a, retries=retries, pure=True) for a in arguments]
        return client.gather(futures)
    return run


def tune_named(name: str, params=None, *, serial: bool = False, scheduler: str | None = None,
               n_workers: int | None = None, client=None, generated=None,
               steps=None) -> dict:
    """Run the weight search of design ``name`` as its declaration declares it.

    ``serial`` runs the trials in this process; otherwise on dask: ``client``, or a
    scheduler at ``scheduler``, or a LocalCluster of ``n_workers`` single-threaded
    processes (default one per core) started and stopped here.  ``steps`` replaces the
    declared steps (a shorter search).
    """
    from ..study import designs

    problem = search_problem(name, generated)
    if serial:
        return designs.tune(problem, params, steps=steps)
    from .runner import require

    require("dask", "distributed")
    from distributed import Client, LocalCluster

    own = []
    try:
        if client is None:
            if scheduler:
                client = Client(scheduler, timeout="10s")
            else:
                import os

                n = n_workers or os.cpu_count() or 1
                logger.info(f"tuning {name} on a dask LocalCluster of {n} workers")
                own.append(LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                        dashboard_address=None))
                client = Client(own[0])
            own.insert(0, client)
        return designs.tune(problem, params, evaluate_batch=dask_batch(client), steps=steps)
    finally:
        for thing in own:
            thing.close()
