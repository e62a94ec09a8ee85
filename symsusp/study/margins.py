"""The robustness study of the default designs: every mu result of the report for one loop.

:func:`analyze` runs, for the passive car or the default H-infinity design of an active
model (:func:`symsusp.study.designs.default_design`), the mu robust-stability analysis with
and without the unmodelled actuator blocks, the re-derived worst case, the Monte-Carlo
check, the worst-case RMS over the Table 3.1 vertices and the robust-performance mu
(:mod:`symsusp.robustness` does each one).
"""

from __future__ import annotations

from .. import robustness as rob
from ..log import stage
from ..model.params import VehicleParams
from .designs import default_design

__all__ = ["analyze"]


def analyze(model: str, params: VehicleParams | None = None, *, omega=None,
            samples: int = 2000, seed: int = 0, refine: bool = True,
            performance: bool = True, lower="peak") -> dict:
    """Everything of parts 3-4 for one model, as a JSON-ready dict (used by the CLI)."""

    rob._check_model(model)
    params = VehicleParams() if params is None else params
    design = default_design(model, params)
    K = None if design is None else design.K
    out = {"model": model, "gamma": None if design is None else float(design.result.gamma)}
    variants = (False,) if model == "passive" else (False, True)
    if model != "passive":
        out["unmodelled_gain"] = params.unmodelled_gain
    for unm in variants:
        key = "parametric_unmodelled" if unm else "parametric"
        with stage(f"mu robust stability, {model}, {key.replace('_', ' + ')}"):
            rs = rob.stability(model, K, params, omega=omega, unmodelled=unm, refine=refine,
                           lower=lower)
            check = rob.verify_worst_case(rs, K, params)
        out[key] = rob.stability_summary(rs, params, check)
        if not unm:
            with stage(f"Monte-Carlo ({samples} samples + vertices) inside the margin"):
                out[key]["monte_carlo"] = rob.monte_carlo(rs, samples, seed)
    with stage("worst-case RMS over the Table 3.1 vertices"):
        out["worst_case_rms"] = rob.worst_case_rms(model, K, params)
    if performance and design is not None:
        with stage(f"mu robust performance, {model}"):
            rp = rob.robust_performance(model, design, params, omega=omega, refine=refine,
                                    lower=lower)
        out["robust_performance"] = {"blocks": [list(b) for b in rp.blocks],
                                     "gamma": rp.gamma, "nominal_peak": rp.nominal_peak,
                                     **rob.sweep_summary(rp.sweep)}
    return out
