"""FMI 2.0 export: the model description from the metadata, the FMU checked by FMPy (an
independent FMI implementation) and simulated by it against symsusp's own simulation."""

import os
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

import symsusp
from symsusp import SymsuspError
from symsusp.export import description as desc
from symsusp.export import fmu as fmu_mod
from symsusp.sim.nonlinear import simulate_nonlinear
from symsusp.sim.roads import make_road

from .compiler import compiler

MODELS = symsusp.model_names()
needs_cc = pytest.mark.usefixtures("c_compiler")


def _xml(model, **kw):
    variables = desc.variables(model)
    return desc.model_description(model, variables, identifier_="m", description="d",
                                  sources=["a.c"], step=0.0025, stop_time=1.0,
                                  generation_tool="t", **kw), variables


@pytest.mark.parametrize("name", MODELS)
def test_description_carries_every_signal_and_parameter_of_the_metadata(name):
    model = symsusp.model(name)
    text, variables = _xml(model)
    root = ET.fromstring(text)
    by_name = {v.get("name"): v for v in root.iter("ScalarVariable")}
    defaults = dict(zip(model.parameter_names, model.vector()))
    for p in model.parameters:  # every parameter tunable, with unit, default, description
        v = by_name[p.name]
        assert (v.get("causality"), v.get("variability")) == ("parameter", "tunable")
        assert v.get("description") == p.description
        assert v[0].get("unit") == p.unit and float(v[0].get("start")) == defaults[p.name]
    inputs = [v.get("name") for v in root.iter("ScalarVariable") if v.get("causality") == "input"]
    assert inputs == list(model.disturbances) + list(model.controls)
    outputs = [v.get("name") for v in root.iter("ScalarVariable")
               if v.get("causality") == "output"]
    assert outputs == list(model.outputs)
    for o in outputs:
        assert by_name[o][0].get("unit") == model.signal(o).unit
    units = {u.get("name") for u in root.iter("Unit")}
    assert units == {v[0].get("unit") for v in by_name.values()}
    derivatives = [v for v in root.iter("ScalarVariable") if v.get("name").startswith("der(")]
    assert [d.get("name") for d in derivatives] == [f"der({s})" for s in model.states]
    structure = root.find("ModelStructure")
    n_out = len(structure.find("Outputs"))
    assert n_out == len(model.outputs)
    assert len(structure.find("Derivatives")) == len(model.states)
    assert "generationDateAndTime" not in text


def test_description_is_deterministic_and_the_guid_follows_the_content():
    model = symsusp.model("full-active")
    assert _xml(model)[0] == _xml(model)[0]
    changed = model.default_params().replace(M_b=1000.0)
    a = desc.model_description(model, desc.variables(model), identifier_="m", description="d",
                               sources=["a.c"], step=0.0025, stop_time=1.0, generation_tool="t")
    b = desc.model_description(model, desc.variables(model, changed), identifier_="m",
                               description="d", sources=["a.c"], step=0.0025, stop_time=1.0,
                               generation_tool="t")
    assert a != b and desc.guid(a) != desc.guid(b) and desc.guid(a) == desc.guid(a)


def test_controlled_variables_have_no_command_inputs():
    model = symsusp.model("full-active")
    names = [v.name for v in desc.variables(model, controlled=True) if v.causality == "input"]
    assert names == list(model.disturbances)


def test_no_compiler_is_a_clear_error_before_any_work(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)

    def no_work(*args, **kwargs):
        raise AssertionError("work started before the compiler was found")

    monkeypatch.setattr(fmu_mod, "model_function", no_work)
    with pytest.raises(SymsuspError, match="no C compiler found .*cc, gcc.*install gcc"):
        fmu_mod.build_fmu("passive", tmp_path / "p.fmu")


def test_bad_arguments_are_refused(tmp_path):
    with pytest.raises(SymsuspError, match=r"must end in \.fmu"):
        fmu_mod.build_fmu("passive", tmp_path / "p.zip")
    with pytest.raises(SymsuspError, match="step = -1.0 is not allowed"):
        fmu_mod.build_fmu("passive", tmp_path / "p.fmu", step=-1.0)
    with pytest.raises(SymsuspError, match="takes no H-infinity controller"):
        fmu_mod.build_fmu("passive", tmp_path / "p.fmu", design="full-active")


