"""CLI: ``symsusp synthesize`` -- design an H-infinity controller and evaluate it like the thesis.

The command designs ``--model`` with the stored weights (``symsusp/data/designs.json``),
reports the certified γ, the lower bracket, the closed-loop norm, the controller order
and the synthesis time, then simulates passive, slow-active and full-active (both
active models are designed: it is fast, and the thesis compares all three) on the
smooth, rough and bump roads with Table 3.1 sensor noise, and prints, per quantity,
the RMS and PSD-maximum tables (one row per road, a column per model), the per-cent
change against passive and the effort comparison by every effort measure.

``--tune`` first re-runs :func:`symsusp.study.designs.tune` for ``--model``; with ``--save`` it
stores the record (in a source checkout: ``symsusp/data/designs.json``, the other records
kept; elsewhere ``--save FILE``).  Nothing is written unless ``--save`` is given.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .. import files, resources
from ..errors import SymsuspError
from ..log import logger, stage
from ..model.params import load as load_params
from ..sim import SAMPLE_TIME
from ..study import designs as design_mod
from ..study import evaluation as ev
from ..study.designs import default_design
from .options import add_params, add_run_options

DEFAULT_OUT = Path("out") / "synthesize"
MODELS = ("slow-active", "full-active")
COMPARED = ("passive", "slow-active", "full-active")


def configure(p) -> None:
    p.description = ("Design the certified H-infinity controller of a model (stored weights), "
                     "simulate it with sensor noise on the smooth, rough and bump roads "
                     "against the passive car and the other active model, and print the "
                     "thesis' H-infinity result tables; write overlays, sigma-plots and the "
                     "slow-active command spectrum.")
    p.add_argument("--model", default="slow-active", choices=MODELS, metavar="MODEL",
                   help=f"one of: {', '.join(MODELS)} (default slow-active)")
    p.add_argument("--tune", action="store_true",
                   help="re-run the weight search for --model first (print it; --save stores it)")
    p.add_argument("--tune-variant", metavar="NAME", default=None,
                   choices=tuple(design_mod.VARIANTS),
                   help="re-run the weight search of a design beyond the thesis ("
                        + ", ".join(design_mod.VARIANTS) + ")")
    p.add_argument("--save", nargs="?", const="", default=None, metavar="FILE",
                   help="with --tune/--tune-variant: store the tuned record in FILE (default: "
                        "the stored designs of a source checkout, symsusp/data/designs.json)")
    add_run_options(p, DEFAULT_OUT, ev.DURATION)
    add_params(p)
    p.set_defaults(func=run)


def _designs_target(save: str) -> Path:
    """Where ``--save`` writes: FILE, or the stored designs of a source checkout."""
    if save:
        return Path(save)
    if resources.source_checkout() is None:
        raise SymsuspError("--save without FILE writes the stored designs of a source "
                           "checkout; this symsusp is installed (not a checkout), so give "
                           "--save FILE")
    return resources.designs_file()


def retune(name: str, params, save: Path | None) -> dict:
    """Re-run the weight search of ``name`` (a model or a :data:`design.VARIANTS` key); with
    ``save``, store it there next to the other records of the stored designs."""
    model, fixed = design_mod.VARIANTS.get(name, (name, {}))
    with stage(f"tuning the weights of {name}"):
        record = design_mod.tune(model, params, fixed=fixed)
    if save is not None:
        records = {m: r["record"] for m, r in design_mod.load_designs().items()}
        records[name] = record
        design_mod.save_designs(records, save)
        logger.info(f"wrote {save}")
    else:
        logger.info(f"tuned {name}: weights {record['weights']} (not stored; add --save)")
    return record


def result_tables(data: dict) -> list[ev.Table]:
    """Thesis H-infinity layout: per quantity RMS and PSD max, then changes and effort."""
    tables = []
    for q in ev.QUANTITY_ORDER:
        tables += [ev.table(data, q, "rms"), ev.table(data, q, "psd_max")]
    tables += [ev.table(data, "heave_acc", "wk_rms"), ev.table(data, "heave_acc", "vdv")]
    for q in ev.QUANTITY_ORDER:
        if not q.startswith("cmd_"):
            tables += [ev.percent_table(data, q, "rms"), ev.percent_table(data, q, "psd_max")]
    tables += [ev.percent_table(data, "heave_acc", "wk_rms"),
               ev.percent_table(data, "heave_acc", "vdv")]
    tables += [ev.effort_table(data, m) for m in ev.EFFORT_MEASURES]
    return tables


def _figures(results, loops, spectra, out_dir: Path, params, seed=None) -> list[Path]:
    from ..study import plots

    written = []
    for road in ev.THESIS_ROADS:
        written += plots.road_figures({m: results[m][road] for m in results}, road, out_dir,
                                      seed=seed, params=params)
    sigmas = {m: ev.singular_values(loop) for m, loop in loops.items()}
    written += plots.sigma_plot(sigmas, out_dir / "sigma")
    for road, spec in spectra.items():
        written += plots.command_spectrum(spec, out_dir / f"command_spectrum_{road}", road)
    return written


def _print_design(info: dict, main: bool) -> None:
    if not main:
        print(f"(for comparison) {info['model']}: gamma = {info['gamma']:.5g}, order "
              f"{info['controller_order']}")
        return
    print(f"H-infinity design of {info['model']} (stored weights)")
    print(f"  certified gamma          {info['gamma']:.6g}")
    print(f"  gamma lower bracket      {info['gamma_lower']:.6g}")
    print(f"  closed-loop H-inf norm   {info['closed_loop_norm']:.6g}")
    print(f"  controller order         {info['controller_order']}")
    print(f"  synthesis time           {info['synthesis_time_s']:.3f} s "
          f"({info['iterations']} bisection steps)")
    w = info["weights"]
    print(f"  weights                  heave {w['heave']:g}, pitch {w['pitch']:g}, tyre "
          f"{w['tyre']:.4g}, travel {w['travel']:.4g}, effort {w['effort']:.4g}")


def run(args) -> int:
    model, duration, seed = args.model, args.duration, args.seed
    params = load_params(args.params)
    if not args.no_plots:
        files.check_output_folder(args.out)  # before any work: a bad --out costs nothing
    out_dir = Path(args.out)
    if args.save is not None and not (args.tune or args.tune_variant):
        raise SymsuspError("--save stores a tuned record; give it with --tune or --tune-variant")
    save = None if args.save is None else _designs_target(args.save)
    tuned = retune(model, params, save) if args.tune else None
    if args.tune_variant is not None:
        retune(args.tune_variant, params, save)
    designs = {}
    for m in MODELS:
        with stage(f"synthesizing {m}"):
            designs[m] = default_design(m, params)
    loops = {"passive": ev.default_loop("passive", params),
             **{m: d.closed_loop for m, d in designs.items()}}
    roads = list(ev.THESIS_ROADS)
    with stage(f"simulating {len(loops)} models x {len(roads)} roads, "
                        f"{duration:g} s each"):
        results = ev.run_all(loops, roads, duration=duration, seed=seed, params=params,
                             on_run=lambda m, r: logger.info(f"{m}, {r}"))
    with stage("evaluating"):
        data = ev.evaluate(results, params=params)
        spectra = {r: ev.command_spectrum_vs_lpf(results["slow-active"][r], params)
                   for r in roads}
    tables = result_tables(data)
    figures = []
    if not args.no_plots:
        with stage(f"writing plots to {out_dir}"):
            figures = _figures(results, loops, spectra, out_dir, params, seed)
    info = {m: ev.design_summary(d) for m, d in designs.items()}
    fractions = {r: s["fraction_above_cutoff"] for r, s in spectra.items()}
    passed = {r: s["fraction_passed"] for r, s in spectra.items()}
    if args.json:
        doc = {"command": "synthesize", "model": model, "design": info[model],
               "designs": info, "roads": roads, "duration": duration, "dt": SAMPLE_TIME,
               "seed": seed, "noise_seed": ev.noise_seed(seed), "tuned": tuned is not None,
               "metrics": data["metrics"],
               "slow_active_command": {"cutoff_hz": spectra[roads[0]]["cutoff_hz"],
                                       "fraction_above_cutoff": fractions,
                                       "fraction_passed_by_lpf": passed},
               "tables": [t.as_dict() for t in tables],
               "figures": [str(p) for p in figures]}
        sys.stdout.write(files.dumps_json(doc))
        return 0
    _print_design(info[model], True)
    for m in MODELS:
        if m != model:
            _print_design(info[m], False)
    print(f"\nclosed loops with Table 3.1 sensor noise; roads {', '.join(roads)}; {duration:g} s "
          f"at dt = {SAMPLE_TIME:g} s; road seed {seed}, noise seed {ev.noise_seed(seed)}\n")
    ev.print_tables(tables)
    cutoff = spectra[roads[0]]["cutoff_hz"]["f"]
    print(f"slow-active command power above the actuator LPF bandwidth ({cutoff:.2f} Hz):")
    for r in roads:
        print(f"  {r:7s} front {100 * fractions[r]['f']:5.1f} %, rear "
              f"{100 * fractions[r]['r']:5.1f} %   (power passed by the LPF: front "
              f"{100 * passed[r]['f']:.1f} %, rear {100 * passed[r]['r']:.1f} %)")
    print(f"\nwrote {len(figures)} figure files to {out_dir}")
    return 0
