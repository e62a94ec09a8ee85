"""The robustness study of the default designs: every mu result of the report for one loop.

:func:`analyze` runs, for the passive car or the default H-infinity design of an active
model (:func:`symsusp.study.designs.default_design`), the mu robust-stability analysis with
and without the unmodelled actuator blocks, the re-derived worst case, the Monte-Carlo
check, the worst-case RMS over the Table 3.1 vertices and the robust-performance mu
(:mod:`symsusp.robustness` does each one).
"""

from __future__ import annotations

from .. import robustness as rob
from ..design.genplant import closed_loop
from ..errors import ModelError
from ..log import stage
from ..models.model import as_model
from ..models.params import Parameters
from .designs import default_design

__all__ = ["analyze"]


def analyze(model, params: Parameters | None = None, *, omega=None, samples: int = 2000,
            seed: int = 0, refine: bool = True, performance: bool = True, lower="peak") -> dict:
    """Every robustness result of the report for one model's default loop, JSON-ready.

    The loop is the default H-infinity design of ``model`` if it has actuators with linear
    authority, else its open-loop plant (the passive car; a semi-active car at its nominal
    damping).  With actuators the analysis is repeated with the unmodelled blocks of (3.8).
    """
    model = as_model(model)
    params = model.default_params() if params is None else params
    if not rob.analysable(model):
        raise ModelError(f"model {model.name!r} declares no uncertain parameter; there is "
                         "nothing to analyse")
    design = default_design(model, params)
    loop = closed_loop(model, None, params) if design is None else design.closed_loop
    # before any analysis: a sample count that cannot fit is refused now, not after the mu
    # sweep (one uncertain block per uncertain parameter, at least)
    rob.check_samples(samples, loop.nstates, max(len(params.uncertainty), 1))
    out = {"model": model.name, "gamma": None if design is None else float(design.result.gamma)}
    variants = (False,) if design is None else (False, True)
    if design is not None:
        out["unmodelled_gain"] = params.unmodelled_gain
    for unm in variants:
        key = "parametric_unmodelled" if unm else "parametric"
        with stage(f"mu robust stability, {model.name}, {key.replace('_', ' + ')}"):
            rs = rob.stability(loop, omega=omega, unmodelled=unm, refine=refine, lower=lower)
            check = rob.verify_worst_case(rs)
        out[key] = rob.stability_summary(rs, check)
        if not unm:
            with stage(f"Monte-Carlo ({samples} samples + vertices) inside the margin"):
                out[key]["monte_carlo"] = rob.monte_carlo(rs, samples, seed)
    with stage("worst-case RMS over the vertices of the uncertainty box"):
        out["worst_case_rms"] = rob.worst_case_rms(loop)
    if performance and design is not None:
        with stage(f"mu robust performance, {model.name}"):
            rp = rob.robust_performance(design, omega=omega, refine=refine, lower=lower)
        out["robust_performance"] = {"blocks": [list(b) for b in rp.blocks],
                                     "gamma": rp.gamma, "nominal_peak": rp.nominal_peak,
                                     **rob.sweep_summary(rp.sweep)}
    return out
