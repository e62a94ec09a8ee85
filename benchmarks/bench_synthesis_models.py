"""Benchmark: certified H-infinity synthesis time per model, the 7-DOF full car included.

For every registered model with a linear control input, in the same run: build the
generalized plant of its default design (``symsusp.study.designs.stored_spec``: the tuned
record if one is stored, else ``WeightSpec.thesis_like``), synthesize with
``hinf.synthesize`` (median of ``--runs``), and report the plant's size, the certified
gamma, the norm of the closed loop recomputed here by ``control.linfnorm`` and the ratio
of the time to the half car's full-active design (the baseline, measured in the same run).

    python benchmarks/bench_synthesis_models.py [--runs 3] [--models full-car-active ...]
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import control
import numpy as np

import symsusp
from symsusp import hinf
from symsusp.design import genplant
from symsusp.study import designs

BASELINE = "full-active"


def bench(name: str, runs: int) -> dict:
    model = symsusp.model(name)
    spec = designs.stored_spec(model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        started = time.perf_counter()
        P = genplant.generalized_plant(model, spec)
        build = time.perf_counter() - started
    times, result = [], None
    for _ in range(runs):
        started = time.perf_counter()
        result = hinf.synthesize(P, gamma_tol=designs.FINAL_GAMMA_TOL)
        times.append(time.perf_counter() - started)
    loop = P.lft(result.K, P.ncon, P.nmeas)
    stable = bool(np.all(np.linalg.eigvals(loop.A).real < 0))
    norm = float(control.linfnorm(loop)[0]) if stable else float("inf")
    return {"model": name, "plant_states": P.nstates, "K_states": result.K.nstates,
            "build_s": build, "synthesis_s": statistics.median(times), "gamma": result.gamma,
            "gamma_lower": result.gamma_lower, "linfnorm": norm, "stable": stable}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--models", nargs="*", default=None)
    args = parser.parse_args()
    names = args.models or [n for n in symsusp.model_names()
                            if symsusp.model(n).has_linear_control]
    if BASELINE not in names:
        names = [BASELINE] + names
    rows = [bench(n, args.runs) for n in names]
    base = next(r for r in rows if r["model"] == BASELINE)["synthesis_s"]
    print(f"{'model':20s} {'plant n':>7s} {'K n':>4s} {'build s':>8s} {'synth s':>8s} "
          f"{'ratio':>6s} {'gamma':>9s} {'lower':>9s} {'linfnorm':>9s}")
    for r in rows:
        print(f"{r['model']:20s} {r['plant_states']:7d} {r['K_states']:4d} {r['build_s']:8.2f} "
              f"{r['synthesis_s']:8.2f} {r['synthesis_s'] / base:6.2f} {r['gamma']:9.4f} "
              f"{r['gamma_lower']:9.4f} {r['linfnorm']:9.4f}")


if __name__ == "__main__":
    main()
