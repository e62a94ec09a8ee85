"""Benchmark: sweep throughput serial vs a dask LocalCluster, per-point cost, task overhead.

Run on demand (not a test); every number is measured in this run, ratios are against the
serial run of the same spec in the same run:

* points/s of a Latin-hypercube sweep of ``quarter-car-active`` run serially (in this
  process, no Dask) and on a ``LocalCluster`` of ``--workers`` single-threaded processes
  (the cluster's start and the workers' first imports are timed apart, then excluded);
* the per-point cost split (synthesis, stationary metrics, mu margin) from the rows;
* the client-side cost of enumerating points (ids) per point;
* the scheduler's overhead per task: ``--noop`` no-op tasks submitted and collected with
  ``as_completed`` exactly as the runner does, per task.

    python benchmarks/bench_sweep.py [--points 16] [--workers 2] [--noop 2000]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path


def _noop(x):
    return x


def _warm():
    import symsusp.study.designs  # noqa: F401
    import symsusp.sweep.point  # noqa: F401  (the imports a worker pays once)

    return True


def spec_of(points: int, mu: bool):
    from symsusp.sweep.spec import from_mapping

    return from_mapping({
        "name": "bench", "models": ["quarter-car-active"], "seed": 11,
        "roads": ["smooth", "rough"], "defaults": False,
        "objectives": ["comfort", "tyre", "travel", "power"] + (["mu_margin"] if mu else []),
        "sampling": {"method": "lhs", "samples": points},
        "parameters": {"m_s": {"min": 450.0, "max": 650.0}},
        "weights": {"effort": {"log10": [-4.0, -2.0]}, "tyre": {"log10": [1.0, 3.0]},
                    "travel": {"log10": [0.0, 2.0]}},
    })


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=16)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--noop", type=int, default=2000)
    ap.add_argument("--no-mu", action="store_true", help="leave the mu margin out")
    args = ap.parse_args()
    from distributed import Client, LocalCluster, as_completed

    from symsusp.sweep import runner

    spec = spec_of(args.points, not args.no_mu)
    big = spec_of(5000, False)
    big.point(0)  # the first point reads the stored designs and the model once
    t = time.perf_counter()
    ids = [big.point(i).point_id for i in range(len(big))]
    t_ids = (time.perf_counter() - t) / len(ids)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        runner.run(spec_of(1, not args.no_mu), tmp / "warm", serial=True)  # imports, caches
        t = time.perf_counter()
        runner.run(spec, tmp / "serial", serial=True, checkpoint=1e9)
        t_serial = time.perf_counter() - t
        rows, _ = runner.read_rows(tmp / "serial")
        # the end-of-run compaction writes the whole table: its cost for 10000 rows like these
        many = [dict(r, index=k, point_id=f"{k:016x}") for k in range(10000)
                for r in rows[:1]]
        t = time.perf_counter()
        runner.write_rows(tmp / "big.parquet", many, spec)
        t_write = time.perf_counter() - t

        t = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
        t_start = time.perf_counter() - t
        t = time.perf_counter()
        client.run(_warm)
        runner.run(spec_of(1, not args.no_mu), tmp / "warm2", client=client)
        t_warm = time.perf_counter() - t
        t = time.perf_counter()
        runner.run(spec, tmp / "dask", client=client, checkpoint=1e9)
        t_dask = time.perf_counter() - t
        drows, _ = runner.read_rows(tmp / "dask")

        # scheduler overhead: no-op tasks through submit + as_completed, as the runner does
        t = time.perf_counter()
        futs = [client.submit(_noop, i, key=f"noop-{i}", pure=False) for i in range(args.noop)]
        for _f, _value in as_completed(futs, with_results=True, raise_errors=False):
            pass
        t_noop = (time.perf_counter() - t) / args.noop
        del futs
        t = time.perf_counter()
        client.gather(client.map(_noop, range(args.noop), key=[f"map-{i}" for i in
                                                                 range(args.noop)]))
        t_map = (time.perf_counter() - t) / args.noop
        client.close()
        cluster.close()

    def med(key, rs):
        return statistics.median(r[key] for r in rs)

    same = all({k: v for k, v in a.items() if not k.startswith("t_")}
               == {k: v for k, v in b.items() if not k.startswith("t_")}
               for a, b in zip(rows, drows))
    n = len(spec)
    print(f"spec: {n} points of quarter-car-active (LHS), roads smooth+rough, "
          f"mu {'off' if args.no_mu else 'on'}; dask results identical to serial: {same}")
    print(f"{'case':44s} {'wall [s]':>9s} {'points/s':>9s} {'x serial':>9s}")
    print(f"{'serial (this process)':44s} {t_serial:9.2f} {n / t_serial:9.3f} {1.0:9.2f}")
    print(f"{f'LocalCluster({args.workers}), warm workers':44s} {t_dask:9.2f} "
          f"{n / t_dask:9.3f} {t_serial / t_dask:9.2f}")
    cpu_serial, cpu_dask = sum(r["t_cpu"] for r in rows), sum(r["t_cpu"] for r in drows)
    print(f"CPU seconds summed over points: serial {cpu_serial:.2f}, workers {cpu_dask:.2f} "
          f"(x{cpu_dask / cpu_serial:.2f}); CPU-bound throughput of {args.workers} workers on "
          f"an idle machine: {args.workers * n / cpu_dask:.3f} points/s")
    print(f"load average at the end: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"cluster start {t_start:.2f} s, worker warm-up (imports, first point) {t_warm:.2f} s")
    print("per-point cost, median over points [s]:   serial    on a worker")
    for key in ("t_synthesis", "t_metrics", "t_mu", "t_total", "t_cpu"):
        print(f"  {key:38s} {med(key, rows):8.3f} {med(key, drows):12.3f}")
    print(f"client: enumerating a point (id) {t_ids * 1e3:.3f} ms per point (5000 points); "
          f"writing a table of 10000 rows ({len(rows[0])} columns) {t_write:.2f} s")
    print(f"scheduler: {args.noop} no-op tasks, {t_noop * 1e3:.3f} ms per task "
          f"(submit + as_completed with results, as the runner); {t_map * 1e3:.3f} ms per "
          "task with client.map + gather")


if __name__ == "__main__":
    main()
