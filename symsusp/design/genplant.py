"""Generalized plants for H-infinity synthesis, and the closed loops they lead to.

A :class:`WeightSpec` names the weight gains of thesis section 3.5; :func:`generalized_plant`
assembles, from a derived plant (``slow-active``, ``full-active`` or ``full-active-ideal``),

* inputs ``w``: unit-intensity road noise (``xi_f, xi_r`` or, with the Padé road, ``xi``),
  unit sensor noises ``n_y_*`` (scaled by the Table 3.1 levels), then ``u = (u_f, u_r)``;
* outputs ``z``: the weighted performance outputs of eq. (2.25a) ``e_tyre_f, ...,
  e_cmd_r``, then ``y``: the noisy measurements of eq. (2.25b) ``y_heave_acc, ...``.

So ``K`` (from the last 7 outputs to the last 2 inputs) is what
:func:`symsusp.hinf.synthesize` designs, and :func:`closed_loop` wires it to the physical
plant for simulation.

Road models (``WeightSpec.road``)
---------------------------------
``'independent'``
    front and rear road heights are independent shaped noises with the same spectrum
    (ignores that the rear wheel follows the front; the usual, conservative choice).
``'pade'``
    one shaped noise drives the front; the rear sees it delayed by ``t_d = (l_f + l_r)/V``
    through a Padé approximation of order ``pade_order`` (``control.pade``): the controller
    may then use preview of the rear input from the front wheel's response.

Examples
--------
>>> from symsusp.design.genplant import WeightSpec, generalized_plant
>>> P = generalized_plant("full-active", WeightSpec.thesis_like("full-active"))
>>> P.output_labels[-7:][:2], P.input_labels[-2:]
(['y_heave_acc', 'y_pitch_acc'], ['u_f', 'u_r'])
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import control
import numpy as np

from ..errors import SymsuspError
from ..model import names
from ..model.params import VehicleParams
from ..model.plants import plant
from ..sim import roads
from . import weights

ACTIVE_MODELS = ("slow-active", "full-active", "full-active-ideal")


@dataclass(frozen=True)
class WeightSpec:
    """Gains of the thesis' weighting filters (section 3.5) and the road model.

    Attributes
    ----------
    heave, pitch : float
        ``w_zs`` of the ISO 2631 fit (3.12) on heave and pitch acceleration.
    tyre : float
        ``w_zt`` of the tyre-compression weight (3.13), front and rear.
    travel : float
        ``w_z`` of the suspension-travel weight (3.15), front and rear.
    effort : float
        ``w_Fact`` of the actuator-effort weight (3.14), front and rear (unit of the
        command: 1/m for the slow-active, 1/N for the full-active).
    iso_order : int
        2 for the thesis' second-order ISO fit (3.12), 5 for the fifth-order fit (3.1).
    road, pade_order, design_road : str, int, str
        Road model (see module docs), Padé order, and the road whose spectrum shapes
        the disturbance (``'smooth'`` or ``'rough'``).
    effort_corner_hz : float
        Where the effort weight (3.14) starts to rise (thesis: 30 Hz); its roll-off keeps
        the thesis' ratio 200/30 above it.
    """

    heave: float
    pitch: float
    tyre: float
    travel: float
    effort: float
    iso_order: int = 2
    road: str = "independent"
    pade_order: int = 2
    design_road: str = "smooth"
    effort_corner_hz: float = weights.EFFORT_CORNER_HZ

    def __post_init__(self):
        for key in ("heave", "pitch", "tyre", "travel", "effort"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value < 0:
                raise SymsuspError(f"weight {key} = {value!r} is not allowed; it must be a "
                                   "finite number >= 0")
        if self.iso_order not in (2, 5):
            raise SymsuspError(f"weight iso_order = {self.iso_order!r} is not allowed; use 2 or 5")
        if self.road not in ("independent", "pade"):
            raise SymsuspError(f"weight road = {self.road!r} is not allowed; use 'independent' "
                               "or 'pade'")
        if not (isinstance(self.pade_order, int) and 1 <= self.pade_order <= 10):
            raise SymsuspError(f"weight pade_order = {self.pade_order!r} is not allowed; "
                               "use an integer 1..10")
        weights.effort_coefficients(self.effort_corner_hz, self.effort_rolloff_hz)
        if self.design_road not in roads.THESIS_RANDOM_ROADS:
            raise SymsuspError(f"weight design_road = {self.design_road!r} is not allowed; use "
                               f"one of {', '.join(roads.THESIS_RANDOM_ROADS)}")

    @property
    def effort_rolloff_hz(self) -> float:
        return self.effort_corner_hz * weights.EFFORT_ROLLOFF_HZ / weights.EFFORT_CORNER_HZ

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "WeightSpec":
        allowed = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise SymsuspError(f"unknown weight field(s) {', '.join(unknown)}; allowed: "
                               f"{', '.join(sorted(allowed))}")
        return cls(**data)

    @classmethod
    def thesis_like(cls, model: str) -> "WeightSpec":
        """A starting point: unit comfort weights, tyre/travel scaled to mm, effort to units."""
        effort = 1.0 if model == "slow-active" else 1e-3
        return cls(heave=1.0, pitch=1.0, tyre=100.0, travel=10.0, effort=effort * 10.0)


def _check_active(model: str) -> str:
    names.check_model(model)
    if model not in ACTIVE_MODELS:
        raise SymsuspError(f"model {model!r} has no actuator to control; choose one of "
                           f"{', '.join(ACTIVE_MODELS)}")
    return model


def _renamed(sys: control.StateSpace, outputs=None, inputs=None, name=None):
    return control.ss(sys.A, sys.B, sys.C, sys.D, dt=0,
                      inputs=inputs or sys.input_labels, outputs=outputs or sys.output_labels,
                      states=sys.state_labels if sys.nstates else None, name=name or sys.name)


def road_input(spec: WeightSpec, params: VehicleParams) -> control.StateSpace:
    """Shaped road: unit-intensity noise -> ``h_f, h_r`` for the chosen road model."""
    base = roads.shaping_filter(spec.design_road)
    if spec.road == "independent":
        front = control.ss(base.A, base.B, base.C, base.D, inputs=["xi_f"], outputs=["h_f"],
                           states=["road_f.h"], name="road_f")
        rear = control.ss(base.A, base.B, base.C, base.D, inputs=["xi_r"], outputs=["h_r"],
                          states=["road_r.h"], name="road_r")
        return weights.diag(front, rear, name="road")
    speed = roads.default_speed(spec.design_road)
    delay = (params.l_f + params.l_r) / speed
    num, den = control.pade(delay, spec.pade_order)
    pade = control.ss(control.tf(num, den))
    front = control.ss(base.A, base.B, base.C, base.D, inputs=["xi"], outputs=["h_f"],
                       states=["road.h"], name="road_f")
    delayed = control.ss(pade.A, pade.B, pade.C, pade.D, inputs=["h_f"], outputs=["h_r"],
                         states=[f"pade.x{i}" for i in range(pade.nstates)], name="pade")
    return control.interconnect([front, delayed], inplist=["xi"], outlist=["h_f", "h_r"],
                                inputs=["xi"], outputs=["h_f", "h_r"], name="road")


def performance_weights(model: str, spec: WeightSpec) -> control.StateSpace:
    """Diagonal weights on ``z`` (eq. 2.25a), outputs named ``e_<z>``."""
    iso = weights.iso2631_second if spec.iso_order == 2 else weights.iso2631_fifth
    parts = [
        weights.tyre(spec.tyre, ["tyre_f", "tyre_r"]),
        iso(spec.heave, "heave_acc"),
        iso(spec.pitch, "pitch_acc"),
        weights.travel(spec.travel, ["travel_f", "travel_r"]),
        weights.effort(spec.effort, ["cmd_f", "cmd_r"], corner_hz=spec.effort_corner_hz,
                       rolloff_hz=spec.effort_rolloff_hz),
    ]
    W = weights.diag(*parts, name="W_perf")
    order = [f"e_{n}" for n in names.performance(model)]
    if W.output_labels != order:  # the stacking above follows eq. (2.25a)
        raise AssertionError(f"weight order {W.output_labels} != {order}")
    return W


def generalized_plant(model: str, spec: WeightSpec, params: VehicleParams | None = None
                      ) -> control.StateSpace:
    """The generalized plant ``P`` of ``model`` with weights ``spec`` (see module docs)."""
    _check_active(model)
    params = VehicleParams() if params is None else params
    G = plant(model, params, monitor=False)
    clean = [f"clean_{n}" for n in names.measured(model)]
    G = _renamed(G, outputs=list(names.performance(model)) + clean)
    road = road_input(spec, params)
    noise = weights.noise(params, names.measured(model))
    W = performance_weights(model, spec)
    sums = [control.summing_junction(inputs=[c, f"noise_{m}"], output=m, name=f"sum_{m}")
            for c, m in zip(clean, names.measured(model))]
    w_in = road.input_labels + noise.input_labels
    inputs = w_in + list(names.controls(model))
    outputs = W.output_labels + list(names.measured(model))
    P = control.interconnect([road, G, noise, W, *sums], inplist=inputs, outlist=outputs,
                             name=f"P_{model}")
    P = control.ss(P.A, P.B, P.C, P.D, inputs=inputs, outputs=outputs, states=P.state_labels,
                   name=f"P_{model}")
    return P


def noise_inputs(model: str, params: VehicleParams) -> dict[str, float]:
    """Per-sample RMS of the sensor-noise inputs ``noise_y_*`` of the closed loop (Table 3.1)."""
    return {f"noise_{m}": params.noise[m] for m in names.measured(model)}


def sizes(model: str) -> tuple[int, int]:
    """``(nmeas, ncon)`` of the generalized plant of ``model``."""
    return len(names.measured(model)), len(names.controls(model))


def closed_loop(model: str, K: control.StateSpace | None, params: VehicleParams | None = None
                ) -> control.StateSpace:
    """The physical closed loop for simulation.

    Inputs: ``h_f, h_r`` then the additive measurement noises ``noise_y_*`` [signal
    units]; outputs: every output of ``symsusp.plant(model)`` (``z``, ``y`` clean,
    monitor) and, for active models, the commands are the ``cmd_*`` outputs.  With
    ``model == 'passive'`` (``K`` must be ``None``) the noise inputs are absent.
    """
    params = VehicleParams() if params is None else params
    G = plant(model, params)
    if model == "passive":
        if K is not None:
            raise SymsuspError("the passive car takes no controller; pass K=None")
        return G
    _check_active(model)
    if K is None:
        raise SymsuspError(f"model {model!r} needs a controller K")
    expected = (len(names.controls(model)), len(names.measured(model)))
    if (K.noutputs, K.ninputs) != expected:
        raise SymsuspError(f"controller K has {K.ninputs} inputs and {K.noutputs} outputs; "
                           f"{model!r} needs {expected[1]} inputs (the measurements "
                           f"{', '.join(names.measured(model))}) and {expected[0]} outputs")
    measured = list(names.measured(model))
    if list(K.input_labels) != measured or list(K.output_labels) != list(names.controls(model)):
        K = control.ss(K.A, K.B, K.C, K.D, inputs=measured, outputs=list(names.controls(model)),
                       states=[f"K.x{i}" for i in range(K.nstates)] or None, name="K")
    clean = [f"clean_{n}" for n in measured]
    outs = list(G.output_labels)
    G2 = _renamed(G, outputs=[f"clean_{n}" if n in measured else n for n in outs])
    sums = [control.summing_junction(inputs=[c, f"noise_{m}"], output=m, name=f"sum_{m}")
            for c, m in zip(clean, measured)]
    inputs = list(names.disturbances(model)) + [f"noise_{m}" for m in measured]
    # the measured outputs of the closed loop are the clean (noise-free) plant outputs
    outlist = [f"clean_{n}" if n in measured else n for n in outs]
    CL = control.interconnect([G2, K, *sums], inplist=inputs, outlist=outlist,
                              inputs=inputs, outputs=outs, name=f"CL_{model}")
    return control.ss(CL.A, CL.B, CL.C, CL.D, inputs=inputs, outputs=outs,
                      states=CL.state_labels, name=f"CL_{model}")


def closed_loop_poles(model: str, K, params: VehicleParams | None = None) -> np.ndarray:
    """Eigenvalues of the physical closed loop."""
    return np.linalg.eigvals(closed_loop(model, K, params).A)
