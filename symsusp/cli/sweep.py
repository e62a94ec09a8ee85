"""CLI: ``symsusp sweep SPEC.toml --out RESULTS [--serial | --scheduler ADDRESS]``.

Evaluates every point of the spec (:mod:`symsusp.sweep.spec`) that ``RESULTS`` does not
hold yet and writes ``RESULTS/points.parquet`` (one row per point, :mod:`symsusp.sweep.runner`).
The spec and ``--out`` are checked before any work; a rerun skips the points already done.
By default a dask ``LocalCluster`` with one single-threaded worker process per core runs the
points; ``--scheduler`` uses an existing cluster; ``--serial`` runs without Dask.
"""

from __future__ import annotations

from .. import files
from .options import add_generated, integer_at_least


def configure(p, context) -> None:
    p.add_argument("spec", metavar="SPEC.toml", help="the study spec (see symsusp.sweep.spec)")
    p.add_argument("--out", metavar="RESULTS", default="out/sweep",
                   help="results folder (points.parquet inside; default out/sweep); a rerun "
                        "into the same folder resumes")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--serial", action="store_true",
                       help="evaluate in this process, without Dask")
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="address of an existing dask scheduler (e.g. tcp://host:8786); "
                            "default: a LocalCluster sized to this machine")
    p.add_argument("--workers", type=integer_at_least(1), default=None, metavar="N",
                   help="LocalCluster worker processes (default: one per core)")
    p.add_argument("--checkpoint", type=float, default=10.0, metavar="S",
                   help="checkpoint the new results at most every S seconds while points "
                        "arrive (default 10)")
    p.add_argument("--json", action="store_true", help="print the run summary as JSON")
    add_generated(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..sweep import runner
    from ..sweep import spec as spec_mod

    if args.scheduler is not None:
        runner.check_scheduler(args.scheduler)
    spec = spec_mod.load(args.spec, generated=args.generated)
    files.check_output_folder(args.out)
    runner.require("pyarrow", *(() if args.serial else ("dask", "distributed")))
    summary = runner.run(spec, args.out, serial=args.serial, scheduler=args.scheduler,
                         n_workers=args.workers, checkpoint=args.checkpoint)
    if args.json:
        print(files.dumps_json(summary), end="")
    else:
        statuses = ", ".join(f"{k} {v}" for k, v in sorted(summary["statuses"].items()))
        print(f"{summary['total']} points ({summary['skipped']} already done, "
              f"{summary['computed']} computed in {summary['seconds']:.1f} s): {statuses}; "
              f"results in {summary['path']}")
    return 0
