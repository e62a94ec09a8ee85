"""CLI: ``symsusp synthesize`` -- design an H-infinity controller and evaluate it like the thesis.

The command designs ``--model`` with the stored weights (``symsusp/data/designs.json``),
reports the certified γ, the lower bracket, the closed-loop norm, the controller order
and the synthesis time, then simulates passive, slow-active and full-active (both
active models are designed: it is fast, and the thesis compares all three) on the
smooth, rough and bump roads with Table 3.1 sensor noise, and prints, per quantity,
the RMS and PSD-maximum tables (one row per road, a column per model), the per-cent
change against passive and the effort comparison by every effort measure.

``--tune`` first re-runs :func:`symsusp.study.designs.tune` for ``--model`` as the committed
tuning spec ``symsusp/data/tuning.toml`` declares it, its trials on a dask LocalCluster
(``--scheduler ADDRESS``: an existing cluster; ``--tune-serial``: in this process); with ``--save`` it
stores the record (in a source checkout: ``symsusp/data/designs.json``, the other records
kept; elsewhere ``--save FILE``).  Nothing is written unless ``--save`` is given.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .. import files, resources
from ..design.genplant import closed_loop
from ..errors import SymsuspError
from ..log import logger, stage
from ..models.model import model as symsusp_model
from ..sim import SAMPLE_TIME
from ..study import designs as design_mod
from ..study import evaluation as ev
from ..study import tables as tb
from ..study.designs import default_design
from ..study.spectra import command_fractions_exact, command_spectrum_vs_lpf, singular_values
from .options import add_generated, add_model_option, add_params, add_run_options, params_for

DEFAULT_OUT = Path("out") / "synthesize"


def configure(p, context) -> None:
    p.description = ("Design the certified H-infinity controller of a model (stored weights), "
                     "simulate it with sensor noise on the smooth, rough and bump roads "
                     "against the passive car and the other active model, and print the "
                     "thesis' H-infinity result tables; write overlays, sigma-plots and the "
                     "slow-active command spectrum.")
    add_model_option(p, context, default="slow-active", capability="linear_control")
    p.add_argument("--tune", action="store_true",
                   help="re-run the weight search for --model first (print it; --save stores it)")
    p.add_argument("--tune-variant", metavar="NAME", default=None,
                   choices=tuple(design_mod.VARIANTS),
                   help="re-run the weight search of a design beyond the thesis ("
                        + ", ".join(design_mod.VARIANTS) + ")")
    p.add_argument("--save", nargs="?", const="", default=None, metavar="FILE",
                   help="with --tune/--tune-variant: store the tuned record in FILE (default: "
                        "the stored designs of a source checkout, symsusp/data/designs.json)")
    engine = p.add_mutually_exclusive_group()
    engine.add_argument("--tune-serial", action="store_true",
                        help="with --tune/--tune-variant: run the trials in this process "
                             "(default: on a dask LocalCluster, as symsusp sweep)")
    engine.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="with --tune/--tune-variant: run the trials on this dask scheduler")
    add_run_options(p, DEFAULT_OUT, ev.DURATION)
    add_params(p)
    add_generated(p)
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


def retune(name: str, params, save: Path | None, *, serial: bool = True,
           scheduler: str | None = None) -> dict:
    """Re-run the weight search of ``name`` (a model or a :data:`design.VARIANTS` key) as the
    committed tuning spec declares it (``symsusp/data/tuning.toml``, run by
    :func:`symsusp.sweep.tuning.tune_named`, serially or on dask); with ``save``, store it
    there next to the other records of the stored designs."""
    from ..sweep import tuning

    with stage(f"tuning the weights of {name}"):
        record = tuning.tune_named(name, params, serial=serial, scheduler=scheduler)
    if save is not None:
        records = {m: r["record"] for m, r in design_mod.load_designs().items()}
        records[name] = record
        design_mod.save_designs(records, save)
        logger.info(f"wrote {save}")
    else:
        logger.info(f"tuned {name}: weights {record['weights']} (not stored; add --save)")
    return record


def result_tables(data: dict) -> list[tb.Table]:
    """Thesis H-infinity layout: per quantity RMS and PSD max, then changes and effort."""
    names = tb.quantity_names(data)
    weighted = [q for q in names if any("wk_rms" in r["quantities"].get(q, {})
                                        for m in data["models"]
                                        for r in data["metrics"][m].values())]
    tables = []
    for q in names:
        tables += [tb.table(data, q, "rms"), tb.table(data, q, "rms_mc"),
                   tb.table(data, q, "psd_max")]
    for q in weighted:
        tables += [tb.table(data, q, "wk_rms"), tb.table(data, q, "vdv")]
    for q in names:
        if tb.percent_table(data, q, "rms").header[1:]:
            tables += [tb.percent_table(data, q, "rms"), tb.percent_table(data, q, "psd_max")]
    for q in weighted:
        tables += [tb.percent_table(data, q, "wk_rms"), tb.percent_table(data, q, "vdv")]
    tables += [tb.effort_table(data, m) for m in ev.EFFORT_MEASURES
               if m != "spring_force_rms" or _has(data, m)]
    return tables


def _has(data: dict, measure: str) -> bool:
    return any(measure in row for m in data["models"] for r in data["metrics"][m].values()
               for k, row in r["effort"].items() if k != "cmd_unit")


def _figures(results, loops, spectra, out_dir: Path, params, seed=None) -> list[Path]:
    from ..study import plots

    written = []
    roads = next(iter(results.values())).keys()
    for road in roads:
        written += plots.road_figures({m: results[m][road] for m in results}, road, out_dir,
                                      seed=seed, params=params)
    sigmas = {m: singular_values(loop) for m, loop in loops.items()}
    written += plots.sigma_plot(sigmas, out_dir / "sigma",
                                models={m: loop.model for m, loop in loops.items()})
    for road, spec in spectra.items():
        written += plots.command_spectrum(spec, out_dir / f"command_spectrum_{road}", road)
    return written


def compared_models(model) -> list:
    """The designed model, the passive reference of its family and every other model of the
    family with a stored design of its own (the thesis: passive, slow- and full-active)."""
    stored = design_mod.load_designs()
    family = model.default_params().family
    others = [m for m in family.models if m.has_linear_control and m.name != model.name
              and stored.get(m.name, {}).get("record", {}).get("model", m.name) == m.name
              and m.name in stored]
    ref = design_mod.reference(model)
    ordered = [ref] + [m for m in family.models if m is model or m in others]
    return list(dict.fromkeys(ordered))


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
    print(f"  weights                  heave {w['heave']:g}, pitch {w['pitch']:g}, roll "
          f"{w['roll']:g}, tyre {w['tyre']:.4g}, travel {w['travel']:.4g}, effort "
          f"{w['effort']:.4g}")


def run(args) -> int:
    duration, seed = args.duration, args.seed
    model = symsusp_model(args.model, args.generated)
    params = params_for(args, model)
    if not args.no_plots:
        files.check_output_folder(args.out)  # before any work: a bad --out costs nothing
    out_dir = Path(args.out)
    if args.save is not None and not (args.tune or args.tune_variant):
        raise SymsuspError("--save stores a tuned record; give it with --tune or --tune-variant")
    save = None if args.save is None else _designs_target(args.save)
    engine = {"serial": args.tune_serial, "scheduler": args.scheduler}
    tuned = retune(model.name, params, save, **engine) if args.tune else None
    if args.tune_variant is not None:
        retune(args.tune_variant, params, save, **engine)
    compared = compared_models(model)
    designs, loops = {}, {}
    for m in compared:
        with stage(f"synthesizing {m.name}" if m.has_linear_control else f"preparing {m.name}"):
            d = default_design(m, params)
        if d is not None:
            designs[m.name] = d
        loops[m.name] = closed_loop(m, None, params) if d is None else d.closed_loop
    roads = list(ev.THESIS_ROADS)
    with stage(f"simulating {len(loops)} models x {len(roads)} roads, {duration:g} s each"):
        results = ev.run_all(loops, roads, duration=duration, seed=seed,
                             on_run=lambda m, r: logger.info(f"{m}, {r}"))
    with stage("evaluating"):
        data = ev.evaluate_study(loops, results, duration=duration,
                                 seeds=ev.mc_seeds(seed, args.mc_seeds),
                                 reference=compared[0].name)
        low_pass = [m for m in compared if any(a.dynamics == "low-pass" for a in m.actuators)]
        spectra = {r: command_spectrum_vs_lpf(results[low_pass[0].name][r]) for r in roads} \
            if low_pass else {}
        for r in spectra:  # random roads: the exact shares (stationary PSD), not one record's
            if r in ev.RANDOM_ROADS:
                spectra[r] |= command_fractions_exact(loops[low_pass[0].name], r)
    tables = result_tables(data)
    figures = []
    if not args.no_plots:
        with stage(f"writing plots to {out_dir}"):
            figures = _figures(results, loops, spectra, out_dir, params, seed)
    info = {m: ev.design_summary(d) for m, d in designs.items()}
    fractions = {r: s["fraction_above_cutoff"] for r, s in spectra.items()}
    passed = {r: s["fraction_passed"] for r, s in spectra.items()}
    if args.json:
        doc = {"command": "synthesize", "model": model.name, "design": info[model.name],
               "designs": info, "roads": roads, "duration": duration, "dt": SAMPLE_TIME,
               "seed": seed, "noise_seed": ev.noise_seed(seed), "tuned": tuned is not None,
               "metrics": data["metrics"],
               "slow_active_command": ({"cutoff_hz": spectra[roads[0]]["cutoff_hz"],
                                        "fraction_above_cutoff": fractions,
                                        "fraction_passed_by_lpf": passed} if spectra else None),
               "tables": [t.as_dict() for t in tables],
               "figures": [str(p) for p in figures]}
        sys.stdout.write(files.dumps_json(doc))
        return 0
    _print_design(info[model.name], True)
    for m, d in info.items():
        if m != model.name:
            _print_design(d, False)
    print(f"\nclosed loops with sensor noise; roads {', '.join(roads)}; {duration:g} s "
          f"at dt = {SAMPLE_TIME:g} s; road seed {seed}, noise seed {ev.noise_seed(seed)}; "
          f"random roads: exact stationary statistics (Monte-Carlo check over "
          f"{args.mc_seeds} seeds)\n")
    tb.print_tables(tables)
    if spectra:
        first = next(iter(spectra[roads[0]]["cutoff_hz"]))
        cutoff = spectra[roads[0]]["cutoff_hz"][first]
        print(f"{low_pass[0].name} command power above the actuator LPF bandwidth "
              f"({cutoff:.2f} Hz):")
        for r in roads:
            parts = ", ".join(f"{a} {100 * fractions[r][a]:5.1f} %" for a in fractions[r])
            kept = ", ".join(f"{a} {100 * passed[r][a]:.1f} %" for a in passed[r])
            print(f"  {r:7s} {parts}   (power passed by the LPF: {kept})")
    print(f"\nwrote {len(figures)} figure files to {out_dir}")
    return 0
