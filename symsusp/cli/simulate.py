"""CLI: ``symsusp simulate`` -- one model on one or more roads, thesis-layout tables and plots.

Examples
--------
``symsusp simulate --model passive`` (thesis roads smooth, rough, bump; 60 s; seed 0),
``symsusp simulate --model slow-active --road rough --road iso-C --duration 20 --json``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .. import files
from ..log import logger, stage
from ..model import names
from ..model.params import load as load_params
from ..sim import SAMPLE_TIME
from ..sim.roads import ROAD_NAMES
from ..study import evaluation as ev
from ..study.designs import default_design
from .options import add_params, add_run_options

DEFAULT_OUT = Path("out") / "simulate"


def configure(p) -> None:
    p.description = ("Simulate the passive car or an H-infinity closed loop (default design, "
                     "Table 3.1 sensor noise) on roads; print the thesis-layout tables (one "
                     "per quantity, one row per road) and write time-series and PSD plots.")
    p.add_argument("--model", default="passive", choices=names.MODELS, metavar="MODEL",
                   help=f"one of: {', '.join(names.MODELS)} (default passive)")
    p.add_argument("--road", action="append", default=None, metavar="ROAD",
                   choices=ROAD_NAMES + ("all",),
                   help=f"one of: {', '.join(ROAD_NAMES)}, or all; may be repeated "
                        f"(default: {', '.join(ev.THESIS_ROADS)})")
    add_run_options(p, DEFAULT_OUT, ev.DURATION)
    add_params(p)
    p.set_defaults(func=run)


def tables_for_model(data: dict, model: str) -> list[ev.Table]:
    """RMS / PSD-maximum table per quantity, the comfort table and the effort rows."""
    out = [ev.model_table(data, model, q.name) for q in ev.quantities(model)]
    out.append(ev.model_table(data, model, "heave_acc", ("wk_rms", "vdv")))
    out[-1].title = f"{model}: heave acceleration, ISO 2631-1 Wk weighted"
    if model != "passive":
        out.append(ev.model_effort_table(data, model))
    return out


def run(args) -> int:
    model, duration, seed = args.model, args.duration, args.seed
    roads = ev.check_roads(args.road)
    params = load_params(args.params)
    if not args.no_plots:
        files.check_output_folder(args.out)  # before any work: a bad --out costs nothing
    out_dir = Path(args.out)
    design_info = None
    with stage(f"preparing {model}"):
        if model == "passive":
            loop = ev.default_loop("passive", params)
        else:
            design = default_design(model, params)
            loop, design_info = design.closed_loop, ev.design_summary(design)
    with stage(f"simulating {len(roads)} road(s), {duration:g} s each"):
        results = ev.run_all({model: loop}, roads, duration=duration, seed=seed, params=params,
                             on_run=lambda m, r: logger.info(f"road {r}"))
    with stage("evaluating"):
        data = ev.evaluate(results, params=params)
    tables = tables_for_model(data, model)
    figures = []
    if not args.no_plots:
        with stage(f"writing plots to {out_dir}"):
            for road in roads:
                figures += ev_figures(results[model], model, road, out_dir, seed, params)
    if args.json:
        doc = {"command": "simulate", "model": model, "roads": roads, "duration": duration,
               "dt": SAMPLE_TIME, "seed": seed, "noise_seed": ev.noise_seed(seed),
               "design": design_info, "metrics": data["metrics"][model],
               "tables": [t.as_dict() for t in tables],
               "figures": [str(p) for p in figures]}
        sys.stdout.write(files.dumps_json(doc))
        return 0
    noise = "no sensor noise" if model == "passive" else \
        f"Table 3.1 sensor noise seed {ev.noise_seed(seed)}"
    print(f"symsusp simulate: {model}, roads {', '.join(roads)}; {duration:g} s at "
          f"dt = {SAMPLE_TIME:g} s, road seed {seed}, {noise}")
    if design_info:
        print(f"default design: gamma = {design_info['gamma']:.4g}, controller order "
              f"{design_info['controller_order']}")
    print()
    ev.print_tables(tables)
    print(f"wrote {len(figures)} figure files to {out_dir}")
    return 0


def ev_figures(results_by_road: dict, model: str, road: str, out_dir: Path, seed=None,
               params=None):
    """Time-series and PSD figures of one model on one road."""
    from ..study import plots

    return plots.road_figures({model: results_by_road[road]}, road, out_dir, f"{model}_",
                              seed=seed, params=params)
