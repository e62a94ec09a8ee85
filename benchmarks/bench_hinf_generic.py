"""Benchmark: certified bisection (symsusp.hinf.synthesize) vs control.hinfsyn.

Builds a ~24-state weighted half-car generalized plant (slow- or full-active
plant from generated/, road low-pass, thesis weights, Table 3.1 noise) and
reports time per design, gamma found, iterations and the norm the
``control.hinfsyn`` controller actually achieves, as ratios against
``control.hinfsyn`` measured in the same run.

Run: ``python benchmarks/bench_hinf_generic.py [model]``.
"""

from __future__ import annotations

import sys
import time

import control
import numpy as np

import symsusp
from symsusp import hinf, names
from symsusp.design import weights


def weighted_plant(model: str = "full-active") -> control.StateSpace:
    """A thesis-like generalized plant: w = (road noise, sensor noise), u = controls."""
    G = symsusp.plant(model)
    u_scale = 1e-3 if model == "full-active" else 1.0  # N vs m: keep weights O(1)
    road = weights.diag(*[
        control.ss([[-2 * np.pi * 2.0]], [[2 * np.pi * 2.0 * 0.01]], [[1.0]], [[0.0]],
                   inputs=[f"r_{h}"], outputs=[h], states=[f"road_{h}"], name=f"road_{h}")
        for h in names.DISTURBANCES])  # 1st-order low-pass at 2 Hz, 1 cm level
    W = weights.diag(
        weights.tyre(100.0),
        weights.iso2631_second(1.0, ["heave_acc", "pitch_acc"]),
        weights.travel(20.0),
        weights.effort(0.1 * u_scale, ["cmd_f", "cmd_r"]),
    )
    Wn = weights.noise()
    ysum = [control.summing_junction([y, f"noise_{y}"], f"{y}_m", name=f"sum_{y}")
            for y in names.MEASURED]
    w_in = [f"r_{h}" for h in names.DISTURBANCES] + [f"n_{y}" for y in names.MEASURED]
    z_out = W.output_labels
    y_out = [f"{y}_m" for y in names.MEASURED]
    P = control.interconnect(
        [G, road, W, Wn, *ysum], inplist=w_in + list(names.CONTROLS),
        outlist=z_out + y_out, inputs=w_in + list(names.CONTROLS), outputs=z_out + y_out,
        check_unused=False)
    return control.ss(P.A, P.B, P.C, P.D, inputs=P.input_labels, outputs=P.output_labels,
                      states=[s.replace(".", "_") for s in P.state_labels], name="P")


def main(model: str = "full-active") -> None:
    P = weighted_plant(model)
    nmeas, ncon = len(names.MEASURED), len(names.CONTROLS)
    print(f"plant {model}: {P.nstates} states, {P.ninputs} inputs, {P.noutputs} outputs")

    t = time.perf_counter()
    K0, _, gam0, rcond0 = control.hinfsyn(P, nmeas, ncon)
    t_base = time.perf_counter() - t
    cl0 = P.lft(K0, ncon, nmeas)
    achieved0 = float(control.linfnorm(cl0)[0])
    stable0 = bool(np.all(np.linalg.eigvals(cl0.A).real < 0))

    t = time.perf_counter()
    r = hinf.synthesize(P, nmeas, ncon, gamma_tol=1e-3)
    t_ours = time.perf_counter() - t
    t = time.perf_counter()
    rb = hinf.synthesize(P, nmeas, ncon, gamma_tol=1e-3, backoff=1.1)
    t_back = time.perf_counter() - t

    print(f"control.hinfsyn : {t_base:.3f} s  reported gamma {gam0:.6g}, achieved "
          f"{achieved0:.6g} (stable {stable0}), rcond {np.array2string(rcond0, precision=2)}")
    print(f"hinf.synthesize : {t_ours:.3f} s ({t_ours / t_base:.2f}x hinfsyn) gamma {r.gamma:.6g} "
          f"in [{r.gamma_lower:.6g}, ...], {r.iterations} SB10AD calls, "
          f"rcond {np.array2string(np.array(r.diagnostics.rcond), precision=2)}, "
          f"max|eig Ak| {r.diagnostics.controller_max_abs_eig:.3g}")
    print(f"  backoff 1.1   : {t_back:.3f} s ({t_back / t_base:.2f}x hinfsyn) "
          f"gamma {rb.gamma:.6g}, "
          f"rcond {np.array2string(np.array(rb.diagnostics.rcond), precision=2)}, "
          f"max|eig Ak| {rb.diagnostics.controller_max_abs_eig:.3g}")
    print(f"  linfnorm vs Hamiltonian: {r.diagnostics.norm_linfnorm:.9g} vs "
          f"{r.diagnostics.norm_hamiltonian}")
    print(f"  achieved-norm ratio hinfsyn/ours: {achieved0 / r.gamma:.4f}")


if __name__ == "__main__":
    main(*sys.argv[1:])
