"""Benchmark: the semi-active comparison, CVODES against the fixed-step RODAS4 path.

Times, in CPU seconds of this process (the machine is shared, so wall time says little),
``symsusp.study.semiactive.compare`` on the bump (its 5 s event window) with
``method="cvodes"`` (rtol 1e-10, sample by sample) and ``method="rodas4"`` (the default),
per system, and the whole command ``symsusp simulate --model semi-active --road bump``
(plots included) in a child process: its wall time and the child's CPU time.  The load
average is recorded before and after each part.  The worst relative difference of the
RMS and peak values between the two methods is recorded beside the times.

Run: ``python benchmarks/bench_semiactive.py [--out benchmarks/results_semiactive.json]``
(the result file keeps the entries of earlier runs under ``runs``).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from symsusp.sim import nonlinear
from symsusp.study import evaluation, semiactive


def _load() -> float:
    return round(os.getloadavg()[0], 2)


def _timed_compare(method: str) -> tuple[dict, dict]:
    """CPU seconds per system of one bump comparison, and its metrics."""
    times: dict = {}
    original = semiactive.simulate_nonlinear

    def timed(model, road, **kw):
        start = time.process_time()
        r = original(model, road, **kw)
        name = "full-active" if "K" in kw else type(kw["law"]).__name__ if "law" in kw \
            else "passive"
        times[name] = round(time.process_time() - start, 3)
        return r

    semiactive.simulate_nonlinear = timed
    try:
        start = time.process_time()
        runs = semiactive.compare(roads=["bump"], method=method)
        times["total (with the synthesis)"] = round(time.process_time() - start, 3)
    finally:
        semiactive.simulate_nonlinear = original
    return times, evaluation.evaluate(runs)["metrics"]


def _worst_difference(a: dict, b: dict) -> float:
    worst = 0.0
    for system in a:
        for q, stats in a[system]["bump"]["quantities"].items():
            for stat in ("rms", "peak"):
                if stat in stats and stats[stat]:
                    other = b[system]["bump"]["quantities"][q][stat]
                    worst = max(worst, abs(other - stats[stat]) / abs(stats[stat]))
    return worst


def _command() -> dict:
    with tempfile.TemporaryDirectory() as out:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        load = _load()
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "symsusp", "-q", "simulate", "--model",
                        "semi-active", "--road", "bump", "--out", out], check=True,
                       stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"command": "symsusp simulate --model semi-active --road bump",
            "wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "load_before": load,
            "load_after": _load()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).with_name("results_semiactive.json"))
    args = ap.parse_args()
    entry = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
             "cpus": os.cpu_count(), "substeps_min": nonlinear.MIN_SUBSTEPS}
    for method in ("cvodes", "rodas4"):
        load = _load()
        times, metrics = _timed_compare(method)
        entry[method] = {"cpu_s": times, "load_before": load, "load_after": _load()}
        entry.setdefault("_metrics", {})[method] = metrics
    metrics = entry.pop("_metrics")
    entry["worst_relative_difference_rms_peak"] = float(
        f"{_worst_difference(metrics['cvodes'], metrics['rodas4']):.3g}")
    entry["command_now"] = _command()
    doc = json.loads(args.out.read_text()) if args.out.exists() else {"runs": []}
    doc["runs"].append(entry)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(entry, indent=1))


if __name__ == "__main__":
    main()