# ----------------------------------------------------------------------------- built FMUs
@pytest.fixture(scope="module")
def built(tmp_path_factory):
    compiler()
    folder = tmp_path_factory.mktemp("fmus")
    return {name: fmu_mod.build_fmu(name, folder / f"{name}.fmu") for name in MODELS}


@needs_cc
@pytest.mark.slow
def test_every_builtin_fmu_passes_fmpy_validation_and_carries_its_sources(built):
    from fmpy.validation import validate_fmu

    for name, path in built.items():
        assert validate_fmu(str(path)) == [], name
        ident = desc.identifier(name)
        entries = set(zipfile.ZipFile(path).namelist())
        assert f"binaries/{fmu_mod.platform_folder()}/{ident}.so" in entries
        assert {f"sources/{s}" for s in ("symsusp_fmu.c", f"{ident}_model.c",
                                          "fmi2Functions.h", "symsusp_fmu_config.h")} <= entries


@needs_cc
@pytest.mark.slow
def test_export_is_deterministic(built, tmp_path):
    again = fmu_mod.build_fmu("passive", tmp_path / "again.fmu")
    first, second = zipfile.ZipFile(built["passive"]), zipfile.ZipFile(again)
    for entry in first.namelist():
        if entry.startswith("binaries/"):
            continue  # the compiler's output is not part of the promise
        assert first.read(entry) == second.read(entry), entry


def _fmpy_inputs(model, road):
    """The held (zero-order-hold) road as an FMPy input table: a step at every sample."""
    rows = []
    for k in range(len(road.t)):
        if k:
            rows.append((road.t[k], *road.w[k - 1]))
        rows.append((road.t[k], *road.w[k]))
    dtype = [("time", float)] + [(n, float) for n in model.disturbances]
    return np.array(rows, dtype=dtype)


def _at_samples(result, names, n):
    """FMPy's states at the sample times (at an input event it records twice: keep the last)."""
    t = result["time"]
    keep = np.r_[t[1:] != t[:-1], True]
    out = {s: result[s][keep] for s in names}
    assert all(len(v) == n for v in out.values())
    return out


def _fmpy(path, model, road, kind, start_values=None):
    import fmpy

    result = fmpy.simulate_fmu(str(path), fmi_type=kind, stop_time=float(road.t[-1]),
                               output_interval=road.dt, input=_fmpy_inputs(model, road),
                               output=list(model.states), relative_tolerance=RTOL_ME,
                               start_values=start_values or {})
    return _at_samples(result, model.states, len(road.t))


def _worst(states, reference):
    """Largest state error relative to that state's peak in the reference."""
    return max(float(np.max(np.abs(states[s] - reference.states[s]))
                     / max(np.max(np.abs(reference.states[s])), 1e-12)) for s in states)


# Tolerances of the trajectories (largest error relative to each state's peak).  symsusp
# integrates with CVODES at rtol 1e-10/atol 1e-12.  Co-simulation is RK4 at h = 0.25 ms:
# global error ~ (|lambda| h)^4 ~ 1e-7 for the 80 rad/s wheel hop; seen 5e-9, TOL_CS = 1e-6.
# Model exchange runs FMPy's CVode, restarted at each of the 800 input steps; its error
# scales with its rtol (seen 1.3e-4 at rtol 1e-8, 2.5e-6 at rtol 1e-10: the integrator's,
# not a model difference), so it runs at RTOL_ME = 1e-10 with TOL_ME = 2e-5 (margin 8).
# Both are far below the effect of the 10 % parameter change tested below (> 1e-2), so the
# comparison can fail.
RTOL_ME = 1e-10
TOL = {"ModelExchange": 2e-5, "CoSimulation": 1e-6}


@needs_cc
@pytest.mark.slow
@pytest.mark.parametrize("road_name", ["bump", "smooth"])
@pytest.mark.parametrize("kind", ["ModelExchange", "CoSimulation"])
def test_fmpy_simulation_equals_symsusp(built, road_name, kind):
    model = symsusp.model("passive")
    road = make_road(road_name, duration=2.0, model=model, seed=7)
    reference = simulate_nonlinear(model, road)
    states = _fmpy(built["passive"], model, road, kind)
    assert _worst(states, reference) < TOL[kind]


