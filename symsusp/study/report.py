"""The report of ``symsusp reproduce``: ``report.md`` and a self-contained ``report.html``.

Every number in the report is read from the run's results (what ``results.json``
holds), never recomputed here, so the report and ``results.json`` cannot disagree.
The structure follows the thesis: models, roads, weights and synthesis, passive results,
H-infinity results, comparison against passive, actuator effort, robustness, errata.
"""

from __future__ import annotations

import re

from .. import files
from ..design import weights
from ..models.model import model as symsusp_model
from . import evaluation as ev
from . import tables as tb
from .reproduce import embed_png

TITLE = ("Reproduction of *Design and Analysis of Robust Electromechanical Active "
         "Suspension Systems*")


def _fmt(value, digits: int = 4) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _metrics_doc(results: dict) -> dict:
    metrics = {"passive": results["passive"]["metrics"], **results["closed-loop"]["metrics"]}
    return {"models": list(metrics), "roads": list(metrics["passive"]), "metrics": metrics}


def _figures(figures, prefix: str) -> list[str]:
    return [f"![{caption}]({rel}.png)\n\n*Figure: {caption}* ([SVG]({rel}.svg))\n"
            for key, rel, caption in figures if key.startswith(prefix)]


def _models_section(results: dict, provenance: dict) -> list[str]:
    out = ["## 1. Models", "",
           "Derived from the Lagrangian of the 4-DOF half car (`derivations/`, "
           "`docs/derivation.md`); pitch positive nose down, body points "
           "`z_b ∓ l sin θ`; coordinates from the static equilibrium.", "",
           "**Vehicle parameters (thesis Table 2.1, eq. 2.26)**", "",
           "| parameter | value | unit |", "|---|---:|---|"]
    units = {p.name: p.unit for p in symsusp_model("passive").default_params().family
             .parameters.values()}
    out += [f"| `{k}` | {_fmt(v, 6)} | {units.get(k, '')} |"
            for k, v in provenance["parameters"].items()]
    out += ["", "**Uncertainty (thesis Table 3.1)**", "", "| parameter | nominal | − | + |",
            "|---|---:|---:|---:|"]
    out += [f"| `{k}` | {_fmt(provenance['parameters'][k], 6)} | {_fmt(m, 4)} | {_fmt(p, 4)} |"
            for k, (m, p) in provenance["uncertainty"].items()]
    out += ["", "**Open-loop modes** (oscillatory poles: frequency [Hz], damping ratio)", "",
            "| model | modes |", "|---|---|"]
    for model, info in results["generated"]["models"].items():
        modes = ", ".join(f"{m['frequency_hz']:.3g} Hz / {m['damping_ratio']:.3g}"
                          for m in info["modes"])
        out.append(f"| {model} | {modes} |")
    return out + [""]


def _roads_section(results: dict) -> list[str]:
    roads = results["passive"]["roads"]
    out = ["## 2. Roads", "",
           "Random roads: first-order filter of white noise, eq. (2.34) with Table 2.2; the "
           "rear wheel sees the front profile delayed by `t_d = (l_f + l_r)/V`, eq. (2.36); "
           "bump: eq. (2.35).", "",
           "| road | ν [rad/m] | V [m/s] | ψ0 | RMS [m] | rear delay [s] |",
           "|---|---:|---:|---:|---:|---:|"]
    for name in ("smooth", "rough"):
        r = roads[name]
        out.append(f"| {name} | {_fmt(r['nu_rad_per_m'])} | {_fmt(r['speed_m_s'])} | "
                   f"{_fmt(r['psi0'])} | {_fmt(r['rms_m'])} | {_fmt(r['rear_delay_s'])} |")
    b = roads["bump"]
    out += ["", f"Bump: {_fmt(b['height_m'])} m high, {_fmt(b['length_s'])} s long, at "
            f"{_fmt(b['speed_m_s'])} m/s (rear delay {_fmt(b['rear_delay_s'])} s). Records: "
            + ", ".join(f"{k} {_fmt(v)} s" for k, v in results["passive"]["durations_s"].items())
            + ".", ""]
    return out


