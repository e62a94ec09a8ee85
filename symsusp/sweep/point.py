"""Evaluation of one sweep point: certified synthesis, exact stationary metrics, effort, power.

:func:`evaluate` is a pure function of ``(spec, index)``: it never raises for a bad design
(a point that cannot be designed or measured gets ``status`` ``'infeasible'`` or
``'failed'`` and its ``reason``), so a failing point never stops a sweep, and it returns one
flat row (a ``dict`` of numbers and strings) ready for the Parquet table.

What is measured, per case ``(road, speed)`` of the spec, with the declared sensor noise,
from the exact stationary covariance of the ZOH closed loop at
:data:`symsusp.sim.SAMPLE_TIME` (:func:`symsusp.sim.stationary.stationary_covariance`; no
simulation):

* ``comfort``: the ISO 2631-1 ``Wk``-weighted RMS of every comfort output whose declared
  weighting is ``Wk`` (the filter is appended to the loop, so the RMS is exact), divided by
  the passive reference's (the model of the family without actuators, same parameters);
* ``tyre``, ``travel``: RMS of the road-holding and travel outputs / passive, mean over them;
* ``power``: the mean positive mechanical power ``E[max(F v, 0)]`` of each actuator (force
  and extension-rate outputs by role), exact for the jointly Gaussian stationary ``F`` and
  ``v``: with standard deviations ``sF``, ``sv`` and correlation ``rho``,
  ``E[F v] = rho sF sv`` and ``E|F v| = (2/pi) sF sv (sqrt(1 - rho^2) + rho asin(rho))``,
  so ``E[max(F v, 0)] = (E|F v| + E[F v]) / 2``; summed over the actuators;
* ``command``: ``3 RMS(command) / command_range``, the largest over actuators and cases.

The gamma certificate of each point: ``gamma`` (certified upper bound on the closed-loop
norm its controller achieves, :func:`symsusp.hinf.synthesize`), ``closed_loop_norm``, the
bisection's final bracket ``gamma_bracket_low`` < ``gamma_bracket_high`` (relative width
``gamma_tol``; its low end is a gamma SB10AD did not certify a controller at) and
``gamma_lower``, the largest gamma SB10AD reported infeasible (0 if none was met).

Each objective column is the mean over the cases; the per-case values are kept as
``<objective>.<case>`` columns.  ``mu_margin`` (optional) is the robust-stability margin of
:func:`symsusp.robustness.stability` on a coarse grid of ``mu.points`` frequencies.
"""

from __future__ import annotations

import functools
import hashlib
import math
import platform
import time
import traceback

import numpy as np

from .. import blas, hinf, resources
from ..errors import SymsuspError
from ..models.model import as_model
from ..sim import SAMPLE_TIME
from .spec import Spec

__all__ = ["evaluate", "gaussian_mean_positive_product", "versions", "STATUSES"]

STATUSES = ("ok", "infeasible", "failed")


def gaussian_mean_positive_product(var_x: float, var_y: float, cov_xy: float) -> float:
    """``E[max(x y, 0)]`` for zero-mean jointly Gaussian ``x``, ``y``.

    Examples
    --------
    >>> round(gaussian_mean_positive_product(1.0, 1.0, 1.0), 12)  # x = y: E[x^2] = 1
    1.0
    >>> round(gaussian_mean_positive_product(1.0, 1.0, 0.0), 6)   # independent: E|xy|/2
    0.31831
    """
    sx, sy = math.sqrt(max(var_x, 0.0)), math.sqrt(max(var_y, 0.0))
    if sx == 0.0 or sy == 0.0:
        return 0.0
    rho = max(-1.0, min(1.0, cov_xy / (sx * sy)))
    mean = rho * sx * sy
    mean_abs = 2.0 / math.pi * sx * sy * (math.sqrt(1.0 - rho * rho) + rho * math.asin(rho))
    return 0.5 * (mean_abs + mean)


