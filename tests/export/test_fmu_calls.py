"""The FMU's calling sequence (the FMI 2.0 state machines), its log categories, its
parameters and its identifier, checked call by call through FMPy's ctypes layer."""

import re
from ctypes import byref, c_double, c_int, c_void_p

import numpy as np
import pytest

import symsusp
from symsusp.export import fmu as fmu_mod
from symsusp.sim.nonlinear import Limits

from .compiler import compiler
from .fmi_calls import Instance

fmi2EventInfo = pytest.importorskip("fmpy.fmi2").fmi2EventInfo

ERROR = 3  # fmi2Error
DT = 0.0025


@pytest.fixture(scope="module")
def passive(tmp_path_factory):
    compiler()
    return fmu_mod.build_fmu("passive", tmp_path_factory.mktemp("calls") / "passive.fmu")


def _started(path, folder, **kw):
    s = Instance(path, folder, **kw)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.fmu.exitInitializationMode()
    return s


def _restart(s, start=0.0, exit=True):
    """Back to a fresh run: reset, set up at ``start``, initialize (and exit it)."""
    s.fmu.reset()
    s.fmu.setupExperiment(startTime=start)
    s.fmu.enterInitializationMode()
    if exit:
        s.fmu.exitInitializationMode()


def _refused(s, call, *args, match, **kwargs):
    """``call(*args, **kwargs)`` returns fmi2Error and logs one message matching ``match``."""
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException) as info:
        call(*args, **kwargs)
    assert info.value.status == ERROR
    errors = s.errors()
    assert len(errors) == 1 and re.search(match, errors[0]), errors


def test_do_step_refuses_a_step_size_not_above_zero_and_a_wrong_time(passive, tmp_path):
    s = _started(passive, tmp_path)
    _refused(s, s.fmu.doStep, 0.0, 0.0, match=r"communicationStepSize = 0 is not allowed; it "
                                               r"must be > 0")
    # an error leaves the instance in the error state: only getters, reset and free
    _refused(s, s.fmu.doStep, 0.0, DT, match="fmi2DoStep is not allowed in state error")
    assert np.isfinite(s.get("z_b")[0])  # a getter still answers
    _restart(s)
    s.fmu.doStep(0.0, DT)
    _refused(s, s.fmu.doStep, 0.5 * DT, DT,
             match=r"currentCommunicationPoint = 0.00125 is not the FMU's time 0.0025")
    _restart(s, start=1.0)
    _refused(s, s.fmu.doStep, 0.0, DT, match=r"is not the FMU's time 1 ")
    _restart(s)
    _refused(s, s.fmu.doStep, 0.0, -DT, match=r"communicationStepSize = -0.0025 is not allowed")
    s.free()


def test_calls_in_the_wrong_state_are_errors(passive, tmp_path):
    s = Instance(passive, tmp_path)
    _refused(s, s.fmu.doStep, 0.0, DT, match="fmi2DoStep is not allowed in state instantiated")
    s.fmu.reset()
    _refused(s, s.get, "z_b", match="fmi2GetReal is not allowed in state instantiated")
    s.fmu.reset()
    _refused(s, s.fmu.exitInitializationMode,
             match="fmi2ExitInitializationMode is not allowed in state instantiated")
    _restart(s, exit=False)
    _refused(s, s.fmu.setupExperiment, None, 0.0,
             match="fmi2SetupExperiment is not allowed in state initializationMode")
    _restart(s, exit=False)
    s.set(z_b=0.01)  # a state's start value: allowed before the end of initialization
    s.fmu.exitInitializationMode()
    assert s.get("z_b") == [0.01]
    # a model-exchange function on a co-simulation instance (called through the binary's
    # symbol: FMPy's co-simulation class does not offer it)
    assert _raw(s, "fmi2NewDiscreteStates", byref(fmi2EventInfo())) == ERROR
    assert any("fmi2NewDiscreteStates is not allowed in state stepComplete" in t
               for t in s.errors())
    _restart(s)
    # after initialization a state is no longer set, nor an output ever
    _refused(s, s.set, match=r"value reference 0 \(a state\) cannot be set in state "
                             r"stepComplete", z_b=0.0)
    _restart(s)
    s.set(h_f=0.01, k_bf=30000.0)  # an input and a tunable parameter: allowed
    _refused(s, s.set, match=r"\(an output\) cannot be set", heave_acc=0.0)
    _restart(s)
    s.fmu.doStep(0.0, DT)
    s.fmu.terminate()
    _refused(s, s.fmu.doStep, DT, DT, match="fmi2DoStep is not allowed in state terminated")
    s.free()


def _raw(s, name, *args):
    """The status of the FMU's function ``name`` called directly on the instance."""
    function = getattr(s.fmu.dll, name)
    function.restype = c_int
    return function(c_void_p(s.fmu.component), *args)


def test_model_exchange_state_machine(passive, tmp_path):
    s = Instance(passive, tmp_path, kind="ModelExchange")
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    _refused(s, s.fmu.enterContinuousTimeMode,
             match="fmi2EnterContinuousTimeMode is not allowed in state initializationMode")
    _restart(s, exit=False)
    s.fmu.exitInitializationMode()  # -> event mode
    _refused(s, s.fmu.setContinuousStates, (c_double * 8)(), 8,
             match="fmi2SetContinuousStates is not allowed in state eventMode")
    _restart(s)
    s.fmu.newDiscreteStates()
    s.fmu.enterContinuousTimeMode()
    s.set(h_f=0.01)  # an input in continuous-time mode: allowed
    _refused(s, s.set, match=r"\(a tunable parameter\) cannot be set in state "
                             r"continuousTimeMode", k_bf=30000.0)
    s.free()