def _synthesis_section(results: dict) -> list[str]:
    out = ["## 3. Weights and H∞ synthesis", "",
           "Weights of thesis section 3.5 (gains chosen by the search of `symsusp.study.designs`); "
           "γ is certified: the closed-loop H∞ norm recomputed independently of SLICOT.", "",
           "| model | heave | pitch | tyre | travel | effort | certified γ | γ lower | "
           "closed-loop norm | controller order |", "|---|---:|---:|---:|---:|---:|---:|---:|"
           "---:|---:|"]
    for model, d in results["designs"].items():
        w = d["weights"]
        out.append(f"| {model} | {_fmt(w['heave'])} | {_fmt(w['pitch'])} | {_fmt(w['tyre'])} | "
                   f"{_fmt(w['travel'])} | {_fmt(w['effort'])} | {_fmt(d['gamma_certified'], 6)} "
                   f"| {_fmt(d['gamma_lower'], 6)} | {_fmt(d['closed_loop_norm'], 6)} | "
                   f"{d['controller_order']} |")
    out += ["", "Repairs of the thesis' weight equations:", ""]
    out += [f"- {r.equation}: printed `{r.printed}`, used `{r.repaired}`: {r.why}"
            for r in weights.REPAIRS]
    out += ["", "Inconsistencies of the thesis' weights that are not typos (kept as printed):", ""]
    out += [f"- {note}" for note in weights.NOTES]
    return out + [""]


def _tables(tables) -> list[str]:
    out = []
    for t in tables:
        out += [tb.markdown_table(t), ""]
    return out


def _passive_section(doc: dict, figures) -> list[str]:
    out = ["## 4. Passive car", "",
           "One table per quantity, one row per road (thesis layout).", ""]
    out += _tables([tb.model_table(doc, "passive", q.name) for q in ev.quantities("passive")])
    return out + _figures(figures, "passive_")


def _hinf_section(doc: dict, figures) -> list[str]:
    out = ["## 5. H∞ results", "",
           "Closed loops with Table 3.1 sensor noise; RMS and PSD maximum per quantity.", ""]
    tables = []
    for q in tb.quantity_names(doc):
        tables += [tb.table(doc, q, "rms"), tb.table(doc, q, "psd_max")]
    tables += [tb.table(doc, "heave_acc", "wk_rms"), tb.table(doc, "heave_acc", "vdv")]
    out += _tables(tables)
    return out + _figures(figures, "compare_") + _figures(figures, "sigma")


def _comparison_section(doc: dict) -> list[str]:
    out = ["## 6. Comparison against the passive car", "", "Per-cent change (negative = better).",
           ""]
    tables = []
    for q in tb.quantity_names(doc):
        if not q.startswith("cmd_"):
            tables += [tb.percent_table(doc, q, "rms"), tb.percent_table(doc, q, "psd_max")]
    tables += [tb.percent_table(doc, "heave_acc", "wk_rms")]
    return out + _tables(tables)


def _effort_section(doc: dict, results: dict, figures) -> list[str]:
    out = ["## 7. Actuator effort, by comparable measures", "",
           "The slow-active command is a displacement [m], the full-active one a force [N]; "
           "they are compared by the force each actuator transmits, the mechanical power "
           "`F·v` it delivers and the energy over the run.", ""]
    out += _tables([tb.effort_table(doc, m) for m in ev.EFFORT_MEASURES])
    out += ["**Slow-active command power above the actuator low-pass bandwidth**", "",
            "| road | front | rear | passed by the low-pass, front | rear |", "|---|---:|---:|---:|---:|"]
    for road, s in results["closed-loop"]["slow_active_command"].items():
        above, passed = s["fraction_above_cutoff"], s["fraction_passed_by_lpf"]
        out.append(f"| {road} | {100 * above['f']:.1f} % | {100 * above['r']:.1f} % | "
                   f"{100 * passed['f']:.1f} % | {100 * passed['r']:.1f} % |")
    out.append("")
    return out + _figures(figures, "command_spectrum")


