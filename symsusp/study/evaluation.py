"""Evaluation engine shared by ``symsusp simulate``, ``symsusp synthesize`` and ``reproduce``.

Nothing here prints; every function returns data (JSON-serializable where it is a
result: floats, lists, str keys, insertion order = thesis order).

Flow
----
1. :func:`default_loop` -- the passive plant, or the closed loop of the default design
   (:func:`symsusp.study.designs.synthesize` with the stored weights).
2. :func:`run_road` -- one road through one loop: road profile from ``seed``, sensor
   noise (Table 3.1 levels) from :func:`noise_seed` ``(seed)`` on the ``noise_y_*``
   inputs of a closed loop; the passive car gets only the road.
3. :func:`evaluate` -- RMS, peak, Welch-PSD maximum and its frequency per quantity,
   ISO 2631-1 Wk-weighted RMS and VDV of the heave acceleration, actuator effort
   measures, and per-cent change against the passive car.
4. :func:`table` / :func:`model_table` / :func:`effort_table` / :func:`percent_table`
   -- the thesis layout (one table per quantity, one row per road), rendered by
   :func:`format_table` (fixed-width text) or :func:`markdown_table`.

Frequency-domain companions: :func:`singular_values` (σ-plots road -> performance
output) and :func:`command_spectrum_vs_lpf` (slow-active command PSD next to the
actuator low-pass, and the share of command power above its 0.92 Hz bandwidth).

Examples
--------
>>> from symsusp import evaluation
>>> loop = evaluation.default_loop("passive")
>>> res = evaluation.run_road(loop, "passive", "bump", duration=2.0)
>>> m = evaluation.evaluate({"passive": {"bump": res}})
>>> sorted(m["metrics"]["passive"]["bump"])
['effort', 'percent_vs_passive', 'quantities']
>>> round(m["metrics"]["passive"]["bump"]["quantities"]["heave_acc"]["peak"], 2) > 0
True
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import SymsuspError
from ..model import names
from ..model.params import VehicleParams
from ..sim import SAMPLE_TIME, metrics
from ..sim.linear import SimulationResult, sensor_noise, simulate
from ..sim.roads import ROAD_NAMES, make_road

#: Default record length [s].
DURATION = 60.0
#: The three roads of the thesis' results chapter.
THESIS_ROADS: tuple[str, ...] = ("smooth", "rough", "bump")
#: Column order of every comparison table.
MODEL_ORDER: tuple[str, ...] = names.MODELS
#: Stream tag mixed into the road seed to seed the sensor noise (see :func:`noise_seed`).
NOISE_STREAM = 0x5E45
#: Statistics per quantity; the first three get a per-cent change against passive.
STATS: tuple[str, ...] = ("rms", "peak", "psd_max", "psd_max_freq")
COMFORT_STATS: tuple[str, ...] = ("wk_rms", "vdv")
PERCENT_STATS: tuple[str, ...] = ("rms", "peak", "psd_max", "wk_rms", "vdv")
#: Effort measures of :func:`symsusp.sim.metrics.effort_metrics` (per axle) with units.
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


# --------------------------------------------------------------------------- quantities
@dataclass(frozen=True)
class Quantity:
    """An evaluated signal: output ``name``, human ``label`` and SI ``unit``."""

    name: str
    label: str
    unit: str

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


_LABELS = {
    "heave_acc": ("heave acceleration", "m/s²"),
    "pitch_acc": ("pitch acceleration", "rad/s²"),
    "travel_f": ("front suspension travel", "m"),
    "travel_r": ("rear suspension travel", "m"),
    "tyre_f": ("front tyre compression", "m"),
    "tyre_r": ("rear tyre compression", "m"),
    "cmd_f": ("front actuator command", None),
    "cmd_r": ("rear actuator command", None),
}
#: Thesis order of the evaluated quantities.
QUANTITY_ORDER: tuple[str, ...] = tuple(_LABELS)


def command_unit(model: str) -> str:
    """Unit of the actuator command ``u``: m (slow-active displacement) or N (force)."""
    names.check_model(model)
    if model == "passive":
        raise SymsuspError("model 'passive' has no actuator command")
    return "m" if model == "slow-active" else "N"


def quantities(model: str) -> list[Quantity]:
    """The evaluated quantities of ``model`` in thesis order (commands for active models).

    Examples
    --------
    >>> [q.name for q in quantities("passive")]
    ['heave_acc', 'pitch_acc', 'travel_f', 'travel_r', 'tyre_f', 'tyre_r']
    >>> quantities("slow-active")[-1].axis_label
    'rear actuator command [m]'
    """
    names.check_model(model)
    out = []
    for name, (label, unit) in _LABELS.items():
        if name.startswith("cmd_"):
            if model == "passive":
                continue
            unit = command_unit(model)
        out.append(Quantity(name, label, unit))
    return out


def quantity(name: str, model: str = "full-active") -> Quantity:
    """The :class:`Quantity` called ``name`` (commands take ``model``'s unit)."""
    for q in quantities(model):
        if q.name == name:
            return q
    raise SymsuspError(f"unknown quantity {name!r} for model {model!r}; valid: "
                       f"{', '.join(q.name for q in quantities(model))}")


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


def default_loop(model: str, params: VehicleParams | None = None):
    """The system to simulate: passive plant, or the closed loop of the default design
    (:func:`symsusp.study.designs.default_design`)."""
    from ..model.plants import plant
    from .designs import default_design

    names.check_model(model)
    if model == "passive":
        return plant("passive", params)
    return default_design(model, params).closed_loop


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


def run_road(loop_or_plant, model: str, road_name: str, *, duration: float = DURATION,
             dt: float = SAMPLE_TIME, seed: int = 0, params: VehicleParams | None = None,
             noise: bool = True) -> SimulationResult:
    """Simulate ``loop_or_plant`` on road ``road_name`` (exact ZOH).

    Parameters
    ----------
    loop_or_plant : control.StateSpace
        Inputs ``h_f, h_r`` and, for a closed loop, ``noise_y_*``.
    model : str
        The model of the loop (selects the measured outputs that get noise).
    road_name : str
        One of :data:`symsusp.sim.roads.ROAD_NAMES`.
    duration, dt : float
        Record length and sampling time [s].
    seed : int
        Road seed; the sensor noise uses :func:`noise_seed` ``(seed)``.
    params : VehicleParams, optional
        Wheelbase (rear delay) and noise levels.
    noise : bool
        Add Table 3.1 sensor noise on the ``noise_y_*`` inputs (zeros if False).

    Returns
    -------
    SimulationResult
        Every output of the loop; ``result.t`` the time vector.
    """
    names.check_model(model)
    params = VehicleParams() if params is None else params
    seed = _check_seed(seed)
    road = make_road(road_name, duration, dt=dt, seed=seed, params=params)
    inputs = road.inputs()
    noise_names = [n for n in loop_or_plant.input_labels if n.startswith("noise_")]
    if noise_names:
        n = len(road.t)
        draws = sensor_noise([m[len("noise_"):] for m in noise_names], n, dt, params,
                             seed=noise_seed(seed)) if noise else {}
        for name in noise_names:
            inputs[name] = draws.get(name[len("noise_"):], np.zeros(n))
    return simulate(loop_or_plant, inputs, dt)


def run_all(loops: Mapping[str, object], roads: Sequence[str], *, duration: float = DURATION,
            dt: float = SAMPLE_TIME, seed: int = 0, params: VehicleParams | None = None,
            noise: bool = True, on_run=None) -> dict:
    """``{model: {road: SimulationResult}}`` for every loop and road (same seed for all).

    ``on_run(model, road)`` is called before each run (progress reporting).
    """
    out: dict = {}
    for model, loop in loops.items():
        out[model] = {}
        for road in roads:
            if on_run is not None:
                on_run(model, road)
            out[model][road] = run_road(loop, model, road, duration=duration, dt=dt,
                                        seed=seed, params=params, noise=noise)
    return out


# --------------------------------------------------------------------------- metrics
def _dt_of(result) -> float:
    t = np.asarray(result.t)
    if t.size < 2:
        raise SymsuspError("a result needs at least two samples to be evaluated")
    return float(t[1] - t[0])


def _quantity_metrics(result, model: str, dt: float) -> dict:
    out = {}
    for q in quantities(model):
        x = np.asarray(result[q.name], dtype=float)
        pmax, fmax = metrics.psd_peak(x, dt)
        row = {"rms": metrics.rms(x), "peak": metrics.peak(x), "psd_max": pmax,
               "psd_max_freq": fmax}
        if q.name == "heave_acc":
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


def evaluate(results_by_model_and_road: Mapping[str, Mapping[str, object]], *,
             params: VehicleParams | None = None) -> dict:
    """Metrics of every model, road and quantity.

    Parameters
    ----------
    results_by_model_and_road : dict
        ``{model: {road: SimulationResult}}`` (e.g. from :func:`run_all`).
    params : VehicleParams, optional
        For the slow-active spring stiffness in the effort measures.

    Returns
    -------
    dict
        ``{"models": [...], "roads": [...], "metrics": {model: {road: {"quantities":
        {q: {"rms", "peak", "psd_max", "psd_max_freq"[, "wk_rms", "vdv"]}}, "effort":
        {"cmd_unit", "f": {...}, "r": {...}} or {}, "percent_vs_passive": {q: {stat:
        per cent or None}} (empty without a passive run)}}}}``.  Models are in
        :data:`MODEL_ORDER`, roads in the order given.
    """
    params = VehicleParams() if params is None else params
    for model in results_by_model_and_road:
        names.check_model(model)
    models = [m for m in MODEL_ORDER if m in results_by_model_and_road]
    roads: list[str] = []
    for m in models:
        roads += [r for r in results_by_model_and_road[m] if r not in roads]
    out = {"models": models, "roads": roads, "metrics": {}}
    for model in models:
        out["metrics"][model] = {}
        for road, result in results_by_model_and_road[model].items():
            dt = _dt_of(result)
            effort = {} if model == "passive" else metrics.effort_metrics(result, model,
                                                                          params, dt)
            out["metrics"][model][road] = {"quantities": _quantity_metrics(result, model, dt),
                                           "effort": effort, "percent_vs_passive": {}}
    passive = out["metrics"].get("passive", {})
    for model in models:
        for road, entry in out["metrics"][model].items():
            if road in passive:
                entry["percent_vs_passive"] = _percent(entry["quantities"],
                                                       passive[road]["quantities"])
    return out


# --------------------------------------------------------------------------- tables
@dataclass
class Table:
    """A table: ``title``, column ``header`` (first column: road) and ``rows``.

    Cells are floats, ``None`` (not applicable) or str.
    """

    title: str
    header: list[str]
    rows: list[list] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"title": self.title, "header": list(self.header),
                "rows": [list(r) for r in self.rows]}


