"""Evaluation engine shared by ``symsusp simulate``, ``symsusp synthesize`` and ``reproduce``.

Nothing here prints; every function returns data (JSON-serializable where it is a result:
floats, lists, str keys, insertion order = the thesis' order of quantities).

Flow
----
1. :func:`default_loop` -- the open-loop plant, or the closed loop of the default design
   (:func:`symsusp.study.designs.default_design`), as a
   :class:`~symsusp.design.genplant.ClosedLoop`.
2. :func:`run_road` -- one road through one loop: the road under every track of the loop's
   model from ``seed``, sensor noise (the declared levels) from :func:`noise_seed` ``(seed)``
   on the ``noise_y_*`` inputs of a controlled loop.
3. :func:`evaluate` -- RMS, peak, Welch-PSD maximum and its frequency per quantity,
   ISO 2631-1 Wk-weighted RMS and VDV of the comfort outputs declared with ``Wk``, actuator
   effort, and per-cent change against the passive car of the family.

The quantities come from the outputs' roles, in the thesis' order: comfort, travel, road
holding, effort (:func:`quantities`).  Tables are in :mod:`symsusp.study.tables`,
frequency-domain companions in :mod:`symsusp.study.spectra`.

Examples
--------
>>> from symsusp.study import evaluation
>>> loop = evaluation.default_loop("passive")
>>> res = evaluation.run_road(loop, "bump", duration=2.0)
>>> res.dt, res.meta["road"]
(0.0025, 'bump')
>>> m = evaluation.evaluate({"passive": {"bump": res}})
>>> sorted(m["metrics"]["passive"]["bump"])
['effort', 'percent_vs_passive', 'quantities']
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..design.genplant import ClosedLoop, closed_loop
from ..errors import SymsuspError
from ..models.model import Model, as_model, pretty_unit
from ..sim import SAMPLE_TIME, metrics
from ..sim.linear import SimulationResult, simulate
from ..sim.roads import ROAD_NAMES, make_road
from ..sim.stationary import sensor_noise

__all__ = ["DURATION", "THESIS_ROADS", "Quantity", "quantities", "quantity", "check_roads",
           "default_loop", "noise_seed", "run_road", "run_all", "evaluate", "ROLE_ORDER",
           "STATS", "COMFORT_STATS", "PERCENT_STATS", "EFFORT_MEASURES", "STAT_LABELS"]

#: Default record length [s].
DURATION = 60.0
#: The three roads of the thesis' results chapter.
THESIS_ROADS: tuple[str, ...] = ("smooth", "rough", "bump")
#: Stream tag mixed into the road seed to seed the sensor noise (see :func:`noise_seed`).
NOISE_STREAM = 0x5E45
#: Order of the evaluated quantities by role (the thesis' tables).
ROLE_ORDER: tuple[str, ...] = ("comfort", "travel", "road-holding", "effort")
#: Statistics per quantity; the first three get a per-cent change against passive.
STATS: tuple[str, ...] = ("rms", "peak", "psd_max", "psd_max_freq")
COMFORT_STATS: tuple[str, ...] = ("wk_rms", "vdv")
PERCENT_STATS: tuple[str, ...] = ("rms", "peak", "psd_max", "wk_rms", "vdv")
#: Effort measures of :func:`symsusp.sim.metrics.effort_metrics` (per actuator) with units.
EFFORT_MEASURES: dict[str, tuple[str, str]] = {
    "cmd_rms": ("command RMS", "cmd"),
    "force_rms": ("actuator force RMS", "N"),
    "spring_force_rms": ("spring force k_b·u' RMS", "N"),
    "speed_rms": ("actuator speed RMS", "m/s"),
    "power_mean_positive": ("mean positive power", "W"),
    "power_rms": ("RMS power", "W"),
    "energy_positive": ("positive energy", "J"),
    "energy_abs": ("absolute energy", "J"),
}
STAT_LABELS = {"rms": "RMS", "peak": "peak", "psd_max": "PSD max", "psd_max_freq": "f(PSD max)",
               "wk_rms": "Wk RMS", "vdv": "VDV"}


@dataclass(frozen=True)
class Quantity:
    """An evaluated signal: output ``name``, human ``label``, SI ``unit`` and its ``role``."""

    name: str
    label: str
    unit: str
    role: str = "other"
    weighting: str | None = None

    @property
    def axis_label(self) -> str:
        """``'heave acceleration [m/s²]'``."""
        return f"{self.label} [{self.unit}]"

    @property
    def psd_unit(self) -> str:
        """Unit of the one-sided PSD: ``'(m/s²)²/Hz'``."""
        return f"({self.unit})²/Hz" if "/" in self.unit or " " in self.unit \
            else f"{self.unit}²/Hz"

    def stat_unit(self, stat: str) -> str:
        """Unit of statistic ``stat`` of this quantity."""
        return {"psd_max": self.psd_unit, "psd_max_freq": "Hz", "vdv": "m/s^1.75"}.get(
            stat, self.unit)


def quantities(model) -> list[Quantity]:
    """The evaluated quantities of ``model``, by role in :data:`ROLE_ORDER`.

    Examples
    --------
    >>> [q.name for q in quantities("passive")]
    ['heave_acc', 'pitch_acc', 'travel_f', 'travel_r', 'tyre_f', 'tyre_r']
    >>> quantities("slow-active")[-1].axis_label
    'rear actuator command [m]'
    """
    model = as_model(model)
    out = []
    for role in ROLE_ORDER:
        for s in model.outputs_with_role(role):
            if s.group == "performance":
                out.append(Quantity(s.name, s.label, pretty_unit(s.unit), role, s.weighting))
    return out


def quantity(name: str, model) -> Quantity:
    """The :class:`Quantity` called ``name`` of ``model``."""
    for q in quantities(model):
        if q.name == name:
            return q
    raise SymsuspError(f"unknown quantity {name!r} for model {as_model(model).name!r}; "
                       f"valid: {', '.join(q.name for q in quantities(model))}")


# --------------------------------------------------------------------------- loops and runs
def check_roads(roads: Sequence[str] | None) -> list[str]:
    """Validated list of road names; ``None`` -> the thesis roads, ``'all'`` -> every road."""
    if roads is None or len(roads) == 0:
        return list(THESIS_ROADS)
    out: list[str] = []
    for r in roads:
        expanded = ROAD_NAMES if r == "all" else (r,)
        for name in expanded:
            if name not in ROAD_NAMES:
                raise SymsuspError(f"--road {name!r} is not a road; valid: "
                                   f"{', '.join(ROAD_NAMES)} or all")
            if name not in out:
                out.append(name)
    return out


def default_loop(model, params=None) -> ClosedLoop:
    """The loop to simulate: the default design's closed loop, or the open-loop plant of a
    model without linear actuators (:func:`symsusp.study.designs.default_design`)."""
    from .designs import default_design

    model = as_model(model)
    design = default_design(model, params)
    return closed_loop(model, None, params) if design is None else design.closed_loop


def noise_seed(seed: int) -> int:
    """Seed of the sensor noise of a run whose road has seed ``seed``.

    ``SeedSequence([seed, NOISE_STREAM])`` -> first 32-bit word: deterministic, and a
    different stream from the road's ``default_rng(seed)`` (equal seeds would make the
    first noise channel a copy of the road's white noise).
    """
    return int(np.random.SeedSequence([int(seed), NOISE_STREAM]).generate_state(1)[0])


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SymsuspError(f"seed = {seed!r} is not allowed; it must be an integer >= 0")
    return int(seed)


def run_road(loop: ClosedLoop, road_name: str, *, duration: float = DURATION,
             dt: float = SAMPLE_TIME, seed: int = 0, noise: bool = True,
             lanes: str = "independent") -> SimulationResult:
    """Simulate ``loop`` on road ``road_name`` (exact ZOH).

    Parameters
    ----------
    loop : ClosedLoop
        A closed loop or open-loop plant of a model
        (:func:`symsusp.design.genplant.closed_loop`); its model gives the road tracks and
        its parameters the geometry and noise levels.
    road_name : str
        One of :data:`symsusp.sim.roads.ROAD_NAMES`.
    duration, dt : float
        Record length and sampling time [s].
    seed : int
        Road seed; the sensor noise uses :func:`noise_seed` ``(seed)``.
    noise : bool
        Add the declared sensor noise on the ``noise_y_*`` inputs (zeros if False).
    lanes : {'independent', 'coherent'}
        Lanes of a model with a left and a right lane (see :mod:`symsusp.sim.roads`).

    Returns
    -------
    SimulationResult
        Every output of the loop; ``result.t``, ``result.dt``, and ``result.meta`` (model,
        road, seed, duration, speed).
    """
    if not isinstance(loop, ClosedLoop):
        raise SymsuspError(f"loop is a {type(loop).__name__}; give a symsusp closed loop "
                           "(symsusp.design.genplant.closed_loop(model, K, params))")
    seed = _check_seed(seed)
    params = loop.parameters
    road = make_road(road_name, duration, dt=dt, seed=seed, params=params, model=loop.model,
                     lanes=lanes)
    inputs = road.inputs()
    noise_names = loop.noise_inputs
    if noise_names:
        n = len(road.t)
        draws = sensor_noise([m[len("noise_"):] for m in noise_names], n, dt, params,
                             seed=noise_seed(seed), order=loop.model.measured) if noise else {}
        for name in noise_names:
            inputs[name] = draws.get(name[len("noise_"):], np.zeros(n))
    result = simulate(loop, inputs, dt)
    result.meta.update({"model": loop.model, "road": road_name, "seed": seed,
                        "duration": float(road.t[-1]), "speed": road.speed,
                        "noise": bool(noise and noise_names), "lanes": lanes,
                        "params": params})
    return result


def run_all(loops: Mapping[str, ClosedLoop], roads: Sequence[str], *,
            duration: float = DURATION, dt: float = SAMPLE_TIME, seed: int = 0,
            noise: bool = True, on_run=None) -> dict:
    """``{name: {road: SimulationResult}}`` for every loop and road (same seed for all).

    ``on_run(name, road)`` is called before each run (progress reporting).
    """
    out: dict = {}
    for name, loop in loops.items():
        out[name] = {}
        for road in roads:
            if on_run is not None:
                on_run(name, road)
            out[name][road] = run_road(loop, road, duration=duration, dt=dt, seed=seed,
                                       noise=noise)
    return out


# --------------------------------------------------------------------------- metrics
def _quantity_metrics(result, model: Model, dt: float) -> dict:
    out = {}
    for q in quantities(model):
        x = np.asarray(result[q.name], dtype=float)
        pmax, fmax = metrics.psd_peak(x, dt)
        row = {"rms": metrics.rms(x), "peak": metrics.peak(x), "psd_max": pmax,
               "psd_max_freq": fmax}
        if q.weighting == "Wk":
            a_w = metrics.weighted(x, dt, "wk")
            row["wk_rms"] = metrics.rms(a_w)
            row["vdv"] = metrics.vdv(a_w, dt)
        out[q.name] = row
    return out


def _percent(values: dict, passive: dict) -> dict:
    out = {}
    for qname, row in values.items():
        if qname not in passive:
            continue
        out[qname] = {}
        for stat in PERCENT_STATS:
            if stat in row:
                ref = passive[qname][stat]
                out[qname][stat] = None if ref == 0 else metrics.percent_change(row[stat], ref)
    return out


def _model_of(name: str, results: Mapping) -> Model:
    for r in results.values():
        meta = getattr(r, "meta", {})
        if "model" in meta:
            return as_model(meta["model"])
    return as_model(name)


def evaluate(results_by_model_and_road: Mapping[str, Mapping[str, object]], *,
             params=None, reference: str = "passive") -> dict:
    """Metrics of every model, road and quantity.

    Parameters
    ----------
    results_by_model_and_road : dict
        ``{name: {road: SimulationResult}}`` (e.g. from :func:`run_all`); each result's
        ``meta['model']`` (or the name) says which model made it.
    params : Parameters, optional
        For the spring stiffness in the effort measures (the model's defaults if omitted).
    reference : str
        The entry the per-cent changes are taken against (the passive car).

    Returns
    -------
    dict
        ``{"models": [...], "roads": [...], "metrics": {name: {road: {"quantities":
        {q: {"rms", "peak", "psd_max", "psd_max_freq"[, "wk_rms", "vdv"]}}, "effort":
        {"cmd_unit", <actuator>: {...}} or {}, "percent_vs_passive": {q: {stat: per cent or
        None}} (empty without a reference run)}}}}``, names in the order given; and
        ``"model_of"``: ``{name: Model}`` (in memory only, for the tables; not JSON).
    """
    names = list(results_by_model_and_road)
    roads: list[str] = []
    for m in names:
        roads += [r for r in results_by_model_and_road[m] if r not in roads]
    out = {"models": names, "roads": roads, "metrics": {}, "model_of": {}}
    for name in names:
        runs = results_by_model_and_road[name]
        model = _model_of(name, runs)
        out["model_of"][name] = model
        out["metrics"][name] = {}
        for road, result in runs.items():
            dt = getattr(result, "dt", None) or float(result.t[1] - result.t[0])
            run_params = getattr(result, "meta", {}).get("params", params)
            effort = {} if not model.actuators else metrics.effort_metrics(
                result, model, run_params if params is None else params, dt)
            out["metrics"][name][road] = {"quantities": _quantity_metrics(result, model, dt),
                                          "effort": effort, "percent_vs_passive": {}}
    passive = out["metrics"].get(reference, {})
    for name in names:
        for road, entry in out["metrics"][name].items():
            if road in passive:
                entry["percent_vs_passive"] = _percent(entry["quantities"],
                                                       passive[road]["quantities"])
    return out


def design_summary(design) -> dict:
    """JSON-ready facts of a :class:`symsusp.study.designs.Design` (γ, bracket, order, time)."""
    r = design.result
    return {"model": design.model, "gamma": float(r.gamma),
            "gamma_lower": float(r.gamma_lower), "closed_loop_norm": float(r.closed_loop_norm),
            "controller_order": int(r.K.nstates), "iterations": int(r.iterations),
            "synthesis_time_s": float(r.time), "stable": bool(r.stable),
            "weights": design.spec.as_dict()}
