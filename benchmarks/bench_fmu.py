"""Benchmark: FMU build time per model, and the FMU's simulation speed in FMPy against
symsusp's own simulation of the same car and road (run on demand; needs FMPy and a C
compiler).

* **Build**: ``build_fmu`` for every built-in model (CasADi code generation, compiling,
  zipping), and the full-active closed loop (that also synthesizes the design).
* **Simulation**: the passive car on the smooth road, 10 s at 2.5 ms: symsusp's
  ``simulate_nonlinear`` (CVODES, rtol 1e-10) is the baseline of the same run; FMPy runs the FMU as
  co-simulation (the FMU's RK4 at 0.25 ms, one ``fmi2DoStep`` per sample) and as model
  exchange (FMPy's CVode at rtol 1e-10, restarted at every input step), each the median of
  three runs.

    python benchmarks/bench_fmu.py

Measured on the 2-core development machine shared with other jobs, two runs (load 5.7,
then 10.4): build 0.6 to 2.3 s per model (quarter car to full car with actuators), then
1.8 to 3.1 s; the full-active closed loop 11.3 s, then 12.0 s (synthesis included).
Simulation, second run: symsusp 6.49 s; FMPy co-simulation 7.11 s (x1.10; first run
x1.15); the FMU's doStep loop alone 0.53 s (x0.08); FMPy model exchange 22.7 s (x3.5;
first run x3.1).  So FMPy's time is its own Python per communication step (input table,
recorder), not the FMU's C.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import symsusp
from symsusp.export.fmu import build_fmu
from symsusp.sim.nonlinear import simulate_nonlinear
from symsusp.sim.roads import make_road


def _timed(fn, repeats=1):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _table(model, road):
    rows = []
    for k in range(len(road.t)):
        if k:
            rows.append((road.t[k], *road.w[k - 1]))
        rows.append((road.t[k], *road.w[k]))
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in model.disturbances])


def _direct_cs(path, model, road):
    """The FMU's fmi2DoStep called once per sample through FMPy's thin ctypes layer, no
    input table and no recorder: the cost of the FMU itself."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vr_w = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    vr_x = [v.valueReference for v in md.modelVariables if v.name in model.states]
    X = np.empty((len(road.t), len(vr_x)))
    for k in range(len(road.t) - 1):
        fmu.setReal(vr_w, list(road.w[k]))
        fmu.doStep(currentCommunicationPoint=float(road.t[k]), communicationStepSize=road.dt)
        X[k + 1] = fmu.getReal(vr_x)
    fmu.terminate()
    fmu.freeInstance()
    return X


def main() -> None:
    import fmpy

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print(f"{'FMU build':40s} {'time [s]':>9s}")
        for name in symsusp.model_names():
            seconds = _timed(lambda n=name: build_fmu(n, folder / f"{n}.fmu"))
            print(f"{name:40s} {seconds:9.2f}")
        seconds = _timed(lambda: build_fmu("full-active", folder / "loop.fmu",
                                           design="full-active"))
        print(f"{'full-active --controller full-active':40s} {seconds:9.2f}")

        model = symsusp.model("passive")
        road = make_road("smooth", duration=10.0, model=model, seed=1)
        table = _table(model, road)
        path = str(folder / "passive.fmu")
        cases = {
            "symsusp simulate_nonlinear (baseline)": lambda: simulate_nonlinear(model, road),
            "FMPy co-simulation (RK4 in the FMU)": lambda: fmpy.simulate_fmu(
                path, fmi_type="CoSimulation", stop_time=float(road.t[-1]),
                output_interval=road.dt, input=table, output=list(model.states)),
            "FMU doStep loop (FMPy's ctypes layer only)": lambda: _direct_cs(path, model,
                                                                               road),
            "FMPy model exchange (CVode rtol 1e-10)": lambda: fmpy.simulate_fmu(
                path, fmi_type="ModelExchange", stop_time=float(road.t[-1]),
                output_interval=road.dt, input=table, output=list(model.states),
                relative_tolerance=1e-10),
        }
        results = {label: _timed(fn, repeats=3) for label, fn in cases.items()}
    base = next(iter(results.values()))
    print(f"\n{'passive, smooth road, 10 s':40s} {'median [s]':>10s} {'x baseline':>10s}")
    for label, seconds in results.items():
        print(f"{label:40s} {seconds:10.3f} {seconds / base:10.2f}")


if __name__ == "__main__":
    main()