@needs_cc
@pytest.mark.slow
def test_a_changed_fmi_parameter_changes_the_result_as_in_symsusp(built):
    model = symsusp.model("passive")
    road = make_road("bump", duration=2.0, model=model)
    params = model.default_params()
    changed = params.replace(k_bf=1.1 * params.values["k_bf"], M_b=0.9 * params.values["M_b"])
    reference = simulate_nonlinear(model, road, params=changed)
    start = {"k_bf": changed.values["k_bf"], "M_b": changed.values["M_b"]}
    for kind in ("ModelExchange", "CoSimulation"):
        states = _fmpy(built["passive"], model, road, kind, start_values=start)
        assert _worst(states, reference) < TOL[kind], kind
    default = simulate_nonlinear(model, road, params=params)
    assert _worst(states, default) > 1e2 * max(TOL.values())  # the change itself is far above tolerance


@needs_cc
def test_the_export_modules_doctests_run():
    import doctest

    from symsusp.export import description, fmu

    for module in (description, fmu):
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert result.failed == 0 and result.attempted > 0, module.__name__


@needs_cc
def test_cli_export_fmu(tmp_path, capsys):
    from symsusp import cli

    out = tmp_path / "sub" / "q.fmu"
    assert cli.main(["-q", "export", "fmu", "quarter-car", "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    assert "modelDescription.xml" in zipfile.ZipFile(out).namelist()


def test_cli_export_fmu_refuses_a_bad_out_before_any_work(tmp_path, monkeypatch, capsys):
    from symsusp import cli

    monkeypatch.setattr(fmu_mod, "model_function", lambda *a, **k: 1 / 0)
    (tmp_path / "file").write_text("x")
    assert cli.main(["-q", "export", "fmu", "passive", "--out",
                     str(tmp_path / "file" / "p.fmu")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("symsusp: error: output folder") and "Traceback" not in err


@pytest.mark.parametrize("name", ["full-car-active", "semi-active", "slow-active"])
def test_units_are_declared_in_si_base_units_and_derivatives_divide_by_seconds(name):
    model = symsusp.model(name)
    root = ET.fromstring(_xml(model)[0])
    base = {u.get("name"): {k: int(v) for k, v in u.find("BaseUnit").attrib.items()}
            for u in root.iter("Unit")}
    # a force is kg m/s^2 and a damping coefficient a force per speed, written out here
    assert base.get("N") in (None, {"kg": 1, "m": 1, "s": -2})
    assert base.get("N s/m") in (None, {"kg": 1, "s": -1})
    variables = {v.get("name"): v[0].get("unit") for v in root.iter("ScalarVariable")}
    for state in model.states:
        x, dx = dict(base[variables[state]]), dict(base[variables[f"der({state})"]])
        x["s"] = x.get("s", 0) - 1
        assert {k: v for k, v in x.items() if v} == dx, state


@needs_cc
@pytest.mark.slow
def test_a_wrong_guid_is_refused_at_instantiation(built, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model

    md = read_model_description(str(built["passive"]))
    unzipped = extract(str(built["passive"]), str(tmp_path / "x"))
    good = FMU2Model(guid=md.guid, unzipDirectory=unzipped,
                     modelIdentifier=md.modelExchange.modelIdentifier, instanceName="ok")
    good.instantiate()
    good.freeInstance()
    bad = FMU2Model(guid="{00000000-0000-0000-0000-000000000001}", unzipDirectory=unzipped,
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="bad")
    with pytest.raises(Exception, match="[Ii]nstantiate"):
        bad.instantiate()


def _held_reference(model, road, U):
    """States of the model under held road and commands, integrated here with CVODES from
    the model's CasADi dynamics (no FMU code involved)."""
    import casadi

    p = np.asarray(model.vector())
    nx, nw = len(model.states), len(model.disturbances)
    x = casadi.SX.sym("x", nx)
    q = casadi.SX.sym("q", nw + U.shape[1])
    e = casadi.DM.zeros(len(model.element_forces))
    ode = model.function("dynamics")(x, q[:nw], q[nw:], e, p)
    step = casadi.integrator("step", "cvodes", {"x": x, "p": q, "ode": ode}, 0.0, road.dt,
                             {"reltol": 1e-10, "abstol": 1e-12})
    run = step.mapaccum("run", len(road.t) - 1, ["x0"], ["xf"], {})
    X = np.zeros((nx, len(road.t)))
    X[:, 1:] = np.asarray(run(x0=np.zeros(nx), p=np.hstack([road.w, U])[:-1].T)["xf"])
    return {s: X[i] for i, s in enumerate(model.states)}


class _States:
    def __init__(self, states):
        self.states = states


@needs_cc
@pytest.mark.slow
@pytest.mark.parametrize("name", [m for m in MODELS if symsusp.model(m).controls])
def test_command_inputs_drive_the_fmu_as_the_models_equations_say(built, name):
    """Every actuated model, seeded random held commands within the declared ranges, on
    the bump: FMPy's co-simulation against CVODES on the model's own dynamics."""
    import fmpy

    model = symsusp.model(name)
    road = make_road("bump", duration=1.0, model=model)
    rng = np.random.default_rng(5)
    # commands held over 50 ms, within the actuator's range (a damper: 0 .. 2 kN s/m)
    ranges = np.array([a.command_range or 2000.0 for a in model.actuators])
    low = np.array([0.0 if a.kind == "damper" else -1.0 for a in model.actuators])
    blocks = rng.uniform(low, 1.0, size=(len(road.t) // 20 + 1, len(ranges))) * ranges
    U = np.repeat(blocks, 20, axis=0)[:len(road.t)]
    rows = []
    for k in range(len(road.t)):
        if k:
            rows.append((road.t[k], *road.w[k - 1], *U[k - 1]))
        rows.append((road.t[k], *road.w[k], *U[k]))
    table = np.array(rows, dtype=[("time", float)]
                     + [(n, float) for n in model.disturbances + model.controls])
    result = fmpy.simulate_fmu(str(built[name]), fmi_type="CoSimulation",
                               stop_time=float(road.t[-1]), output_interval=road.dt,
                               input=table, output=list(model.states))
    states = _at_samples(result, model.states, len(road.t))
    reference = _States(_held_reference(model, road, U))
    assert _worst(states, reference) < TOL["CoSimulation"]
    # the commands matter: without them the result is far away
    free = _States(_held_reference(model, road, np.zeros_like(U)))
    assert _worst(states, free) > 1e2 * TOL["CoSimulation"]


def _docs_rebuild_command():
    """The command of docs/fmi.md that builds the binary from sources/ (split into words)."""
    import re
    import shlex
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "fmi.md").read_text()
    found = re.findall(r"`(cc [^`\n]*symsusp_fmu\.c[^`\n]*)`", text)
    assert len(found) == 1, found
    return shlex.split(found[0])


def _exported(binary):
    """The names of the functions a shared library exports (its dynamic symbol table)."""
    import shutil
    import subprocess

    nm = shutil.which("nm")
    if nm is None:
        message = "no nm (binutils, installed with gcc) to list a binary's exported symbols"
        if os.environ.get("SYMSUSP_REQUIRE_CC"):
            pytest.fail(message)
        pytest.skip(message)
    out = subprocess.run([nm, "-D", "--defined-only", str(binary)], check=True,
                         capture_output=True, text=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


@needs_cc
@pytest.mark.slow
def test_the_sources_inside_build_the_fmu_again(built, tmp_path, c_compiler):
    """What another platform would do: build the binary from sources/ with the command of
    docs/fmi.md alone, and get the same simulation; the binary exports the FMI 2.0
    functions and nothing else."""
    import re
    import subprocess

    model = symsusp.model("slow-active")
    ident = desc.identifier(model.name)
    entries = {n: zipfile.ZipFile(built[model.name]).read(n)
               for n in zipfile.ZipFile(built[model.name]).namelist()}
    src = tmp_path / "sources"
    src.mkdir()
    for name, data in entries.items():
        if name.startswith("sources/"):
            (src / name.split("/", 1)[1]).write_bytes(data)
    command = [c_compiler] + [w.replace("<id>", ident) for w in _docs_rebuild_command()[1:]]
    assert "-fvisibility=hidden" in command and "-o" in command
    subprocess.run(command, check=True, capture_output=True, cwd=tmp_path)
    binary = tmp_path / f"{ident}.so"
    # exactly the functions the FMI 2.0 header declares
    header = (src / "fmi2Functions.h").read_text()
    declared = set(re.findall(r"^FMI2_DECLARE\((fmi2\w+)\)", header, re.MULTILINE))
    assert len(declared) == 44  # the FMI 2.0 API: common, model exchange, co-simulation
    assert _exported(binary) == declared
    # the check can fail: without -fvisibility=hidden the CasADi functions are exported too
    leaky = [w for w in command if w != "-fvisibility=hidden"]
    leaky[leaky.index("-o") + 1] = "leaky.so"
    subprocess.run(leaky, check=True, capture_output=True, cwd=tmp_path)
    assert {s for s in _exported(tmp_path / "leaky.so") if not s.startswith("fmi2")}
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for name, data in entries.items():
            z.writestr(name, binary.read_bytes() if name.startswith("binaries/") else data)
    road = make_road("bump", duration=1.0, model=model)
    a = _fmpy(built[model.name], model, road, "CoSimulation")
    b = _fmpy(rebuilt, model, road, "CoSimulation")
    assert max(float(np.max(np.abs(a[s] - b[s]))) for s in model.states) < 1e-12


@needs_cc
@pytest.mark.slow
def test_limits_inside_the_fmu_act_as_in_symsusp(tmp_path):
    """End stops and tyre lift-off: the passive car over a bump four times the thesis'
    (12 cm) hits both; FMPy against simulate_nonlinear with the same Limits."""
    import dataclasses

    from symsusp import cli
    from symsusp.sim.nonlinear import Limits

    model = symsusp.model("passive")
    path = tmp_path / "limits.fmu"
    assert cli.main(["-q", "export", "fmu", "passive", "--limits", "typical", "--out",
                     str(path)]) == 0
    limits = Limits.typical(model)
    road = make_road("bump", duration=2.0, model=model)
    road = dataclasses.replace(road, profiles={k: 4.0 * v for k, v in road.profiles.items()})
    # other equations, so another identifier (and binary name) than the plain passive FMU's
    from fmpy import read_model_description

    ident = read_model_description(str(path)).coSimulation.modelIdentifier
    assert ident == fmu_mod.fmu_identifier(model, limits=limits) != "passive"
    assert f"binaries/{fmu_mod.platform_folder()}/{ident}.so" in zipfile.ZipFile(path).namelist()
    reference = simulate_nonlinear(model, road, limits=limits)
    assert np.max(np.abs(reference["F_stop_f"])) > 100.0  # the stop is hit
    assert np.min(reference["tyre_f_force"]) == 0.0  # the wheel leaves the ground
    # The force laws have kinks (fmax): a fixed RK4 step across one is only first-order
    # accurate there (seen 2.6e-5), CVode restarts its order (seen 4e-7); 4x margins.
    for kind, tol in (("CoSimulation", 1e-4), ("ModelExchange", 2e-6)):
        assert _worst(_fmpy(path, model, road, kind), reference) < tol, kind
    assert _worst(_fmpy(path, model, road, "CoSimulation"),
                  simulate_nonlinear(model, road)) > 0.1  # the limits matter here


@needs_cc
@pytest.mark.slow
def test_command_saturation_inside_the_fmu(tmp_path):
    import fmpy

    from symsusp.sim.nonlinear import Limits

    model = symsusp.model("full-active")
    u_max = 2000.0
    path = fmu_mod.build_fmu(model, tmp_path / "sat.fmu", limits=Limits(u_max=u_max))
    road = make_road("bump", duration=1.0, model=model)
    U = np.repeat(np.random.default_rng(9).uniform(-2, 2, (len(road.t) // 20 + 1, 2)) * u_max,
                  20, axis=0)[:len(road.t)]
    rows = []
    for k in range(len(road.t)):
        if k:
            rows.append((road.t[k], *road.w[k - 1], *U[k - 1]))
        rows.append((road.t[k], *road.w[k], *U[k]))
    table = np.array(rows, dtype=[("time", float)]
                     + [(n, float) for n in model.disturbances + model.controls])
    result = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=float(road.t[-1]),
                               output_interval=road.dt, input=table,
                               output=list(model.states) + ["cmd_f"])
    states = _at_samples(result, model.states, len(road.t))
    clipped = np.clip(U, -u_max, u_max)  # saturation written out here
    assert _worst(states, _States(_held_reference(model, road, clipped))) < TOL["CoSimulation"]
    cmd = _at_samples(result, ["cmd_f"], len(road.t))["cmd_f"]
    # FMPy records a co-simulation's outputs at t_k before it sets the inputs of t_k
    assert np.max(np.abs(cmd)) == u_max and np.array_equal(cmd[1:], clipped[:-1, 0])