def test_set_debug_logging_honours_its_categories(passive, tmp_path):
    from fmpy.fmi1 import FMICallException

    s = Instance(passive, tmp_path)
    declared = [c.name for c in s.description.logCategories]
    assert declared == ["logStatusError", "logAll"]

    def make_error():  # an error, then back to a running instance
        with pytest.raises(FMICallException):
            s.fmu.doStep(0.0, 0.0)
        s.fmu.reset()
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.exitInitializationMode()

    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.fmu.exitInitializationMode()
    # loggingOn = False at instantiation: errors are logged, nothing else
    make_error()
    assert [(st, cat) for st, cat, _ in s.messages] == [(ERROR, "logStatusError")]
    s.messages.clear()
    # logAll: every message (state changes too)
    s.fmu.setDebugLogging(True, ["logAll"])
    make_error()
    categories = {cat for _, cat, _ in s.messages}
    assert categories == {"logStatusError", "logAll"}
    assert any("state initializationMode" in text for _, _, text in s.messages)
    s.messages.clear()
    # both off: silence, even for an error
    s.fmu.setDebugLogging(False, ["logAll", "logStatusError"])
    make_error()
    assert s.messages == []
    # errors only
    s.fmu.setDebugLogging(True, ["logStatusError"])
    make_error()
    assert [(st, cat) for st, cat, _ in s.messages] == [(ERROR, "logStatusError")]
    s.messages.clear()
    # no category named: all of them
    s.fmu.setDebugLogging(False, [])
    make_error()
    assert s.messages == []
    s.fmu.setDebugLogging(True, [])
    make_error()
    assert {cat for _, cat, _ in s.messages} == {"logStatusError", "logAll"}
    s.messages.clear()
    # an unknown category is refused, naming it
    with pytest.raises(FMICallException):
        s.fmu.setDebugLogging(True, ["logEvents"])
    assert any('"logEvents" is not one of this FMU\'s' in t for t in s.errors())
    s.free()


def test_the_passive_fmu_exposes_only_the_parameters_its_equations_use(passive, tmp_path):
    """The passive car has no actuator: its family's actuator bandwidths and damping are not
    FMI parameters, nor is gravity without limits (the weight and the static spring preload
    cancel in the equations about the equilibrium); every parameter it does expose changes
    its derivatives."""
    model = symsusp.model("passive")
    s = Instance(passive, tmp_path, kind="ModelExchange")
    names = [v.name for v in s.description.modelVariables if v.causality == "parameter"]
    dropped = {"omega_lpf_f", "omega_lpf_r", "zeta_lpf_f", "zeta_lpf_r", "omega_fa_f",
               "omega_fa_r", "g"}
    assert names == [p for p in model.parameter_names if p not in dropped]
    # the dropped ones change nothing in the model's equations (evaluated here in CasADi)
    fn = fmu_mod.model_function(model, "f")
    rng = np.random.default_rng(3)
    x, w = rng.normal(0, 0.01, len(model.states)), rng.normal(0, 0.01, 2)
    p = np.asarray(model.vector())
    base = [np.asarray(r) for r in fn(x, w, [], p)]
    for name in dropped:
        q = p.copy()
        q[model.parameter_names.index(name)] *= 2.0
        for a, b in zip(base, fn(x, w, [], q)):  # equal, up to the rounding of g's cancellation
            assert np.max(np.abs(a - np.asarray(b))) <= 1e-12 * np.max(np.abs(a)), name
    # with tyre lift-off the static tyre load, and so gravity, does matter
    lifted = fmu_mod.model_function(model, "f", Limits(tyre_lift_off=True))
    assert "g" in fmu_mod.used_parameters(model, lifted, smooth=False)
    # every exposed one changes the FMU's derivatives at a state away from equilibrium
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**dict(zip(model.states, x)))
    s.fmu.exitInitializationMode()
    s.fmu.newDiscreteStates()
    s.fmu.enterContinuousTimeMode()
    s.set(h_f=w[0], h_r=w[1])
    derivatives = [f"der({n})" for n in model.states]
    reference = np.array(s.get(*derivatives))
    s.fmu.enterEventMode()  # parameters are tuned in event mode
    for name in names:
        value = s.get(name)[0]
        s.set(**{name: 1.1 * value})
        changed = np.array(s.get(*derivatives))
        s.set(**{name: value})
        assert np.max(np.abs(changed - reference)) > 1e-6 * np.max(np.abs(reference)), name
    s.free()


def test_limits_give_the_fmu_its_own_identifier():
    model = symsusp.model("passive")
    typical = fmu_mod.fmu_identifier(model, limits=Limits.typical(model))
    other = fmu_mod.fmu_identifier(model, limits=Limits(tyre_lift_off=True))
    assert fmu_mod.fmu_identifier(model) == "passive"
    assert fmu_mod.fmu_identifier(model, limits=Limits()) == "passive"  # no limits: none
    assert typical.startswith("passive_limits_") and other.startswith("passive_limits_")
    assert len({typical, other}) == 2
    assert typical == fmu_mod.fmu_identifier(model, limits=Limits.typical(model))  # stable
