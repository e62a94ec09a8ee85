"""Export the full-active half car with its H-infinity controller as an FMU, simulate it in
FMPy, and plot it against symsusp's own simulation of the same car.

Run from the project root (after `pip install -e ".[test]"`, which brings FMPy; needs a C
compiler)::

    python docs/examples/fmu_full_active.py [--out out/fmu-example]

It writes ``full-active.fmu`` (the closed loop: the certified controller discretized by
Tustin at 2.5 ms inside), simulates it on the bump with FMPy as model exchange (FMPy's
CVode) and as co-simulation (the FMU's own RK4), simulates symsusp's nonlinear model with
the *continuous* controller (``simulate_nonlinear(K=...)``), and plots the heave
acceleration and the front actuator force of all three.  The FMU and symsusp differ only
by the controller's sampling at 400 Hz (about 7 % of the heave peak here; the tests compare the
FMU with a sampled-data simulation of its own loop to 1e-6 or better).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

import symsusp
from symsusp import files as fileio
from symsusp.export.fmu import build_fmu
from symsusp.sim.nonlinear import simulate_nonlinear
from symsusp.sim.roads import make_road
from symsusp.study import designs


def fmpy_input(model, road):
    """The road held over each sample, as FMPy's input table (a step at every sample)."""
    rows = []
    for k in range(len(road.t)):
        if k:
            rows.append((road.t[k], *road.w[k - 1]))
        rows.append((road.t[k], *road.w[k]))
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in model.disturbances])


def main(argv=None) -> dict:
    import fmpy

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/fmu-example")
    args = parser.parse_args(argv)
    out = Path(args.out)

    # 1. the FMU of the closed loop (the design is synthesized from the stored weights)
    model = symsusp.model("full-active")
    path = build_fmu(model, out / "full-active.fmu", design="full-active")
    print("wrote", path)

    # 2. FMPy simulates it on the bump, as model exchange and as co-simulation
    road = make_road("bump", duration=2.0, model=model)
    signals = ["heave_acc", "cmd_f"]
    runs = {}
    for kind in ("ModelExchange", "CoSimulation"):
        r = fmpy.simulate_fmu(str(path), fmi_type=kind, stop_time=float(road.t[-1]),
                              output_interval=road.dt, input=fmpy_input(model, road),
                              output=signals, relative_tolerance=1e-8)
        runs[f"FMPy {kind}"] = (r["time"], {s: r[s] for s in signals})

    # 3. symsusp's own nonlinear simulation with the continuous controller
    K = designs.default_design(model).K
    own = simulate_nonlinear(model, road, K=K)
    runs["symsusp (continuous K)"] = (own.t, {s: own[s] for s in signals})

    # 4. plot both (explicit Agg figure, no pyplot state)
    fig = Figure(figsize=(8, 5))
    axes = fig.subplots(2, 1, sharex=True)
    with matplotlib.rc_context({"lines.linewidth": 0.9}):
        for label, (t, values) in runs.items():
            style = "--" if "Co" in label else "-"
            for ax, s in zip(axes, signals):
                ax.plot(t, values[s], style, label=label)
    for ax, s in zip(axes, signals):
        ax.set_ylabel(model.signal(s).axis_label)
    axes[1].set_xlabel("time [s]")
    axes[0].set_xlim(0, 1.5)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    written = fileio.write_figure(fig, out / "fmu_vs_symsusp")
    print("wrote", ", ".join(str(p) for p in written))

    peak = float(np.max(np.abs(own["heave_acc"])))
    t_me, v_me = runs["FMPy ModelExchange"]
    keep = np.r_[t_me[1:] != t_me[:-1], True]  # FMPy records twice at an input event
    diff = float(np.max(np.abs(v_me["heave_acc"][keep] - own["heave_acc"])))
    print(f"heave acceleration: peak {peak:.4g} m/s², FMU (400 Hz controller) vs symsusp "
          f"(continuous controller) differ by at most {diff:.3g} m/s² ({100 * diff / peak:.2g} "
          "% of the peak)")
    return {"peak": peak, "difference": diff}


if __name__ == "__main__":
    main()
