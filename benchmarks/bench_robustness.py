"""mu sweep of the real suspension closed loops against SLICOT AB13MD, same grid, same run.

Run: ``python benchmarks/bench_robustness.py [points]``.  Uses ``benchmarks/bench_mu.py``'s
``main(cases, omega)``: for each loop (passive, slow-active, full-active; parametric, and
parametric + unmodelled for the active ones) it times plain warm-started AB13MD (upper
bound only) and ``symsusp.mu.sweep`` (certified upper + lower bounds + peak refinement) on
the same 600-point grid (0.1 .. 1e4 rad/s), and prints the bound values.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_mu  # noqa: E402

from symsusp import robustness  # noqa: E402
from symsusp.models import uncertainty  # noqa: E402


def case(model, unmodelled):
    def build():
        design = robustness.default_design(model)
        K = None if design is None else design.K
        loop = robustness.uncertain_loop(model, K, unmodelled=unmodelled)
        label = "parametric + unmodelled" if unmodelled else "parametric"
        return (f"{model}, {label}", robustness.perturbation_system(loop),
                uncertainty.blocks(model, unmodelled=unmodelled))
    return build


CASES = [case("passive", False), case("slow-active", False), case("slow-active", True),
         case("full-active", False), case("full-active", True)]


if __name__ == "__main__":
    points = int(sys.argv[1]) if len(sys.argv) > 1 else 600
    bench_mu.main(CASES, omega=np.logspace(-1, 4, points))