def _models_roads(data: dict, models, roads):
    models = list(data["models"] if models is None else models)
    roads = list(data["roads"] if roads is None else roads)
    return models, roads


def _cell(data, model, road, *keys):
    node = data["metrics"].get(model, {}).get(road)
    for k in keys:
        if not isinstance(node, Mapping) or k not in node:
            return None
        node = node[k]
    return node


def _unit_for(qname: str, stat: str, models) -> str:
    units = []
    for m in models:
        if qname.startswith("cmd_") and m == "passive":
            continue
        u = quantity(qname, m).stat_unit(stat)
        if u not in units:
            units.append(u)
    return " | ".join(units)


def table(metrics_: dict, quantity_name: str, stat: str, *, models=None, roads=None) -> Table:
    """One quantity, one statistic: a row per road, a column per model (thesis layout)."""
    if stat not in STATS + COMFORT_STATS:
        raise SymsuspError(f"stat {stat!r} is not allowed; valid: "
                           f"{', '.join(STATS + COMFORT_STATS)}")
    models, roads = _models_roads(metrics_, models, roads)
    if quantity_name.startswith("cmd_"):
        models = [m for m in models if m != "passive"]
    label = _LABELS.get(quantity_name, (quantity_name,))[0]
    title = f"{label}: {STAT_LABELS[stat]} [{_unit_for(quantity_name, stat, models)}]"
    rows = [[road] + [_cell(metrics_, m, road, "quantities", quantity_name, stat)
                      for m in models] for road in roads]
    return Table(title, ["road"] + models, rows)


