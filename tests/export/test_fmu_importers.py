"""The closed-loop FMU's first controller sample, whichever order the importer sets the
inputs in, and the FMU run by a second importer, libcosim (libcosimpy), against the same
independent sampled-data simulation that checks FMPy's runs."""

from types import SimpleNamespace

import numpy as np
import pytest

import symsusp
from symsusp.export.fmu import build_fmu
from symsusp.sim import SAMPLE_TIME
from symsusp.sim.nonlinear import simulate_nonlinear
from symsusp.sim.roads import make_road

from .fmi_calls import Instance
from .test_fmu import TOL, _worst
from .test_fmu_controller import _Reference, sampled_loop

needs_cc = pytest.mark.usefixtures("c_compiler")
STEP = 0.01  # a 10 mm step of the front road at t0
N = 8  # samples compared


def _step_road(model, n=N):
    dt = SAMPLE_TIME
    t = np.arange(n + 1) * dt
    w = np.zeros((n + 1, len(model.disturbances)))
    w[:, 0] = STEP
    return SimpleNamespace(t=t, w=w, dt=dt)


def _commands_in_fmpy(path, folder, model, order, kind="CoSimulation", n=N):
    """The commands over the first ``n`` samples, the front input set to STEP in ``order``:
    'initialization' (in initialization mode), 'after' (after fmi2ExitInitializationMode,
    before the first step), 'changed' (3 x STEP in initialization mode, STEP after it)."""
    dt = SAMPLE_TIME
    commands = [f"cmd_{a.name}" for a in model.actuators]
    s = Instance(path, folder, kind=kind, name=f"{kind}-{order}")
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    if order in ("initialization", "changed"):
        s.set(h_f=STEP if order == "initialization" else 3 * STEP)
    s.fmu.exitInitializationMode()
    at_rest = s.get(*commands)
    if order in ("after", "changed"):
        s.set(h_f=STEP)
    out = []
    if kind == "CoSimulation":
        for k in range(n):
            s.fmu.doStep(k * dt, dt)
            out.append(s.get(*commands))  # held over the step just made: the sample at t_k
    else:  # model exchange: the sample at t0 is the first event's
        s.fmu.newDiscreteStates()
        s.fmu.enterContinuousTimeMode()
        out.append(s.get(*commands))
    s.fmu.terminate()
    s.free()
    return np.array(at_rest), np.array(out)


@needs_cc
@pytest.mark.slow
def test_the_first_sample_sees_the_input_as_set_at_the_first_step(controlled, tmp_path):
    """Set in initialization mode, or after it and before the first fmi2DoStep (as libcosim
    does), or changed in between: the same first sample, the one at t0 with the input as
    set when the first step starts; and the same samples after it."""
    model, path, loop = controlled
    _, U = sampled_loop(model, loop, _step_road(model))  # u[k] = C xk + D y(t_k), here
    runs = {order: _commands_in_fmpy(path, tmp_path, model, order)
            for order in ("initialization", "after", "changed")}
    for order, (at_rest, commands) in runs.items():
        # before the first step the controller is at rest
        assert np.all(at_rest == 0.0), order
        # the same arithmetic on the same numbers whatever the order: equal to the bit
        assert np.array_equal(commands, runs["initialization"][1]), order
    first = runs["after"][1][0]
    # the sample at t0 is D y(t0): the reference's is the same formula summed in another
    # order, so equal to rounding (1e-12 of the command)
    assert np.max(np.abs(first - U[0])) <= 1e-12 * np.max(np.abs(U[0]))
    assert np.max(np.abs(U[0])) > 100.0  # the step at t0 does command a force (N)
    # later samples: the FMU's RK4 against CVODES between samples (test_fmu.TOL)
    commands = runs["after"][1]
    assert np.max(np.abs(commands - U[:N])) <= TOL["CoSimulation"] * np.max(np.abs(U[:N]))
    # model exchange: the first sample is taken in the first fmi2NewDiscreteStates, with
    # the input as set then (in initialization mode or in the event mode after it)
    for order in ("initialization", "after", "changed"):
        _, me = _commands_in_fmpy(path, tmp_path, model, order, kind="ModelExchange")
        assert np.max(np.abs(me[0] - U[0])) <= 1e-12 * np.max(np.abs(U[0])), order


# ----------------------------------------------------------------------------- libcosim
def _libcosim():
    return pytest.importorskip(
        "libcosimpy", reason="libcosimpy (the second FMI importer of these tests, in the "
        "[test] extra: pip install -e '.[test]') is not installed")


