"""Benchmark: ``symsusp reproduce`` per stage, wall and CPU, optionally against a baseline commit.

Runs ``python -m symsusp -q reproduce [--quick] --out TMP`` of this checkout (and, with
``--baseline COMMIT``, of that commit's tree, exported by ``git archive`` into a temporary
folder and put first on ``PYTHONPATH``), one after the other in this invocation, and prints
for each run the wall and CPU time of the whole process (CPU summed over its worker
processes: ``getrusage(RUSAGE_CHILDREN)``), the per-stage wall times of its
``timings.json`` (and the per-stage CPU where the run records it), the load average before
and after, and the ratio new / baseline.  With a baseline, the two ``results.json`` are
compared leaf by leaf (``compare_results.py``; ``provenance`` skipped).

Run: ``python benchmarks/bench_reproduce.py [--quick] [--full] [--baseline COMMIT]
[--jobs N] [--keep DIR]`` (``--quick`` alone when neither is given).  A full run takes minutes of both
cores: do not start it on a machine others are measuring on.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

import compare_results  # noqa: E402


def load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def export(commit: str, folder: Path) -> Path:
    """The tree of ``commit`` in ``folder`` (``git archive``)."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def run(tree: Path, out: Path, quick: bool, jobs: int | None) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    if jobs is not None:
        env["SYMSUSP_JOBS"] = str(jobs)
    where = subprocess.run([sys.executable, "-c", "import symsusp; print(symsusp.__file__)"],
                           env=env, check=True, capture_output=True, text=True,
                           cwd=out.parent).stdout.strip()
    if not where.startswith(str(tree)):
        raise SystemExit(f"the run would import symsusp from {where}, not from {tree}")
    cmd = [sys.executable, "-m", "symsusp", "-q", "reproduce", "--out", str(out)]
    cmd += ["--quick"] if quick else []
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    load_before = load()
    start = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, cwd=out.parent, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    timings = json.loads((out / "timings.json").read_text())
    return {"wall": wall, "cpu": cpu, "timings": timings, "load": (load_before, load()),
            "results": out / "results.json"}


def show(name: str, r: dict) -> None:
    t = r["timings"]
    print(f"{name}: wall {r['wall']:.1f} s, CPU {r['cpu']:.1f} s (all processes), "
          f"load {r['load'][0]} -> {r['load'][1]}")
    cpu = t.get("cpu_s", {})
    order = ("generated", "appendix", "passive", "designs", "closed-loop", "robustness")
    stages = sorted(t["stages_s"], key=lambda k: order.index(k) if k in order else len(order))
    for stage in stages:
        seconds = t["stages_s"][stage]
        extra = f"   CPU {cpu[stage]:7.2f} s" if stage in cpu else ""
        print(f"  {stage:12s} wall {seconds:7.2f} s{extra}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--baseline", help="commit to run first, in the same invocation")
    ap.add_argument("--jobs", type=int, help="SYMSUSP_JOBS of the new run (default: its own)")
    ap.add_argument("--keep", type=Path,
                    help="copy each run's results.json and timings.json into this folder")
    args = ap.parse_args(argv)
    modes = [m for m, on in (("quick", args.quick), ("full", args.full)) if on] or ["quick"]
    status = 0
    with tempfile.TemporaryDirectory(prefix="bench_reproduce_") as tmp:
        tmp = Path(tmp)
        trees = {"new": ROOT}
        if args.baseline:
            source = tmp / "baseline-src"
            source.mkdir()
            trees = {"baseline": export(args.baseline, source), "new": ROOT}
        for mode in modes:
            got = {}
            for name, tree in trees.items():
                folder = tmp / f"{name}-{mode}"
                folder.mkdir()
                got[name] = run(tree, folder / "out", mode == "quick",
                                args.jobs if name == "new" else None)
                show(f"{mode}, {name}", got[name])
                if args.keep:
                    args.keep.mkdir(parents=True, exist_ok=True)
                    for file in ("results.json", "timings.json"):
                        shutil.copy(folder / "out" / file, args.keep / f"{name}-{mode}-{file}")
            if "baseline" in got:
                b, n = got["baseline"], got["new"]
                print(f"{mode}: new / baseline wall {n['wall'] / b['wall']:.3f}, "
                      f"CPU {n['cpu'] / b['cpu']:.3f}")
                for stage, seconds in n["timings"]["stages_s"].items():
                    base = b["timings"]["stages_s"].get(stage)
                    if base:
                        print(f"  {stage:12s} wall ratio {seconds / base:6.3f}")
                s = compare_results.compare(json.loads(b["results"].read_text()),
                                            json.loads(n["results"].read_text()))
                print(f"{mode}: results.json {s['leaves']} leaves, {s['differ']} differ, max "
                      f"relative difference {s['max']:.3g}")
                for pointer, rel, old, new in s["unintended"][:20]:
                    print(f"  {rel:10.3g}  {pointer}: {str(old)[:40]} -> {str(new)[:40]}")
                status |= s["differ"] > 0
    return int(status)


if __name__ == "__main__":
    sys.exit(main())