def percent_table(metrics_: dict, quantity_name: str, stat: str, *, models=None,
                  roads=None) -> Table:
    """Per-cent change against passive of ``stat`` of one quantity (active models only)."""
    models, roads = _models_roads(metrics_, models, roads)
    models = [m for m in models if m != "passive"]
    label = _LABELS.get(quantity_name, (quantity_name,))[0]
    title = f"{label}: {STAT_LABELS[stat]} change vs passive [%]"
    rows = [[road] + [_cell(metrics_, m, road, "percent_vs_passive", quantity_name, stat)
                      for m in models] for road in roads]
    return Table(title, ["road"] + models, rows)


def model_table(metrics_: dict, model: str, quantity_name: str,
                stats: Sequence[str] = ("rms", "psd_max", "psd_max_freq"), *,
                roads=None) -> Table:
    """One model, one quantity: a row per road, a column per statistic (passive layout)."""
    _, roads = _models_roads(metrics_, None, roads)
    q = quantity(quantity_name, model)
    header = ["road"] + [f"{STAT_LABELS[s]} [{q.stat_unit(s)}]" for s in stats]
    rows = [[road] + [_cell(metrics_, model, road, "quantities", quantity_name, s)
                      for s in stats] for road in roads]
    return Table(f"{model}: {q.label}", header, rows)


