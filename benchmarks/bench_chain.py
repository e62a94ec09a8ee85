"""Benchmark: ``symsusp generate`` and ``symsusp synthesize`` of the N-mass chain vs N.

For each chain length N (``benchmarks/chain.py``: passive ``chain-N`` and active
``chain-N-active`` in one model file) this writes the model file into a temporary folder and
runs, each in a fresh process::

    symsusp generate --models MODELS --generated GEN            # both models
    symsusp synthesize --model chain-N-active --generated GEN --out OUT   # N <= --synth-max

and records the wall time and the CPU time of the process and everything it waited for
(``RUSAGE_CHILDREN``: generate's worker processes included), with the load average before
and after each run: other work on a shared machine inflates the wall time, much less the CPU
time.  The exponent ``p`` of ``time ~ N^p`` is fitted by least squares on log-log over the
upper sizes (``--fit-from``).  Results go to a JSON file (machine, load, tool versions, the
measured checkout's commit, every run).

    python benchmarks/bench_chain.py [--sizes 2,4,8,16,32,64] [--synth-max 32]
        [--symsusp PATH] [--label NAME] [--out FILE]

``--symsusp`` runs another checkout's command (its own environment), e.g. to measure the
code before a change with the same chain files.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import chain  # noqa: E402  (the model-file writer beside this script)


def _cpu_children() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _timed(cmd: list[str], env: dict) -> dict:
    load_before = os.getloadavg()
    cpu0, wall0 = _cpu_children(), time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - wall0, _cpu_children() - cpu0
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr[-3000:]}")
    return {"wall_s": round(wall, 3), "cpu_s": round(cpu, 3),
            "load_before": [round(x, 2) for x in load_before],
            "load_after": [round(x, 2) for x in os.getloadavg()]}


def fitted_exponent(sizes: list[int], times: list[float]) -> float | None:
    """Least-squares slope of ``log(time)`` against ``log(N)`` (None for fewer than 2)."""
    if len(sizes) < 2:
        return None
    xs, ys = [math.log(n) for n in sizes], [math.log(t) for t in times]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def _machine() -> dict:
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": model or platform.processor(), "cpus": os.cpu_count(),
            "platform": platform.platform(), "python": platform.python_version()}


def _checkout(symsusp: Path) -> dict:
    """Commit and dirty state of the checkout whose environment holds ``symsusp``."""
    root = symsusp.resolve().parent.parent.parent  # <checkout>/.venv/bin/symsusp
    def git(*args):
        r = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True)
        return r.stdout.strip() if r.returncode == 0 else None
    versions = subprocess.run(
        [str(symsusp.parent / "python"), "-c",
         "import sympy, casadi, numpy, control; print(sympy.__version__, casadi.__version__, "
         "numpy.__version__, control.__version__)"], capture_output=True, text=True).stdout.split()
    # the checkout by its commit, not by a path of the machine it ran on
    return {"root": "(the checkout)", "commit": git("rev-parse", "HEAD"),
            "dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
            "tools": dict(zip(("sympy", "casadi", "numpy", "control"), versions))}


def run(sizes: list[int], synth_max: int, symsusp: Path, repeats: int) -> list[dict]:
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    rows = []
    for n in sizes:
        with tempfile.TemporaryDirectory(prefix=f"chain{n}-") as tmp:
            models, gen = Path(tmp) / "models", Path(tmp) / "generated"
            chain.write(models, n)
            row = {"n": n, "states_active": 2 * n + 1, "generate": [], "synthesize": []}
            for _ in range(repeats):
                if gen.exists():
                    subprocess.run(["rm", "-rf", str(gen)], check=True)
                row["generate"].append(_timed([str(symsusp), "-q", "generate", "--models",
                                               str(models), "--generated", str(gen)], env))
                print(f"N = {n:3d} generate   {row['generate'][-1]}", flush=True)
            if n <= synth_max:
                for k in range(repeats):
                    out = Path(tmp) / f"out{k}"
                    row["synthesize"].append(_timed(
                        [str(symsusp), "-q", "synthesize", "--model", chain.names(n)[1],
                         "--generated", str(gen), "--out", str(out)], env))
                    print(f"N = {n:3d} synthesize {row['synthesize'][-1]}", flush=True)
            rows.append(row)
    return rows


def summary(rows: list[dict], fit_from: int) -> dict:
    out = {}
    for kind in ("generate", "synthesize"):
        points = [(r["n"], min(x["cpu_s"] for x in r[kind]), min(x["wall_s"] for x in r[kind]))
                  for r in rows if r[kind]]
        upper = [p for p in points if p[0] >= fit_from]
        out[kind] = {
            "table": [{"n": n, "cpu_s": c, "wall_s": w} for n, c, w in points],
            "fit_sizes": [p[0] for p in upper],
            "exponent_cpu": fitted_exponent([p[0] for p in upper], [p[1] for p in upper]),
            "exponent_wall": fitted_exponent([p[0] for p in upper], [p[2] for p in upper])}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="2,4,8,16,32,64")
    ap.add_argument("--synth-max", type=int, default=32)
    ap.add_argument("--fit-from", type=int, default=16,
                    help="fit the exponent over the sizes N >= this (default 16)")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--symsusp", default=str(Path(sys.executable).parent / "symsusp"),
                    help="the symsusp command to measure (default: this environment's)")
    ap.add_argument("--label", default="current")
    ap.add_argument("--out", default=None,
                    help="results file (default benchmarks/chain-results-LABEL.json)")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    symsusp = Path(args.symsusp)
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    rows = run(sizes, args.synth_max, symsusp, args.repeats)
    doc = {"benchmark": "benchmarks/bench_chain.py", "label": args.label, "started": started,
           "machine": _machine(), "checkout": _checkout(symsusp),
           "command_line": sys.argv[1:], "runs": rows,
           "summary": summary(rows, args.fit_from)}
    target = Path(args.out) if args.out else HERE / f"chain-results-{args.label}.json"
    tmp = target.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    os.replace(tmp, target)  # complete or not at all
    print(f"\n{'N':>4s} {'generate CPU':>13s} {'wall':>8s} {'synthesize CPU':>15s} {'wall':>8s}")
    for r in rows:
        g = min(r["generate"], key=lambda x: x["cpu_s"])
        s = min(r["synthesize"], key=lambda x: x["cpu_s"]) if r["synthesize"] else None
        print(f"{r['n']:4d} {g['cpu_s']:12.2f}s {g['wall_s']:7.2f}s "
              + (f"{s['cpu_s']:14.2f}s {s['wall_s']:7.2f}s" if s else f"{'-':>15s} {'-':>8s}"))
    for kind, fit in doc["summary"].items():
        if fit["exponent_cpu"] is not None:
            print(f"{kind}: CPU time ~ N^{fit['exponent_cpu']:.2f} (wall ~ N^"
                  f"{fit['exponent_wall']:.2f}) over N = {fit['fit_sizes']}")
    print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