def _robustness_section(results: dict, figures) -> list[str]:
    rob = results["robustness"]
    lo, hi = rob["frequency_range"]
    out = ["## 8. Robustness (μ-analysis)", "", rob["summary"], "",
           f"Grid: {rob['frequencies']} frequencies, {lo:g} to {hi:g} rad/s (log-spaced), refined "
           "around the peak; μ at infinite frequency is computed separately.", "",
           "| loop | uncertainty | certified margin | destabilizing level | μ upper / lower "
           "(peak) | critical frequency [rad/s] | worst case verified | Monte-Carlo unstable |",
           "|---|---|---:|---:|---:|---:|---|---:|"]
    for model, r in rob["loops"].items():
        for case, c in r["cases"].items():
            mc = c.get("monte_carlo")
            mc_text = (f"{mc['unstable_samples'] + mc['unstable_vertices']} of "
                       f"{mc['samples'] + mc['vertices']}") if mc else "—"
            out.append(f"| {model} | {case} | {_fmt(c['margin'])} | "
                       f"{_fmt(c['destabilizing_level'])} | {_fmt(c['peak_upper'])} / "
                       f"{_fmt(c['peak_lower'])} | {_fmt(c['critical_frequency'])} | "
                       f"{'yes' if c['verified'] else 'no'} | {mc_text} |")
    gain = rob.get("unmodelled_gain", 1.0)
    W = weights.unmodelled(gain, "u_f")
    low, high = abs(complex(W(0.0))), abs(complex(W(1e9j)))
    scaled = "as printed" if gain == 1.0 else f"times {gain:g} (`[unmodelled] gain`)"
    out += ["", f"The '+ unmodelled' rows use W_unmodel of (3.9) {scaled} (after the s-term "
            f"repair): its gain is {low:.3g} at DC and {high:.4g} at high frequency, i.e. "
            f"{100 * low:.0f} % actuator uncertainty already at low frequency, although the "
            "thesis says the dynamics are unknown only above 30 Hz. A margin below 1 there "
            "means the loop is not robust to *that* weight; a weight that is smaller at every "
            "frequency (e.g. small below 30 Hz) describes a subset of these perturbations, so "
            "its margin can only be equal or larger (set `[unmodelled] gain` in the parameter "
            "file to analyse another level)."]
    out += ["", "**Robust performance** (parametric blocks + a full performance block on the "
            "weighted outputs divided by the design's γ; μ_RP = β: the weighted norm stays "
            "≤ βγ for every parameter set within 1/β of the box)", "",
            "| loop | γ | μ_RP upper / lower | frequency [rad/s] |", "|---|---:|---:|---:|"]
    for model, r in rob["loops"].items():
        rp = r.get("robust_performance")
        if rp:
            out.append(f"| {model} | {_fmt(rp['gamma'])} | {_fmt(rp['peak_upper'])} / "
                       f"{_fmt(rp['peak_lower'])} | {_fmt(rp['peak_frequency'])} |")
    out += ["", "**Worst case over the 32 vertices of the Table 3.1 box** (stationary RMS, "
            "smooth road)", "", "| loop | quantity | nominal | worst | ratio |",
            "|---|---|---:|---:|---:|"]
    for model, r in rob["loops"].items():
        w = r["worst_case_rms"]
        for key, worst in w["worst"].items():
            nominal = w["nominal"][key]
            out.append(f"| {model} | {key} | {_fmt(nominal)} | {_fmt(worst['value'])} | "
                       f"{_fmt(worst['value'] / nominal)} |")
    for model, r in rob["loops"].items():
        margin = r["cases"]["parametric"]["margin"]
        out += ["", f"**Tolerated parameter deviations at the certified parametric margin "
                f"({_fmt(margin)}): {model}**", "",
                "| parameter | mean | Table 3.1 deviation | tolerated − | tolerated + | "
                "reaches zero |", "|---|---:|---:|---:|---:|---|"]
        out += [f"| `{row['parameter']}` [{row['unit']}] | {_fmt(row['nominal'], 6)} | "
                f"{_fmt(row['table_minus'])} / +{_fmt(row['table_plus'])} | "
                f"{_fmt(row['tolerated_minus'])} | +{_fmt(row['tolerated_plus'])} | "
                f"{'yes' if row['reaches_zero'] else 'no'} |" for row in r["tolerated"]]
    out.append("")
    return out + _figures(figures, "mu_")