def effort_table(metrics_: dict, measure: str, *, models=None, roads=None) -> Table:
    """One effort measure: rows road x axle, columns active models and their ratio.

    With two or more active models the last column is ``first/second`` of the first two
    (e.g. ``full-active/slow-active``: how many times more effort the full-active needs).
    """
    if measure not in EFFORT_MEASURES:
        raise SymsuspError(f"effort measure {measure!r} is not allowed; valid: "
                           f"{', '.join(EFFORT_MEASURES)}")
    models, roads = _models_roads(metrics_, models, roads)
    models = [m for m in models if m != "passive"]
    label, unit = EFFORT_MEASURES[measure]
    if unit == "cmd":
        unit = " | ".join(dict.fromkeys(command_unit(m) for m in models))
    header = ["road"] + models
    ratio = len(models) >= 2 and measure != "cmd_rms"
    if ratio:
        header.append(f"{models[-1]}/{models[0]}")
    rows = []
    for road in roads:
        for axle in ("f", "r"):
            cells = [_cell(metrics_, m, road, "effort", axle, measure) for m in models]
            if ratio:
                a, b = cells[-1], cells[0]
                cells.append(None if a is None or not b else a / b)
            rows.append([f"{road} ({'front' if axle == 'f' else 'rear'})"] + cells)
    return Table(f"actuator effort: {label} [{unit}]", header, rows)


