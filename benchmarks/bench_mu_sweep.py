"""Benchmark: symsusp's mu sweep vs SLICOT AB13MD on the project's five robustness loops,
same grid, same run.

The loops are built as :func:`symsusp.study.margins.analyze` builds them: the passive car
(open loop), and the default H-infinity designs of slow-active and full-active, each with
the parametric blocks and with the parametric + unmodelled actuator blocks
(:func:`symsusp.robustness.uncertain_loop`, :func:`symsusp.robustness.perturbation_system`).
On the same grid (``symsusp.robustness.DEFAULT_OMEGA``, or ``--points`` points over the
same range) it times

* AB13MD alone: ``slycot.ab13md`` at every point, cold start (slycot 0.7.1's warm start
  looped forever on one of these loops, pitfalls.md / symsusp.mu.upper);
* ours: ``symsusp.mu.sweep(..., refine=False, polish_peak=False, lower=False)``, the grid
  pass (certified upper bound at every point: AB13MD, or where rows/columns of M are
  nearly zero the continued scalings polished by the LMI, and the previous frequency's
  scalings wherever they certify a tighter bound);
* the robustness study's sweep (``refine=True, lower='peak'``) for reference,

and prints per loop the time ratio AB13MD / ours and the tightness: max and min of
``ours / AB13MD - 1`` over the grid (> 0: ours looser; AB13MD's printed number is not
certified by its own scalings, which can miss it by ~1e-7 .. 2e-5 relative).

Run: ``python benchmarks/bench_mu_sweep.py [--points 600] [--loops NAME ...]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import slycot

from symsusp import mu
from symsusp import robustness as rob
from symsusp.blas import single_threaded
from symsusp.design.genplant import closed_loop
from symsusp.models import uncertainty
from symsusp.models.model import as_model
from symsusp.mu.grid import _freqresp
from symsusp.mu.structure import parse_blocks
from symsusp.study.designs import default_design

LOOPS = (("passive", False), ("slow-active", False), ("slow-active", True),
         ("full-active", False), ("full-active", True))


def build(name, unmodelled):
    model = as_model(name)
    params = model.default_params()
    design = default_design(model, params)
    loop = closed_loop(model, None, params) if design is None else design.closed_loop
    M = rob.perturbation_system(rob.uncertain_loop(loop, unmodelled=unmodelled))
    return M, uncertainty.blocks(model, params, unmodelled=unmodelled)


def ab13md_sweep(F, blocks):
    st = parse_blocks(blocks, F.shape[-2:])
    nblock = np.array([b.size for b in st.blocks], dtype=int)
    itype = np.array([1 if b.kind == "real" else 2 for b in st.blocks], dtype=int)
    return np.array([slycot.ab13md(st.pad(Fk), nblock, itype)[0] for Fk in F])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=rob.DEFAULT_OMEGA.size)
    parser.add_argument("--loops", nargs="*", default=None,
                        help="e.g. slow-active+unmodelled passive")
    args = parser.parse_args()
    lo, hi = np.log10(rob.DEFAULT_OMEGA[0]), np.log10(rob.DEFAULT_OMEGA[-1])
    omega = np.logspace(lo, hi, args.points)
    print(f"grid: {args.points} points, {omega[0]:g} .. {omega[-1]:g} rad/s")
    print("times are CPU seconds of this process (time.process_time; the machine is shared),"
          " ratio = AB13MD / ours")
    print(f"{'loop':28s} {'AB13MD':>8s} {'ours':>8s} {'ratio':>7s} {'study':>8s} "
          f"{'max looser':>11s} {'max tighter':>12s} {'peak ours':>10s} {'peak AB13MD':>12s}")
    for name, unm in LOOPS:
        label = f"{name}{'+unmodelled' if unm else ''}"
        if args.loops and label not in args.loops:
            continue
        M, blocks = build(name, unm)
        F = _freqresp(M, omega)
        with single_threaded():
            t0 = time.process_time()
            ref = ab13md_sweep(F, blocks)
            t1 = time.process_time()
        ours = mu.sweep(M, blocks, omega, refine=False, polish_peak=False, lower=False)
        t2 = time.process_time()
        mu.sweep(M, blocks, omega, refine=True, lower="peak")
        t3 = time.process_time()
        rel = ours.upper / np.where(ref > 0, ref, 1.0) - 1.0
        print(f"{label:28s} {t1 - t0:7.2f}s {t2 - t1:7.2f}s {(t1 - t0) / (t2 - t1):7.2f} "
              f"{t3 - t2:7.2f}s {rel.max():11.2e} {rel.min():12.2e} {ours.upper.max():10.6g} "
              f"{ref.max():12.6g}", flush=True)


if __name__ == "__main__":
    main()
