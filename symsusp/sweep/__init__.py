"""Design studies at scale: sweeps, Monte-Carlo samples and Pareto fronts.

* :mod:`.spec` -- the study spec (``SPEC.toml``): models, parameter ranges, weights, roads,
  speeds, objectives, constraints, sampling; points as pure functions of ``(spec, index)``.
* :mod:`.point` -- one point: certified synthesis, exact stationary metrics, effort, power,
  optionally the mu margin; a status and a reason instead of an exception.
* :mod:`.runner` -- the sweep on dask.distributed (or serially), results as Parquet,
  resumable by point id.
* :mod:`.pareto` -- the non-dominated set, its figures, its HTML page, design export.
* :mod:`.thesis` -- the thesis' per-cent tables and claims across a sweep's Pareto set.

Dask and pyarrow come with the ``[sweep]`` extra (``pip install -e ".[sweep]"``); without
them the commands say so.
"""

__all__ = ["spec", "point", "runner", "pareto", "thesis"]