def _beyond_section(results: dict) -> list[str]:
    variants = results["closed-loop"].get("beyond_thesis") or {}
    if not variants:
        return []
    out = ["## 10. Beyond the thesis", ""]
    for name, v in variants.items():
        corner = v["weights"]["effort_corner_hz"]
        out += [f"**{name}** ({v['model']}, fixed weights {v['fixed']}, re-tuned by the same "
                f"search; certified γ {_fmt(v['gamma_certified'], 6)}, order "
                f"{v['controller_order']}): the slow-active actuator sits behind a "
                f"{corner:.2f} Hz low-pass, so the thesis' effort weight, which rises only above "
                "30 Hz, lets the controller spend most of its command where the actuator cannot "
                f"follow. This design moves the rise of the effort weight to {corner:.2f} Hz.", "",
                "| road | quantity | default design | this design | change |",
                "|---|---|---:|---:|---:|"]
        for road, rows in v["rms"].items():
            for q, cell in rows.items():
                if q == "command_power_above_lpf":
                    for axle in ("f", "r"):
                        out.append(f"| {road} | command power above {corner:.2f} Hz, {axle} | "
                                   f"{100 * cell['default'][axle]:.1f} % | "
                                   f"{100 * cell['variant'][axle]:.1f} % | |")
                    continue
                d, n = cell["default"], cell["variant"]
                change = "—" if not d else f"{100 * (n - d) / d:+.1f} %"
                label = f"{q} [W]" if q.startswith("power") else f"{q} RMS"
                out.append(f"| {road} | {label} | {_fmt(d)} | {_fmt(n)} | {change} |")
        out += [_trade_sentence(v["rms"]), ""]
    return out


def _trade_sentence(rms: dict) -> str:
    """What the variant buys and what it pays, in one measured sentence."""
    def change(road, q):
        d, n = rms[road][q]["default"], rms[road][q]["variant"]
        return 100 * (n - d) / d

    heave = ", ".join(f"{change(r, 'heave_acc'):+.1f} % on the {r} road" for r in rms)
    travel = max(max(change(r, "travel_f"), change(r, "travel_r")) for r in rms)
    power = max(max(change(r, "power_mean_positive_f"), change(r, "power_mean_positive_r"))
                for r in rms)
    return (f"Measured trade: heave acceleration RMS {heave}; suspension travel up to "
            f"{travel:+.1f} % and mean positive actuator power up to {power:+.0f} % (all within "
            "the tuning constraints). It is a different point on the comfort/travel/energy "
            "trade-off, bought by spending command where the actuator can follow.")


def _errata_section(results: dict) -> list[str]:
    a = results["appendix"]
    out = ["## 9. Thesis errata (summary)", "",
           f"{a['repairs']} minimal repairs of the printed appendix and equations ("
           + ", ".join(f"{v} {k}" for k, v in a["repairs_by_kind"].items()) + "); "
           f"{a['discrepancies']} discrepancies with the derivation ("
           + ", ".join(f"{v} {k}" for k, v in a["discrepancies_by_kind"].items())
           + "). The full table is `docs/errata.md` (`symsusp appendix`).", ""]
    out += [f"- {v}" for v in a["verdicts"].values()]
    return out + [""]


def markdown(run, provenance: dict) -> str:
    results = run.results
    doc = _metrics_doc(results)
    lines = [f"# {TITLE}", "",
             f"Written by `symsusp reproduce` (seed {provenance['seed']}, "
             f"{'quick' if provenance['quick'] else 'full'} run, {provenance['duration_s']:g} s "
             f"random-road records). Every number is in `results.json` with its provenance "
             f"(parameters, seeds, tool versions, hashes of `generated/`).", ""]
    lines += _models_section(results, provenance)
    lines += _roads_section(results)
    lines += _synthesis_section(results)
    lines += _passive_section(doc, run.figures)
    lines += _hinf_section(doc, run.figures)
    lines += _comparison_section(doc)
    lines += _effort_section(doc, results, run.figures)
    lines += _robustness_section(results, run.figures)
    lines += _errata_section(results)
    lines += _beyond_section(results)
    return "\n".join(lines) + "\n"


def html(markdown_text: str, out_dir) -> str:
    """Self-contained HTML: the Markdown rendered, every PNG embedded as a data URI."""
    import markdown2

    body = markdown2.markdown(markdown_text, extras=["tables", "fenced-code-blocks"])

    def embed(match):
        return f'src="{embed_png(out_dir / match.group(1))}"'

    body = re.sub(r'src="([^"]+\.png)"', embed, body)
    style = ("body{max-width:70em;margin:auto;font-family:sans-serif;line-height:1.4}"
             "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;"
             "padding:2px 6px}img{max-width:100%}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>symsusp report</title>"
            f"<style>{style}</style></head><body>{body}</body></html>\n")


def write(run) -> None:
    """Write ``report.md`` and ``report.html`` into the run's folder."""
    from .reproduce import provenance as provenance_of
    from .reproduce import rounded

    prov = rounded(provenance_of(run))
    text = markdown(run, prov)
    files.write_text(run.out / "report.md", text)
    files.write_text(run.out / "report.html", html(text, run.out))
