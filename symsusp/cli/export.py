"""``symsusp export fmu MODEL --out FILE.fmu`` and ``symsusp export c DESIGN --dt T --out DIR``.

``export fmu`` writes an FMI 2.0 FMU (model exchange and co-simulation) of a model's
nonlinear equations, every parameter tunable, optionally with a stored H-infinity design
inside (``--controller DESIGN``, discretized at ``--dt``); the binary is compiled for this
platform at export time and the C sources travel inside (:mod:`symsusp.export.fmu`).
``export c`` writes a stored design's discrete-time controller as dependency-free C99 with
a test harness (:mod:`symsusp.export.ccode`).  Everything is checked before any work is done.
"""

from __future__ import annotations

import argparse
import math

from ..sim import SAMPLE_TIME
from .options import (
    add_design_option,
    add_generated,
    add_model_option,
    add_params,
    add_workspace,
    params_for,
)


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (math.isfinite(value) and 0 < value <= 1.0):
        raise argparse.ArgumentTypeError(f"{text} is not allowed; give a number of seconds "
                                         "> 0 and <= 1")
    return value


def configure(p, context) -> None:
    sub = p.add_subparsers(dest="export_kind", metavar="KIND", required=True)
    fmu = sub.add_parser("fmu", help="an FMI 2.0 FMU (model exchange and co-simulation)",
                         description="Write an FMI 2.0 FMU of a model (model exchange and "
                                     "co-simulation with RK4 at a fixed step), optionally "
                                     "with a stored H-infinity design inside.")
    add_model_option(fmu, context, positional=True)
    fmu.add_argument("--out", required=True, metavar="FILE.fmu", help="the FMU file to write")
    add_design_option(fmu, context, name="--controller",
                      help_text="a declared design of MODEL to put inside (closed loop)")
    fmu.add_argument("--dt", type=_seconds, default=SAMPLE_TIME, metavar="T",
                     help=f"controller sample time [s] (default {SAMPLE_TIME})")
    from ..export.fmu import DEFAULT_STEP

    fmu.add_argument("--step", type=_seconds, default=DEFAULT_STEP, metavar="H",
                     help=f"fixed RK4 step of the co-simulation [s] (default {DEFAULT_STEP:g})")
    fmu.add_argument("--limits", choices=("none", "typical"), default="none",
                     help="nonlinear limits inside the FMU: none (default: exact geometry "
                          "only) or typical (end stops at 0.05 m, tyre lift-off, the "
                          "actuators' declared command range, as Limits.typical)")
    add_params(fmu)
    add_generated(fmu)
    add_workspace(fmu)
    c = sub.add_parser("c", help="a stored design's discrete controller as C99",
                       description="Write a stored design's discrete-time controller as "
                                   "dependency-free C99 (header, fixed-step step(), no "
                                   "dynamic allocation) with a test harness.")
    add_design_option(c, context, positional=True, help_text="a declared design")
    c.add_argument("--dt", type=_seconds, default=SAMPLE_TIME, metavar="T",
                   help=f"sample time [s] (default {SAMPLE_TIME})")
    c.add_argument("--out", required=True, metavar="DIR", help="folder to write")
    add_params(c)
    add_generated(c)
    add_workspace(c)
    p.set_defaults(func=run)


def run(args) -> int:
    return {"fmu": run_fmu, "c": run_c}[args.export_kind](args)


def run_fmu(args) -> int:
    from ..export.fmu import build_fmu
    from ..models.model import model as load_model
    from ..sim.nonlinear import Limits

    model = load_model(args.model, args.generated)
    params = params_for(args, model)
    limits = Limits.typical(model) if args.limits == "typical" else None
    path = build_fmu(model, args.out, design=args.controller, params=params, step=args.step,
                     dt=args.dt, limits=limits)
    print(path)
    return 0


def run_c(args) -> int:
    from ..design import catalog
    from ..export.ccode import export_controller
    from ..models.model import model as load_model

    model = load_model(catalog.design(args.design, args.generated).model, args.generated)
    params = params_for(args, model)
    print(export_controller(args.design, args.out, dt=args.dt, params=params,
                            generated=args.generated))
    return 0