def model_effort_table(metrics_: dict, model: str, *, roads=None) -> Table:
    """Every effort measure of one active model: rows road x axle, a column per measure."""
    _, roads = _models_roads(metrics_, None, roads)
    measures = [k for k in EFFORT_MEASURES
                if k != "spring_force_rms" or model == "slow-active"]
    header = ["road"]
    for k in measures:
        label, unit = EFFORT_MEASURES[k]
        header.append(f"{label} [{command_unit(model) if unit == 'cmd' else unit}]")
    rows = [[f"{road} ({'front' if axle == 'f' else 'rear'})"]
            + [_cell(metrics_, model, road, "effort", axle, k) for k in measures]
            for road in roads for axle in ("f", "r")]
    return Table(f"{model}: actuator effort", header, rows)


def design_summary(design) -> dict:
    """JSON-ready facts of a :class:`symsusp.study.designs.Design` (γ, bracket, order, time)."""
    r = design.result
    return {"model": design.model, "gamma": float(r.gamma),
            "gamma_lower": float(r.gamma_lower), "closed_loop_norm": float(r.closed_loop_norm),
            "controller_order": int(r.K.nstates), "iterations": int(r.iterations),
            "synthesis_time_s": float(r.time), "stable": bool(r.stable),
            "weights": design.spec.as_dict()}


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    v = float(v)
    if not math.isfinite(v):
        return str(v)
    return f"{v:.4g}"


def format_table(t: Table) -> str:
    """Fixed-width plain text rendering (title, header, rule, rows).

    Examples
    --------
    >>> print(format_table(Table("x [m]", ["road", "passive"], [["smooth", 0.0012345]])))
    x [m]
    road      passive
    ------  ---------
    smooth   0.001234
    """
    cells = [list(map(_fmt, t.header))] + [[_fmt(c) for c in r] for r in t.rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(t.header))]
    widths = [max(w, 9) if i else w for i, w in enumerate(widths)]

    def line(row):
        parts = [row[0].ljust(widths[0])] + [c.rjust(w) if j else c.ljust(w)
                                             for j, (c, w) in enumerate(zip(row[1:], widths[1:]),
                                                                        start=1)]
        return "  ".join(parts).rstrip()

    header = line(cells[0])
    rule = "  ".join("-" * w for w in widths)
    return "\n".join([t.title, header, rule] + [line(r) for r in cells[1:]])


def print_tables(tables, stream=None) -> None:
    """Print tables as fixed-width text, one blank line after each."""
    import sys

    stream = sys.stdout if stream is None else stream
    for t in tables:
        print(format_table(t), file=stream)
        print(file=stream)


def markdown_table(t: Table) -> str:
    """Markdown rendering (bold title line, pipe table)."""
    head = "| " + " | ".join(t.header) + " |"
    rule = "|" + "|".join(["---"] + ["---:"] * (len(t.header) - 1)) + "|"
    body = ["| " + " | ".join(_fmt(c) for c in r) + " |" for r in t.rows]
    return "\n".join([f"**{t.title}**", "", head, rule] + body)


# --------------------------------------------------------------------------- frequency domain
def frequency_response(loop, inputs: Sequence[str], outputs: Sequence[str], omega) -> np.ndarray:
    """``G(jω)`` of the selected channels, shape (len(omega), len(outputs), len(inputs))."""
    ins, outs = list(loop.input_labels), list(loop.output_labels)
    for n, pool, kind in [(n, ins, "input") for n in inputs] + [(n, outs, "output")
                                                                 for n in outputs]:
        if n not in pool:
            raise SymsuspError(f"the system has no {kind} {n!r}; its {kind}s are "
                               f"{', '.join(pool)}")
    ci = [ins.index(n) for n in inputs]
    co = [outs.index(n) for n in outputs]
    A = np.asarray(loop.A, float)
    B = np.asarray(loop.B, float)[:, ci]
    C = np.asarray(loop.C, float)[co]
    D = np.asarray(loop.D, float)[np.ix_(co, ci)]
    eye = np.eye(A.shape[0])
    omega = np.asarray(omega, dtype=float)
    return np.stack([C @ np.linalg.solve(1j * w * eye - A, B) + D for w in omega])


