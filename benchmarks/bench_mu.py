"""Benchmark of symsusp.mu.sweep against plain SLICOT AB13MD on the same grid.

Two parts:

* ``--generic`` (the default): the cost of the sweep's lower bound on a generic problem,
  200 frequencies of a seeded random 10x10 response (:func:`random_stable_system`,
  12 states) with the blocks ``[(-1, 0), (4, 4), (5, 5)]``, all in one process with BLAS
  on one thread: a loop of ``slycot.ab13md`` (cold start, the printed bound only),
  ``mu.sweep(..., lower=False)`` (upper bound alone, with the refine and the peak
  polish), the default ``mu.sweep(...)`` (``lower='peak'``) and ``lower='all'``.  Each
  time is the least CPU time of ``--repeat`` interleaved rounds (the four runs in turn,
  so that a busy spell of the shared machine falls on all of them); the ratios are
  AB13MD's time over each, from the same run.  The 1-minute load average is read before
  and after.  Written to ``benchmarks/bench_mu_results.json`` (``--out``).
* ``--cases``: the two random 7x7 and 9x9 cases of the first mu round, printed only.

Run: ``python benchmarks/bench_mu.py [--generic] [--repeat 5] [--out FILE] [--cases]``.
``main(cases)`` takes callables that return ``(name, system, blocks)``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import slycot

from symsusp import mu
from symsusp.blas import single_threaded
from symsusp.files import write_json
from symsusp.mu.grid import _freqresp

RESULTS = Path(__file__).with_name("bench_mu_results.json")


def random_stable_system(n_states=12, n_io=9, seed=0):
    """Seeded stable continuous system with lightly damped modes (a mu peak)."""
    import control

    rng = np.random.default_rng(seed)
    # block-diagonal A of damped oscillators spread over 0.3 .. 300 rad/s
    w = np.logspace(np.log10(0.3), np.log10(300), n_states // 2)
    zeta = rng.uniform(0.05, 0.3, w.size)
    blocks = [np.array([[-z * wk, wk * np.sqrt(1 - z * z)], [-wk * np.sqrt(1 - z * z), -z * wk]])
              for z, wk in zip(zeta, w)]
    A = np.zeros((n_states, n_states))
    for k, blk in enumerate(blocks):
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = blk
    T = rng.standard_normal((n_states, n_states))
    A = T @ A @ np.linalg.inv(T)
    B = rng.standard_normal((n_states, n_io)) * np.sqrt(w.mean()) / 50  # peak mu ~ 5
    C = rng.standard_normal((n_io, n_states)) / n_states
    D = 0.1 * rng.standard_normal((n_io, n_io))
    return control.ss(A, B, C, D)


def case_robust_performance():
    """9x9: 5 real 1x1 + 2 complex 1x1 + one 2x2 full complex performance block."""
    return ("random 9x9, 5 real + 2 complex + 2x2 full",
            random_stable_system(n_io=9, seed=1), [(-1, 0)] * 5 + [(1, 1)] * 2 + [(2, 2)])


def case_robust_stability():
    """7x7: 5 real 1x1 + 2 complex 1x1 (the structure named in the brief)."""
    return ("random 7x7, 5 real + 2 complex",
            random_stable_system(n_io=7, seed=2), [(-1, 0)] * 5 + [(1, 1)] * 2)


def ab13md_sweep(F, blocks):
    """Baseline: cold-started AB13MD on every frequency (no certificate check).

    Cold, like symsusp.mu: warm starts (argument x) were seen to hang AB13MD.
    """
    struct = mu.parse_blocks(blocks, F.shape[-2:])
    nblock = np.array([b.size for b in struct.blocks])
    itype = np.array([1 if b.kind == "real" else 2 for b in struct.blocks])
    out = np.empty(F.shape[0])
    with single_threaded():  # same BLAS threading as symsusp.mu: a fair comparison
        for k, Fk in enumerate(F):
            out[k] = slycot.ab13md(struct.pad(Fk.astype(complex)), nblock, itype)[0]
    return out


def run_case(name, system, blocks, omega):
    print(f"== {name}: {system.noutputs}x{system.ninputs}, {system.nstates} states, "
          f"{omega.size} frequencies {omega[0]:g}..{omega[-1]:g} rad/s")
    t0 = time.perf_counter()
    F = _freqresp(system, omega)
    t_fr = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = ab13md_sweep(F, blocks)
    t_ab = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = mu.sweep(system, blocks, omega, refine=True, lower="all")
    t_mu = time.perf_counter() - t0
    t0 = time.perf_counter()
    mu.sweep(system, blocks, omega, refine=False, polish_peak=False, lower=False)
    t_up = time.perf_counter() - t0
    t0 = time.perf_counter()  # what symsusp.robustness runs: certified lower bound at the peak
    res_peak = mu.sweep(system, blocks, omega, refine=True, lower="peak")
    t_peak = time.perf_counter() - t0
    on_grid = np.isin(res.omega, omega)
    ours = res.upper[on_grid]
    rel = (ours - ref) / np.maximum(ref, 1e-300)
    k_ab = int(np.argmax(ref))
    print(f"  frequency response         {t_fr:8.3f} s")
    print(f"  AB13MD upper only          {t_ab:8.3f} s  (baseline)")
    print(f"  sweep upper only           {t_up:8.3f} s  ratio {t_up / t_ab:5.2f}")
    print(f"  sweep upper+lower+refine   {t_mu:8.3f} s  ratio {t_mu / t_ab:5.2f}"
          f"  ({res.omega.size} points)")
    print(f"  sweep upper+refine, lower at peak {t_peak:8.3f} s  ratio {t_peak / t_ab:5.2f}"
          f"  (peak upper {res_peak.peak_upper:.6g} lower {res_peak.peak_lower:.6g})")
    print(f"  peak: AB13MD {ref[k_ab]:.6g} at {omega[k_ab]:.5g} rad/s | ours upper "
          f"{res.peak_upper:.6g} lower {res.peak_lower:.6g} at {res.peak_frequency:.5g} rad/s")
    print(f"  max over grid: AB13MD {ref.max():.6g}, ours {ours.max():.6g}; "
          f"peak gap (upper-lower)/upper {(res.peak_upper - res.peak_lower) / res.peak_upper:.2e}")
    print(f"  ours vs AB13MD on grid: tighter at {(rel < -1e-6).sum()}, looser at "
          f"{(rel > 1e-6).sum()} (rel diff min {rel.min():.2e}, max {rel.max():.2e})")
    print(f"  lower bound found at {(res.lower > 0).sum()} of {res.omega.size} points; "
          f"methods used: {sorted(set(res.bounds.method))}")
    return {"t_ab13md": t_ab, "t_sweep": t_mu, "t_upper": t_up, "t_lower_at_peak": t_peak,
            "peak_upper": res.peak_upper,
            "peak_lower": res.peak_lower, "peak_ab13md": float(ref.max())}


def main(cases=None, omega=None):
    """Run every case (callables returning (name, system, blocks)); return the numbers."""
    cases = cases or [case_robust_stability, case_robust_performance]
    omega = np.logspace(-1, 3, 600) if omega is None else np.asarray(omega)
    return [run_case(*case(), omega) for case in cases]


#: The generic problem of the lower-bound cost: a 10x10 response, one real scalar and two
#: full complex blocks, 200 frequencies.
GENERIC_BLOCKS = [(-1, 0), (4, 4), (5, 5)]
GENERIC_POINTS = 200


def generic_case(seed=3):
    """``(system, blocks, omega)`` of the generic lower-bound benchmark."""
    system = random_stable_system(n_states=12, n_io=10, seed=seed)
    return system, GENERIC_BLOCKS, np.logspace(-1, 3, GENERIC_POINTS)


def _cpu(work):
    t0 = time.process_time()
    value = work()
    return value, time.process_time() - t0


def _gap(sweep):
    """Median and largest ``1 - lower / upper`` over the points with both bounds."""
    up, low = np.asarray(sweep.upper), np.asarray(sweep.lower)
    ok = (up > 0) & (low > 0)
    gap = 1.0 - low[ok] / up[ok]
    return {"points": int(ok.sum()), "median": float(np.median(gap)),
            "max": float(gap.max()), "min": float(gap.min())}


def generic(repeat=5, out=RESULTS):
    """Time AB13MD's loop, the upper bound alone, the default sweep and ``lower='all'``
    on :func:`generic_case` (one process, BLAS on one thread), write the JSON."""
    os.environ["SYMSUSP_JOBS"] = "1"  # one process: CPU time is the whole cost
    system, blocks, omega = generic_case()
    F = _freqresp(system, omega)
    runs = {
        "ab13md_loop": lambda: ab13md_sweep(F, blocks),
        "upper_only": lambda: mu.sweep(system, blocks, omega, lower=False),
        "default_peak": lambda: mu.sweep(system, blocks, omega),
        "lower_all": lambda: mu.sweep(system, blocks, omega, lower="all"),
    }
    load_before = os.getloadavg()
    with single_threaded():
        mu.sweep(system, blocks, omega[:4], refine=False)  # imports and first calls
        best, values = {}, {}
        for _ in range(max(repeat, 1)):
            for key, work in runs.items():
                values[key], t = _cpu(work)
                best[key] = min(t, best.get(key, np.inf))
    load_after = os.getloadavg()
    ref = values["ab13md_loop"]
    result = {
        "case": (f"random_stable_system(n_states=12, n_io=10, seed=3), blocks {blocks}, "
                 f"{omega.size} frequencies {omega[0]:g}..{omega[-1]:g} rad/s"),
        "command": "python benchmarks/bench_mu.py --generic --repeat "
                   f"{max(repeat, 1)}",
        "timing": (f"CPU seconds (time.process_time), least of {max(repeat, 1)} interleaved "
                   "rounds, one process (SYMSUSP_JOBS=1), BLAS on one thread"),
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                    "load_1min_before": load_before[0], "load_1min_after": load_after[0]},
        "seconds": best,
        "ratio_ab13md_over": {k: best["ab13md_loop"] / best[k] for k in best},
        "ratio_over_upper_only": {k: best[k] / best["upper_only"] for k in best},
        "peak": {
            "ab13md_grid_max": float(np.max(ref)),
            **{k: {"upper": values[k].peak_upper, "lower": values[k].peak_lower,
                   "frequency": values[k].peak_frequency,
                   "points_with_lower": int(np.count_nonzero(values[k].lower))}
               for k in ("upper_only", "default_peak", "lower_all")},
        },
        # how tight the upper bound is on this problem: 1 - lower / upper over the points
        # of lower='all' (where the searches could stop early only if it were ~0)
        "lower_all_gap": _gap(values["lower_all"]),
    }
    for k, t in best.items():
        print(f"  {k:14s} {t:7.3f} s  AB13MD / this {best['ab13md_loop'] / t:5.2f}  "
              f"this / upper only {t / best['upper_only']:5.2f}")
    print(f"  load (1 min) {load_before[0]:.2f} before, {load_after[0]:.2f} after; "
          f"peak upper {values['default_peak'].peak_upper:.9g}, lower (default) "
          f"{values['default_peak'].peak_lower:.9g}, lower (all) "
          f"{values['lower_all'].peak_lower:.9g}")
    if out is not None:
        write_json(out, result)
        print(f"  wrote {out}")
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generic", action="store_true",
                        help="the lower-bound cost on the generic 10x10 problem (default)")
    parser.add_argument("--cases", action="store_true",
                        help="the 7x7 and 9x9 cases of the first mu round")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    if args.generic or not args.cases:
        generic(args.repeat, args.out)
    if args.cases:
        main()
    sys.exit(0)