def _run_libcosim(path, names, inputs, dt, initial=None):
    """Co-simulation of the FMU at ``path`` in libcosim, one step of ``dt`` per row of
    ``inputs`` (``{name: values}``, set before each step through libcosim's override
    manipulator, i.e. after initialization; ``initial``: values set as libcosim's initial
    values, in initialization mode).  Returns ``{name: values}`` of ``names`` after each
    step."""
    _libcosim()
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    step_ns = round(dt * 1e9)
    assert abs(step_ns * 1e-9 - dt) < 1e-15  # libcosim counts time in integer nanoseconds
    execution = CosimExecution.from_step_size(step_size=step_ns)
    slave = CosimLocalSlave(fmu_path=str(path), instance_name="car")
    index = execution.add_local_slave(local_slave=slave)
    vr = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator=manipulator)
    for name, value in (initial or {}).items():
        execution.real_initial_value(index, vr[name], float(value))
    refs = [vr[n] for n in names]
    n_steps = len(next(iter(inputs.values())))
    rows = []
    for k in range(n_steps):
        manipulator.slave_real_values(index, [vr[n] for n in inputs],
                                      [float(v[k]) for v in inputs.values()])
        assert execution.step()
        rows.append(observer.last_real_values(index, refs))
    execution.stop()
    return {n: np.array([r[i] for r in rows]) for i, n in enumerate(names)}


@needs_cc
@pytest.mark.slow
def test_libcosim_closed_loop_equals_the_sampled_data_loop(controlled):
    """The closed loop on the bump in libcosim: states and commands as the independent
    sampled-data simulation says, to the co-simulation tolerance of the FMPy test."""
    model, path, loop = controlled
    road = make_road("bump", duration=1.0, model=model)
    X, U = sampled_loop(model, loop, road)
    commands = [f"cmd_{a.name}" for a in model.actuators]
    # the road held over each step, set before it (libcosim's order: after initialization)
    inputs = {n: road.w[:-1, i] for i, n in enumerate(model.disturbances)}
    got = _run_libcosim(path, list(model.states) + commands, inputs, road.dt)
    # after step k the states are at t_{k+1}, the commands those held over it (sample k)
    states = {s: np.r_[0.0, got[s]] for s in model.states}
    assert _worst(states, _Reference(model, X)) < TOL["CoSimulation"]
    for i, c in enumerate(commands):
        assert np.max(np.abs(got[c] - U[:-1, i])) <= TOL["CoSimulation"] * np.max(np.abs(U[:, i]))
    assert np.max(np.abs(U)) > 10.0  # the controller acts (N)


@needs_cc
@pytest.mark.slow
def test_libcosim_first_sample_in_both_orders_equals_fmpys(controlled, tmp_path):
    """The 10 mm front step at t0, as a libcosim initial value (initialization mode) or
    through its override manipulator (after initialization): the same commands, and the
    same as FMPy's."""
    model, path, _ = controlled
    commands = [f"cmd_{a.name}" for a in model.actuators]
    dt = SAMPLE_TIME
    zeros = {n: np.zeros(N) for n in model.disturbances}
    after = _run_libcosim(path, commands, {**zeros, "h_f": np.full(N, STEP)}, dt)
    initial = _run_libcosim(path, commands, {n: np.zeros(N) for n in model.disturbances[1:]},
                            dt, initial={"h_f": STEP})
    _, fmpy = _commands_in_fmpy(path, tmp_path, model, "after")
    for i, c in enumerate(commands):
        # the same binary fed the same numbers; libcosim's communication points are integer
        # nanoseconds converted to seconds, FMPy's k dt: equal to rounding (1e-12)
        scale = np.max(np.abs(fmpy[:, i]))
        assert np.max(np.abs(after[c] - fmpy[:, i])) <= 1e-12 * scale, c
        assert np.max(np.abs(initial[c] - fmpy[:, i])) <= 1e-12 * scale, c


@needs_cc
@pytest.mark.slow
def test_libcosim_passive_car_equals_symsusp(tmp_path):
    """The open-loop FMU in libcosim on the smooth road against simulate_nonlinear."""
    model = symsusp.model("passive")
    path = build_fmu(model, tmp_path / "passive.fmu")
    road = make_road("smooth", duration=2.0, model=model, seed=7)
    reference = simulate_nonlinear(model, road)
    inputs = {n: road.w[:-1, i] for i, n in enumerate(model.disturbances)}
    got = _run_libcosim(path, list(model.states), inputs, road.dt)
    assert _worst({s: np.r_[0.0, got[s]] for s in model.states}, reference) < TOL["CoSimulation"]