@functools.lru_cache(maxsize=1)
def versions() -> str:
    """Tool versions and the generated/ derivation hash, as one canonical JSON string."""
    import json
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("symsusp", "numpy", "scipy", "control", "slycot", "casadi"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:  # pragma: no cover
            out[name] = "unknown"
    try:
        manifest = json.loads((resources.generated_dir() / "manifest.json").read_text())
        out["generated"] = manifest["derivation_sources_sha256"]["*"][:16]
    except (OSError, KeyError, ValueError):  # pragma: no cover
        out["generated"] = "unknown"
    return json.dumps(out, sort_keys=True)


def _weighted_loop(loop, model):
    """``loop`` with a Wk filter appended to each comfort output declared ``Wk``-weighted;
    the extra outputs are named ``wk:<output>``."""
    import control

    from ..sim.metrics import wk_filter

    names = [s.name for s in model.outputs_with_role("comfort") if s.weighting == "Wk"]
    if not names:
        return loop, []
    filters = []
    for n in names:
        W = wk_filter()
        filters.append(control.ss(W.A, W.B, W.C, W.D, inputs=[n], outputs=[f"wk:{n}"],
                                  states=[f"wk:{n}.x{i}" for i in range(W.nstates)],
                                  name=f"Wk_{n}"))
    outs = list(loop.output_labels) + [f"wk:{n}" for n in names]
    sys = control.interconnect([loop, *filters], inplist=list(loop.input_labels),
                               outlist=outs, inputs=list(loop.input_labels), outputs=outs)
    return control.ss(sys.A, sys.B, sys.C, sys.D, inputs=list(loop.input_labels),
                      outputs=outs), names


def _covariance(sys, model, params, road, speed, noise):
    from ..sim.stationary import stationary_covariance

    P, Ct, Dn, S = stationary_covariance(sys, road, params=params, speed=speed,
                                         dt=SAMPLE_TIME, noise=noise, model=model)
    cov = Ct @ P @ Ct.T
    if S.size:
        cov = cov + Dn @ S @ Dn.T
    return cov


def metrics(model, loop, passive_loop, params, cases, labels) -> dict:
    """The per-case and mean metrics of the module docstring, as flat columns."""
    from ..design.genplant import noise_inputs

    sys, wk = _weighted_loop(loop, model)
    ref, _ = _weighted_loop(passive_loop, model)
    noise = noise_inputs(model, params)
    out_l, out_r = list(sys.output_labels), list(ref.output_labels)
    holding = [s.name for s in model.outputs_with_role("road-holding")]
    travel = [s.name for s in model.outputs_with_role("travel")]
    limits = {}
    acts = []
    for a in model.actuators:
        force = next(s.name for s in model.outputs_with_role("actuator-force")
                     if s.actuator == a.name)
        speed = next(s.name for s in model.outputs_with_role("actuator-speed")
                     if s.actuator == a.name)
        command = next((s.name for s in model.outputs_with_role("effort")
                        if s.actuator == a.name), None)
        acts.append((force, speed))
        if command is not None and a.command_range:
            limits[command] = float(a.command_range)
    row: dict = {}
    per: dict[str, list[float]] = {k: [] for k in ("comfort", "tyre", "travel", "power",
                                                   "command")}
    for (road, speed), label in zip(cases, labels):
        C = _covariance(sys, model, params, road, speed, noise)
        R = _covariance(ref, model, params, road, speed, None)
        rms = {n: math.sqrt(max(C[i, i], 0.0)) for i, n in enumerate(out_l)}
        rms_ref = {n: math.sqrt(max(R[i, i], 0.0)) for i, n in enumerate(out_r)}
        values = {
            "comfort": float(np.mean([rms[f"wk:{n}"] / rms_ref[f"wk:{n}"] for n in wk]))
            if wk else math.nan,
            "tyre": float(np.mean([rms[n] / rms_ref[n] for n in holding])),
            "travel": float(np.mean([rms[n] / rms_ref[n] for n in travel])),
            "power": float(sum(gaussian_mean_positive_product(
                C[out_l.index(f), out_l.index(f)], C[out_l.index(v), out_l.index(v)],
                C[out_l.index(f), out_l.index(v)]) for f, v in acts)),
            "command": max((3.0 * rms[c] / lim for c, lim in limits.items()), default=math.nan),
        }
        for k, v in values.items():
            row[f"{k}.{label}"] = v
            per[k].append(v)
        for n in wk:
            row[f"wk_rms.{n}.{label}"] = rms[f"wk:{n}"]
    for k, vs in per.items():
        row[k] = float(max(vs)) if k == "command" else float(np.mean(vs))
    return row


def _constraint_reason(spec: Spec, row: dict) -> str:
    broken = []
    for col, (lo, hi) in spec.constraints.items():
        v = row.get(col, math.nan)
        if not math.isfinite(v) or (lo is not None and v < lo) or (hi is not None and v > hi):
            bound = " and ".join(b for b in ((f">= {lo:g}" if lo is not None else ""),
                                             (f"<= {hi:g}" if hi is not None else "")) if b)
            broken.append(f"{col} = {v:.4g} (allowed {bound})")
    return "; ".join(broken)


def evaluate(spec: Spec, index: int) -> dict:
    """One row of the results table for point ``index`` of ``spec`` (never raises for a
    bad design; see the module docstring)."""
    from ..design import catalog
    from ..design.genplant import WeightSpec, closed_loop, generalized_plant
    from ..study.designs import reference

    started = time.perf_counter(), time.process_time()
    point = spec.point(index)
    row: dict = {"point_id": point.point_id, "index": point.index, "kind": point.kind,
                 "model": point.model, "design": point.design or "", **point.coordinates,
                 **{f"weight.{k}": v for k, v in point.weights.items()
                    if isinstance(v, (int, float)) and not isinstance(v, bool)},
                 "status": "failed", "reason": "", "seed": spec.seed,
                 "spec_sha256": spec.sha256()[:16], "versions": versions()}
    timing = {"t_synthesis": 0.0, "t_metrics": 0.0, "t_mu": 0.0}
    try:
        model = as_model(point.model, spec.generated)
        params = model.default_params().replace(**point.params)
        row["params_sha256"] = hashlib.sha256(params.to_toml().encode()).hexdigest()[:16]
        weights = WeightSpec.from_dict(point.weights)
        problem = (catalog.problem_of(model, weights) if point.design is None else
                   catalog.design(point.design, spec.generated).with_gains(**weights.as_dict()))
        with blas.single_threaded():  # deterministic bits, and faster on small matrices
            t = time.perf_counter()
            P = generalized_plant(model, problem, params)
            try:
                result = hinf.synthesize(P, gamma_tol=spec.gamma_tol)
            except SymsuspError as exc:
                timing["t_synthesis"] = time.perf_counter() - t
                status = "infeasible" if "no controller certified" in str(exc) else "failed"
                row.update(status=status, reason=f"synthesis: {exc}")
                return _finish(row, timing, started)
            timing["t_synthesis"] = time.perf_counter() - t
            diag = result.diagnostics
            low = max((g for g, status in diag.history
                       if status != "certified" and g < diag.gamma_bisection), default=0.0)
            row.update(gamma=float(result.gamma), gamma_lower=float(result.gamma_lower),
                       gamma_bracket_low=float(low),
                       gamma_bracket_high=float(diag.gamma_bisection),
                       gamma_tol=float(result.gamma_tol),
                       closed_loop_norm=float(result.closed_loop_norm),
                       sb10ad_calls=int(result.iterations), controller_order=int(result.K.nstates))
            t = time.perf_counter()
            loop = closed_loop(model, result.K, params, problem=problem)
            passive = closed_loop(reference(model, problem), None, params)
            row.update(metrics(model, loop, passive, params, spec.cases, spec.case_labels()))
            timing["t_metrics"] = time.perf_counter() - t
            if "mu_margin" in spec.objectives:
                from .. import robustness

                t = time.perf_counter()
                rs = robustness.stability(loop, omega=np.logspace(-1, 3, spec.mu_points),
                                          unmodelled=spec.mu_unmodelled)
                row["mu_margin"] = float(rs.margin)
                timing["t_mu"] = time.perf_counter() - t
        reason = _constraint_reason(spec, row)
        row.update(status="infeasible" if reason else "ok",
                   reason=f"constraints: {reason}" if reason else "")
    except Exception as exc:  # a failing point never stops the sweep: it is recorded
        where = traceback.extract_tb(exc.__traceback__)[-1]
        row.update(status="failed", reason=f"{type(exc).__name__}: {exc} "
                                           f"(at {where.filename.rsplit('/', 1)[-1]}:"
                                           f"{where.lineno})")
    return _finish(row, timing, started)


def _finish(row: dict, timing: dict, started: tuple[float, float]) -> dict:
    row.update(timing)
    row["t_total"] = time.perf_counter() - started[0]
    row["t_cpu"] = time.process_time() - started[1]  # this process's CPU time (all threads)
    row["host"] = platform.node()
    return row
