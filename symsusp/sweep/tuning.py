"""The default designs' weight search on the sweep engine, from a committed spec.

``symsusp/data/tuning.toml`` declares, per stored design, the model, the fixed weight
fields, the start and the steps of the compass search of
:func:`symsusp.study.designs.tune`; :func:`tune_named` runs that search with the new
candidates of each step (up to six) evaluated as tasks on dask.distributed (or serially),
so ``symsusp synthesize --tune`` reproduces the records of ``symsusp/data/designs.json``
from the committed spec.  The search and its result do not depend on where the trials run
(each trial is a pure function of plain data, :func:`symsusp.study.designs.trial`).

Examples
--------
>>> entry = load_spec()["slow-active-lpf-effort"]
>>> entry["model"], entry["fixed"]
('slow-active', {'effort_corner_hz': 0.9231})
"""

from __future__ import annotations

import functools
import tomllib
from pathlib import Path

from ..errors import SymsuspError
from ..log import logger

__all__ = ["load_spec", "spec_file", "entry_for", "tune_named", "dask_batch"]

_FIELDS = ("model", "start_log10", "steps", "fixed")


def spec_file() -> Path:
    """The committed tuning spec, ``symsusp/data/tuning.toml``."""
    from .. import resources

    return resources.designs_file().with_name("tuning.toml")


@functools.lru_cache(maxsize=4)
def _load(path: str) -> dict:
    from ..design.genplant import WeightSpec

    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise SymsuspError(f"tuning spec {path!r} cannot be read: {exc}") from None
    out = {}
    for name, raw in data.get("designs", {}).items():
        where = f"{path}: designs.{name}"
        unknown = sorted(set(raw) - set(_FIELDS))
        if unknown:
            raise SymsuspError(f"{where}.{unknown[0]} is not allowed; fields: {', '.join(_FIELDS)}")
        start = raw.get("start_log10")
        if start is not None and not (isinstance(start, list) and len(start) == 3 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in start)):
            raise SymsuspError(f"{where}.start_log10 = {start!r} is not allowed; give "
                               "[effort, tyre, travel] exponents of 10")
        steps = raw.get("steps", [1.0, 0.5, 0.25])
        if not (isinstance(steps, list) and all(isinstance(v, (int, float)) and v > 0
                                                for v in steps)):
            raise SymsuspError(f"{where}.steps = {steps!r} is not allowed; give a list of "
                               "step sizes > 0 [decades]")
        fixed = dict(raw.get("fixed", {}))
        try:
            WeightSpec(tyre=1.0, travel=1.0, effort=1.0, **fixed)
        except (SymsuspError, TypeError) as exc:
            raise SymsuspError(f"{where}.fixed = {fixed!r} is not allowed: {exc}") from None
        out[name] = {"model": raw.get("model", name),
                     "start_log10": None if start is None else [float(v) for v in start],
                     "steps": [float(v) for v in steps], "fixed": fixed}
    return out


def load_spec(path: str | Path | None = None) -> dict:
    """``{design name: {"model", "start_log10", "steps", "fixed"}}`` of the tuning spec."""
    return {k: dict(v) for k, v in _load(str(spec_file() if path is None else path)).items()}


def entry_for(name: str, path: str | Path | None = None) -> dict:
    """The spec's entry of design ``name``; a model not listed gets its defaults."""
    spec = load_spec(path)
    if name in spec:
        return spec[name]
    return {"model": name, "start_log10": None, "steps": [1.0, 0.5, 0.25], "fixed": {}}


def dask_batch(client, retries: int = 2):
    """An ``evaluate_batch`` running each call as a dask task (deterministic keys: a trial
    asked for twice is computed once) and returning the results in order."""
    def run(function, arguments):
        futures = [client.submit(function, *a, retries=retries, pure=True) for a in arguments]
        return client.gather(futures)
    return run


def tune_named(name: str, params=None, *, serial: bool = False, scheduler: str | None = None,
               n_workers: int | None = None, client=None, path=None) -> dict:
    """Run the weight search of design ``name`` as the tuning spec declares it.

    ``serial`` runs the trials in this process; otherwise on dask: ``client``, or a
    scheduler at ``scheduler``, or a LocalCluster of ``n_workers`` single-threaded
    processes (default one per core) started and stopped here.
    """
    from ..study import designs

    entry = entry_for(name, path)
    kwargs = dict(start_log10=entry["start_log10"], steps=tuple(entry["steps"]),
                  fixed=entry["fixed"])
    if serial:
        return designs.tune(entry["model"], params, **kwargs)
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
        return designs.tune(entry["model"], params, evaluate_batch=dask_batch(client),
                            **kwargs)
    finally:
        for thing in own:
            thing.close()
