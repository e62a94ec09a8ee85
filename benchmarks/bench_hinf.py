"""Benchmark: certified synthesis of the default designs vs ``control.hinfsyn``.

For each default design (``symsusp/data/designs.json``, else ``WeightSpec.thesis_like``)
of the slow-active and full-active car, on the same generalized plant
(:func:`symsusp.design.genplant.generalized_plant`) and in the same run:

* ``hinf.synthesize`` (certified bisection, ``gamma_tol = design.FINAL_GAMMA_TOL``):
  median time of 3 runs, certified gamma, and the norm of ``P.lft(K)`` measured here
  by ``control.linfnorm``;
* ``control.hinfsyn``: median time of 3 runs, its reported gamma, the norm its controller
  achieves (``control.linfnorm`` of ``P.lft(K)``) and whether that loop is stable.
  It runs only if the plant passes ``hinf.check_assumptions`` (it hangs on a
  rank-deficient D12: it did not return within 10 minutes), each run in a child process killed after
  ``--timeout`` seconds (default 120), so the benchmark never hangs.

Targets: certified synthesis within 1 s per design on this machine, and its achieved
norm never worse than hinfsyn's.  The norm approaches the optimum as ``--gamma-tol``
shrinks, at the price of conditioning: the fastest controller pole is printed for both
(measured on full-active: 7.7e4 rad/s at the default 1e-5, 3.3e6 rad/s at 1e-7, where
ours first beats hinfsyn; hinfsyn's own controller has a 6.7e6 rad/s pole).

``--reduction`` also prints, per design, the balanced-truncation sweep (order, loop
stable, gamma ratio reduced/full) and the sampled-data check at dt = 0.0025 s.

Run: ``python benchmarks/bench_hinf.py [--runs 3] [--timeout 120] [--gamma-tol 1e-3]
[--reduction]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
import warnings

import control
import numpy as np

from symsusp import SymsuspError, hinf
from symsusp.design import genplant
from symsusp.study import designs as design

MODELS = ("slow-active", "full-active")
SIM_DT = 0.0025


def default_spec(model: str) -> tuple[genplant.WeightSpec, str]:
    try:
        return design.load_designs()[model]["spec"], "designs.json"
    except (SymsuspError, KeyError):  # no designs.json, or it has no entry for model
        return genplant.WeightSpec.thesis_like(model), "thesis_like (no stored design)"


def build_plant(model: str, spec: genplant.WeightSpec) -> control.StateSpace:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # interconnect: plant's h_f, h_r come from the road
        return genplant.generalized_plant(model, spec)


def loop_report(P, K, nmeas, ncon) -> tuple[float, bool]:
    """(linfnorm of P.lft(K) or inf, stable) measured here, independent of the synthesis."""
    cl = P.lft(K, ncon, nmeas)
    stable = bool(np.all(np.linalg.eigvals(cl.A).real < 0))
    return (float(control.linfnorm(cl)[0]) if stable else float("inf")), stable


# ------------------------------------------------------------- hinfsyn child

def hinfsyn_child(model: str, spec_json: str) -> None:
    """Child process: one timed control.hinfsyn call, result as JSON on stdout."""
    P = build_plant(model, genplant.WeightSpec.from_dict(json.loads(spec_json)))
    nmeas, ncon = genplant.sizes(model)
    started = time.perf_counter()
    K, _cl, gamma, rcond = control.hinfsyn(P, nmeas, ncon)
    elapsed = time.perf_counter() - started
    print(json.dumps({"time": elapsed, "gamma": float(gamma),
                      "rcond": [float(r) for r in np.ravel(rcond)],
                      **{m: np.asarray(getattr(K, m), float).tolist() for m in "ABCD"}}))


def run_hinfsyn(model: str, spec: genplant.WeightSpec, timeout: float) -> dict:
    cmd = [sys.executable, __file__, "--hinfsyn-child", model, json.dumps(spec.as_dict())]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=True)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {timeout:g} s"}
    except subprocess.CalledProcessError as exc:
        return {"error": f"failed: {exc.stderr.strip().splitlines()[-1:]}"}
    data = json.loads(out.stdout.strip().splitlines()[-1])
    data["K"] = control.ss(*(np.array(data[m]) for m in "ABCD"))
    return data


# ------------------------------------------------------------------ report

def bench_model(model: str, runs: int, timeout: float, gamma_tol: float) -> dict:
    spec, source = default_spec(model)
    P = build_plant(model, spec)
    nmeas, ncon = genplant.sizes(model)
    print(f"\n{model}: weights from {source}: {spec.as_dict()}")
    print(f"  P: {P.nstates} states, {P.ninputs} inputs, {P.noutputs} outputs")

    times, result = [], None
    for _ in range(runs):
        started = time.perf_counter()
        result = hinf.synthesize(P, nmeas, ncon, gamma_tol=gamma_tol)
        times.append(time.perf_counter() - started)
    ours_norm, ours_stable = loop_report(P, result.K, nmeas, ncon)
    row = {"model": model, "states": P.nstates, "ours_time": statistics.median(times),
           "ours_gamma": result.gamma, "ours_norm": ours_norm, "ours_stable": ours_stable,
           "ours_calls": result.iterations, "ours_gamma_lower": result.gamma_lower,
           "ours_kmax": result.diagnostics.controller_max_abs_eig}

    try:
        hinf.check_assumptions(P, nmeas, ncon)
    except SymsuspError as exc:  # hinfsyn would hang (rank-deficient D12): do not call it
        print(f"  control.hinfsyn skipped: {exc}")
        return {**row, "base_error": "assumptions fail"}
    base = [run_hinfsyn(model, spec, timeout) for _ in range(runs)]
    errors = [b["error"] for b in base if "error" in b]
    if errors:
        print(f"  control.hinfsyn: {errors}")
        return {**row, "base_error": errors[0]}
    # SB10AD job=3 is deterministic: the runs return the same controller; report the last
    norm, stable = loop_report(P, base[-1]["K"], nmeas, ncon)
    return {**row, "base_time": statistics.median(b["time"] for b in base),
            "base_gamma": base[-1]["gamma"], "base_norm": norm, "base_stable": stable,
            "base_rcond": base[-1]["rcond"],
            "base_kmax": float(np.max(np.abs(np.linalg.eigvals(base[-1]["K"].A))))}


def print_table(rows: list[dict], gamma_tol: float) -> bool:
    head = (f"{'model':12} {'n':>3} | {'ours t[s]':>9} {'gamma':>11} {'achieved':>11} | "
            f"{'hinfsyn t[s]':>12} {'reported':>11} {'achieved':>11} {'stable':>6} | "
            f"{'t ratio':>7} {'norm ratio':>10}")
    print("\n" + head + "\n" + "-" * len(head))
    ok = True
    for r in rows:
        if "base_error" in r:
            print(f"{r['model']:12} {r['states']:3d} | {r['ours_time']:9.3f} "
                  f"{r['ours_gamma']:11.7g} {r['ours_norm']:11.7g} | hinfsyn: {r['base_error']}")
            ok &= r["ours_time"] <= 1.0
            continue
        t_ratio = r["ours_time"] / r["base_time"]
        n_ratio = r["base_norm"] / r["ours_norm"]
        print(f"{r['model']:12} {r['states']:3d} | {r['ours_time']:9.3f} {r['ours_gamma']:11.7g} "
              f"{r['ours_norm']:11.7g} | {r['base_time']:12.3f} {r['base_gamma']:11.7g} "
              f"{r['base_norm']:11.7g} {str(r['base_stable']):>6} | {t_ratio:7.3f} "
              f"{n_ratio:10.6f}")
        ok &= r["ours_time"] <= 1.0 and r["ours_norm"] <= r["base_norm"]
    print("\nt ratio = our median time / hinfsyn median time; norm ratio = hinfsyn achieved "
          "norm / our achieved norm (>= 1: ours not worse)")
    for r in rows:
        extra = "" if "base_error" in r else (
            f"; hinfsyn reported/achieved = {r['base_gamma'] / r['base_norm']:.3f}, "
            f"rcond {np.array2string(np.array(r['base_rcond']), precision=2)}, its fastest "
            f"controller pole {r['base_kmax']:.3g} rad/s")
        print(f"  {r['model']}: {r['ours_calls']} SB10AD calls, gamma bracket "
              f"[{r['ours_gamma_lower']:.6g}, {r['ours_gamma']:.6g}], fastest controller "
              f"pole {r['ours_kmax']:.3g} rad/s{extra}")
    for r in rows:
        t_ok = r["ours_time"] <= 1.0
        n_ok = "base_error" in r or r["ours_norm"] <= r["base_norm"]
        n_tol = "base_error" in r or r["ours_norm"] <= r["base_norm"] * (1 + gamma_tol)
        print(f"  target {r['model']}: time <= 1 s {'PASS' if t_ok else 'FAIL'}, "
              f"norm <= hinfsyn {'PASS' if n_ok else 'FAIL'} (within gamma_tol = "
              f"{gamma_tol:g}: {'PASS' if n_tol else 'FAIL'})")
    return ok


def reduction_sweep(model: str) -> None:
    """Balanced truncation at every order and the sampled-data check (``--reduction``)."""
    spec, _ = default_spec(model)
    P = build_plant(model, spec)
    nmeas, ncon = genplant.sizes(model)
    r = hinf.synthesize(P, nmeas, ncon, gamma_tol=design.FINAL_GAMMA_TOL)
    nk = r.K.nstates
    print(f"\n{model}: full order {nk}, gamma {r.gamma:.6g}; order: gamma ratio (x = unstable)")
    ratios = {}
    for order in range(nk, -1, -1):
        red = hinf.reduce(r, P, order, strict=False)
        ratios[order] = red.gamma / r.gamma if red.stable else None
    print("  " + ", ".join(f"{o}: {'x' if v is None else f'{v:.4f}'}" for o, v in ratios.items()))
    all_stable_from = min(o for o in ratios if all(ratios[k] is not None
                                                   for k in range(o, nk + 1)))
    for limit in (1.01, 1.05):
        best = min((o for o in ratios if all(ratios[k] is not None and ratios[k] <= limit
                                             for k in range(o, nk + 1))))
        print(f"  smallest order with every higher order within {limit:g} x gamma: {best} "
              f"(ratio {ratios[best]:.4f})")
    print(f"  smallest order with every higher order stable: {all_stable_from} "
          f"(ratio {ratios[all_stable_from]:.4f})")
    for order in (nk, all_stable_from):
        for method in ("tustin", "zoh"):
            d = hinf.discretize(hinf.reduce(r, P, order), SIM_DT, method, P=P, strict=False)
            print(f"  discretize order {order} {method} dt={SIM_DT}: stable {d.stable}, "
                  f"max |pole| {d.max_abs_pole:.6f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--reduction", action="store_true")
    parser.add_argument("--gamma-tol", type=float, default=design.FINAL_GAMMA_TOL,
                        help="bisection tolerance of hinf.synthesize (default: the designs')")
    parser.add_argument("--hinfsyn-child", nargs=2, metavar=("MODEL", "SPEC"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.hinfsyn_child:
        hinfsyn_child(*args.hinfsyn_child)
        return 0
    print(f"hinf.synthesize gamma_tol = {args.gamma_tol:g}, {args.runs} runs each")
    rows = [bench_model(m, args.runs, args.timeout, args.gamma_tol) for m in MODELS]
    ok = print_table(rows, args.gamma_tol)
    if args.reduction:
        for m in MODELS:
            reduction_sweep(m)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
