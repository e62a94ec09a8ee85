"""Figures of the evaluation: time series, PSDs, σ-plots, slow-active command vs its LPF.

Every function draws one figure with matplotlib's Agg backend (no display needed),
saves it as PNG and SVG through :func:`symsusp.files.write_figure` (deterministic:
no dates, fixed SVG hash salt) and returns the written paths.  Axes carry the
quantity's label and unit; every overlay has a legend.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> from symsusp.study import evaluation, plots
>>> loop = evaluation.default_loop("passive")
>>> res = {"passive": evaluation.run_road(loop, "bump", duration=2.0)}
>>> out = Path(tempfile.mkdtemp())
>>> [p.suffix for p in plots.time_series(res, "bump", out / "ts_bump")]
['.png', '.svg']
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .. import files
from ..sim import metrics
from . import evaluation

#: Line colours per model (fixed, so figures are comparable across runs).
COLORS = {"passive": "0.35", "slow-active": "tab:blue", "full-active": "tab:red",
          "full-active-ideal": "tab:green"}
#: Time window shown in time-series plots [s] (a 60 s record is unreadable at once).
WINDOW = {"bump": 3.0}
DEFAULT_WINDOW = 10.0


def _grid(n: int):
    cols = 2
    rows = -(-n // cols)
    fig = Figure(figsize=(10, 2.4 * rows))
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes.flat


def _model_of(name: str, runs):
    """The model that made ``runs`` (a result or ``{road: result}``), else ``name``."""
    for result in (runs.values() if isinstance(runs, Mapping) and not hasattr(runs, "meta")
                   else [runs]):
        model = getattr(result, "meta", {}).get("model")
        if model is not None:
            return model
    return name


def _quantities(results: Mapping, names_: Sequence[str] | None):
    """Quantities of the models of ``results``: all of a single model, else those every model
    has (the commands of the actuated models only when one model is shown)."""
    models = [_model_of(n, r) for n, r in results.items()]
    if names_ is not None:
        return [evaluation.quantity(n, models[-1]) for n in names_]
    per_model = [evaluation.quantities(m) for m in models]
    shared = set.intersection(*({q.name for q in qs} for qs in per_model))
    return [q for q in per_model[0] if q.name in shared]


def _log_axes(ax) -> None:
    """Log-log axes with a light major grid and no minor labels (minor tick labels on
    many-decade log axes made each figure take seconds to lay out)."""
    from matplotlib.ticker import LogLocator, NullFormatter

    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(LogLocator(numticks=8))
        axis.set_minor_locator(LogLocator(subs=(2.0, 5.0), numticks=8))
        axis.set_minor_formatter(NullFormatter())
    ax.grid(True, which="major", lw=0.3)


def _save(fig, base) -> list[Path]:
    fig.tight_layout()
    return files.write_figure(fig, base)


def time_series(results: Mapping, road: str, base, quantities: Sequence[str] | None = None,
                window: float | None = None) -> list[Path]:
    """Time series of the evaluated quantities on one road, one line per model.

    ``results`` is ``{model: SimulationResult}``; the first ``window`` seconds are shown
    (3 s for the bump, 10 s otherwise).
    """
    qs = _quantities(results, quantities)
    window = WINDOW.get(road, DEFAULT_WINDOW) if window is None else window
    fig, axes = _grid(len(qs))
    for ax, q in zip(axes, qs):
        for model, res in results.items():
            if q.name not in res:
                continue
            t = np.asarray(res.t)
            keep = t <= window
            ax.plot(t[keep], np.asarray(res[q.name])[keep], lw=0.8, label=model,
                    color=COLORS.get(model))
        ax.set_xlabel("time [s]")
        ax.set_ylabel(q.axis_label, fontsize=8)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"road {road}: time series")
    return _save(fig, base)


def psd(results: Mapping, road: str, base, quantities: Sequence[str] | None = None,
        f_max: float = 30.0) -> list[Path]:
    """Welch PSDs (module defaults of :mod:`symsusp.sim.metrics`) on one road, per model."""
    qs = _quantities(results, quantities)
    fig, axes = _grid(len(qs))
    for ax, q in zip(axes, qs):
        for model, res in results.items():
            if q.name not in res:
                continue
            dt = float(res.t[1] - res.t[0])
            f, P = metrics.psd(np.asarray(res[q.name]), dt)
            keep = (f > 0) & (f <= f_max)
            ax.loglog(f[keep], P[keep], lw=0.8, label=model, color=COLORS.get(model))
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"PSD [{q.psd_unit}]", fontsize=8)
        ax.set_title(q.label, fontsize=9)
        _log_axes(ax)
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"road {road}: power spectral density")
    return _save(fig, base)


def sigma_plot(sigmas: Mapping[str, dict], base, models: Mapping | None = None) -> list[Path]:
    """σ-plots road -> each performance output, one line per model.

    ``sigmas`` is ``{name: spectra.singular_values(loop)}``; ``models`` maps a name to its
    model where the name is not a built-in model's (default: the names themselves).
    """
    models = {name: (models or {}).get(name, name) for name in sigmas}
    quantity_of = {}
    for name in sigmas:
        for q in evaluation.quantities(models[name]):
            if q.role != "effort":
                quantity_of.setdefault(q.name, q)
    outputs: list[str] = []
    for sv in sigmas.values():
        outputs += [o for o in sv["sigma"] if o not in outputs and o in quantity_of]
    fig, axes = _grid(len(outputs))
    for ax, out in zip(axes, outputs):
        q = quantity_of[out]
        for model, sv in sigmas.items():
            if out in sv["sigma"]:
                f = np.asarray(sv["omega"]) / (2 * np.pi)
                ax.loglog(f, sv["sigma"][out], lw=0.9, label=model, color=COLORS.get(model))
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"σ [{q.unit}/m]", fontsize=8)
        ax.set_title(f"road -> {q.label}", fontsize=9)
        _log_axes(ax)
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle("largest singular value, road -> performance output")
    return _save(fig, base)


def command_spectrum(spectrum: dict, base, road: str = "") -> list[Path]:
    """Slow-active command PSD (front, rear) next to the actuator LPF magnitude.

    ``spectrum`` is :func:`symsusp.study.spectra.command_spectrum_vs_lpf`'s result.
    """
    from matplotlib.ticker import NullFormatter

    f = np.asarray(spectrum["f"])
    keep = (f > 0) & (f <= 100.0)
    fig = Figure(figsize=(8, 4))
    ax = fig.subplots()
    for axle in spectrum["psd"]:
        name = {"f": "front", "r": "rear"}.get(axle, axle)
        frac = spectrum["fraction_above_cutoff"][axle]
        ax.loglog(f[keep], np.asarray(spectrum["psd"][axle])[keep], lw=0.9,
                  label=f"{name} command PSD ({100 * frac:.0f} % of power above cutoff)")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("command PSD [m²/Hz]")
    _log_axes(ax)
    right = ax.twinx()
    right.loglog(f[keep], np.asarray(spectrum["lpf_magnitude"])[keep], "k--", lw=1.0,
                 label="|LPF(j2πf)|")
    cutoff = next(iter(spectrum["cutoff_hz"].values()))
    right.axvline(cutoff, color="k", lw=0.6, ls=":")
    right.set_ylabel("|LPF| [-]")
    right.yaxis.set_minor_formatter(NullFormatter())
    lines = ax.get_legend_handles_labels()
    more = right.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=7, loc="lower left")
    ax.set_title(f"slow-active command vs actuator low-pass"
                 f"{' (road ' + road + ')' if road else ''}; cutoff "
                 f"{cutoff:.2f} Hz", fontsize=9)
    return _save(fig, base)


def road_figures(results: Mapping, road: str, out_dir, prefix: str = "") -> list[Path]:
    """Time series and PSD of one road into ``out_dir`` (``<prefix>timeseries_<road>``...)."""
    out_dir = Path(out_dir)
    return (time_series(results, road, out_dir / f"{prefix}timeseries_{road}")
            + psd(results, road, out_dir / f"{prefix}psd_{road}"))


def mu_plot(result: dict, base) -> list[Path]:
    """mu upper and lower bounds over frequency (PNG + SVG)."""
    panels = [("parametric", "robust stability, parametric")]
    if "parametric_unmodelled" in result:
        panels.append(("parametric_unmodelled", "robust stability, parametric + unmodelled"))
    if result.get("robust_performance"):
        panels.append(("robust_performance", "robust performance (e / gamma)"))
    fig = Figure(figsize=(7, 2.6 * len(panels)))
    axes = fig.subplots(len(panels), 1, squeeze=False)
    for ax, (key, title) in zip(axes[:, 0], panels):
        item = result[key]
        sw = item["sweep"] if "sweep" in item else item
        ax.semilogx(sw["omega"], sw["upper"], label="mu upper")
        omega, low = np.asarray(sw["omega"]), np.asarray(sw["lower"])
        found = low > 0  # with the default lower='peak' only the peak points have one
        if found.sum() > 3:
            ax.semilogx(omega, low, "--", label="mu lower")
        else:
            ax.semilogx(omega[found], low[found], "o", ms=4, label="mu lower (at the peak)")
        ax.axvline(sw["peak_frequency"], color="grey", lw=0.8)
        ax.set_title(f"{result['model']}: {title}", fontsize=9)
        ax.set_ylabel("mu")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("frequency [rad/s]")
    return _save(fig, base)
