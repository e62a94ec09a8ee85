"""Benchmark: direct discrete H-infinity design at the thesis' sample time vs the
discretized continuous design, per stored default design, in the same run.

For each model with a stored design (``symsusp/data/designs.json``), on its generalized
plant ``P`` sampled with a zero-order hold at ``symsusp.sim.SAMPLE_TIME`` (``Pd``):

* direct: ``hinf.synthesize(Pd)`` (bilinear image, certified continuous synthesis, map back,
  certified in discrete time): gamma, gamma_lower, time;
* discretized: ``hinf.synthesize(P)`` then ``hinf.discretize(..., 'tustin')``, its discrete
  closed-loop norm on ``Pd`` measured by ``control.linfnorm`` (and the continuous gamma);
* the ratio discretized / direct (>= 1 up to gamma_tol: the direct design is optimal for
  ``Pd``).

Run: ``python benchmarks/bench_discrete.py [--gamma-tol 1e-3]``.
"""

from __future__ import annotations

import argparse
import time

import control
import numpy as np

from symsusp import hinf
from symsusp.design import genplant
from symsusp.sim import SAMPLE_TIME
from symsusp.study import designs as design


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gamma-tol", type=float, default=1e-3)
    args = parser.parse_args()
    print(f"dt = {SAMPLE_TIME} s, gamma_tol = {args.gamma_tol}")
    print(f"{'design':24s} {'cont. gamma':>12s} {'direct gamma':>13s} {'direct lower':>13s} "
          f"{'discretized':>12s} {'ratio':>8s} {'t direct':>9s} {'t cont.':>8s}")
    for name, entry in design.load_designs().items():
        model = entry["record"].get("model", name)
        P = genplant.generalized_plant(model, entry["spec"])
        nmeas, ncon = P.nmeas, P.ncon
        Pd = control.sample_system(P, SAMPLE_TIME, "zoh")
        t0 = time.perf_counter()
        rd = hinf.synthesize(Pd, nmeas, ncon, gamma_tol=args.gamma_tol)
        t1 = time.perf_counter()
        rc = hinf.synthesize(P, nmeas, ncon, gamma_tol=args.gamma_tol)
        t2 = time.perf_counter()
        Kt = hinf.discretize(rc, SAMPLE_TIME, "tustin").K
        cl = Pd.lft(Kt, ncon, nmeas)
        rho = float(np.max(np.abs(np.linalg.eigvals(cl.A))))
        norm = float(control.linfnorm(cl)[0]) if rho < 1 else float("inf")
        print(f"{name:24s} {rc.gamma:12.6g} {rd.gamma:13.6g} {rd.gamma_lower:13.6g} "
              f"{norm:12.6g} {norm / rd.gamma:8.4f} {t1 - t0:8.2f}s {t2 - t1:7.2f}s")


if __name__ == "__main__":
    main()