def singular_values(loop, inputs: Sequence[str] = names.DISTURBANCES,
                    outputs: Sequence[str] | None = None, omega=None) -> dict:
    """Largest singular value of ``inputs`` -> each single output, over ``omega`` [rad/s].

    For one output and the two road inputs this is the 2-norm of the 1 x 2 row
    ``[G_hf(jω), G_hr(jω)]``.

    Returns
    -------
    dict
        ``{"omega": [...], "sigma": {output: [...]}}`` (lists, JSON-ready).

    Examples
    --------
    >>> import control
    >>> G = control.ss([[-1.0]], [[1.0, 0.0]], [[1.0]], [[0.0, 0.0]],
    ...                inputs=["h_f", "h_r"], outputs=["y"])
    >>> round(singular_values(G, outputs=["y"], omega=[0.0])["sigma"]["y"][0], 6)
    1.0
    """
    if outputs is None:
        outputs = [o for o in names.PERFORMANCE if o in loop.output_labels]
    omega = np.logspace(-1, np.log10(2 * np.pi * 100), 400) if omega is None \
        else np.asarray(omega, dtype=float)
    G = frequency_response(loop, inputs, outputs, omega)
    sigma = np.linalg.norm(G, axis=2)  # one output row: its 2-norm is the singular value
    return {"omega": omega.tolist(),
            "sigma": {o: sigma[:, i].tolist() for i, o in enumerate(outputs)}}


def lpf_response(omega, params: VehicleParams | None = None, axle: str = "f") -> np.ndarray:
    """Slow-active actuator low-pass ``ω0² / (s² + 2ζω0 s + ω0²)`` at ``s = jω``."""
    params = VehicleParams() if params is None else params
    w0 = params.omega_lpf_f if axle == "f" else params.omega_lpf_r
    zeta = params.zeta_lpf_f if axle == "f" else params.zeta_lpf_r
    s = 1j * np.asarray(omega, dtype=float)
    return w0**2 / (s**2 + 2 * zeta * w0 * s + w0**2)


def command_spectrum_vs_lpf(result, params: VehicleParams | None = None) -> dict:
    """Slow-active command PSD next to ``|LPF(jω)|`` and the command power above its cutoff.

    A displacement command far above the low-pass cutoff ``ω0/2π`` (0.92 Hz with
    ω0 = 5.8 rad/s, ζ = 0.9) is filtered away by the actuator, so the share of command
    power above the cutoff measures how much of the controller's effort is wasted.

    Returns
    -------
    dict
        ``f`` [Hz], ``lpf_magnitude`` (front axle), ``cutoff_hz`` {axle}, and per axle
        ``psd`` [m²/Hz], ``fraction_above_cutoff`` (∫_{f > fc} PSD df / ∫ PSD df) and
        ``fraction_passed`` (∫ |LPF|² PSD df / ∫ PSD df).
    """
    params = VehicleParams() if params is None else params
    dt = _dt_of(result)
    out: dict = {"cutoff_hz": {}, "psd": {}, "fraction_above_cutoff": {}, "fraction_passed": {}}
    for axle in ("f", "r"):
        f, P = metrics.psd(np.asarray(result[f"cmd_{axle}"], dtype=float), dt)
        w0 = params.omega_lpf_f if axle == "f" else params.omega_lpf_r
        fc = w0 / (2 * np.pi)
        H2 = np.abs(lpf_response(2 * np.pi * f, params, axle)) ** 2
        # rectangle rule over the Welch bins: sum(P) df is the signal variance
        total = float(np.sum(P))
        out["f"] = f.tolist()
        out["cutoff_hz"][axle] = fc
        out["psd"][axle] = P.tolist()
        out["fraction_above_cutoff"][axle] = float(np.sum(P[f > fc])) / total if total else 0.0
        out["fraction_passed"][axle] = float(np.sum(P * H2)) / total if total else 0.0
        if axle == "f":
            out["lpf_magnitude"] = np.sqrt(H2).tolist()
    return out
