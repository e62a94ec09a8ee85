"""The model variants as first-order systems ``x' = f(x, w, u, e, p)`` with outputs.

Variants (:data:`symsusp.model.names.MODELS`):

* ``passive`` -- springs, dampers, tyres;
* ``slow-active`` -- a displacement actuator ``s = u'`` in series with each spring, behind the
  2nd-order low-pass (2.16); the damper is in parallel with spring + actuator;
* ``full-active`` -- a force actuator in parallel with spring and damper, behind the lag (2.26);
* ``full-active-ideal`` -- the same without the lag (the force is the command), as in the
  thesis appendix 6.2.

Every variant also takes the element forces ``e`` (end stops, tyre correction) that the
nonlinear simulation uses; the linear model is taken at ``e = 0``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from symsusp.model import names
from symsusp.model.plants import ELEMENT_FORCES, STATIC_FORCES

from . import actuators, halfcar
from .symbols import PARAMS, P, signal, signals


@dataclass(frozen=True)
class SymbolicModel:
    """A model variant: symbols, state derivative and outputs, all in declared order."""

    name: str
    x: tuple[sp.Symbol, ...]
    w: tuple[sp.Symbol, ...]
    u: tuple[sp.Symbol, ...]
    e: tuple[sp.Symbol, ...]
    p: tuple[sp.Symbol, ...]
    f: sp.Matrix  # x'
    z: sp.Matrix  # performance outputs
    y: sp.Matrix  # measured outputs
    m: sp.Matrix  # monitor outputs
    energy: sp.Expr  # mechanical energy T + V (springs, tyres, gravity)
    statics: sp.Matrix  # static preloads, names in symsusp.model.plants.STATIC_FORCES

    def operating_point(self) -> dict[sp.Symbol, int]:
        """The static equilibrium ``x = 0, w = 0, u = 0, e = 0`` (see :func:`equilibrium_residual`)."""
        return {s: 0 for s in self.x + self.w + self.u + self.e}


def _strut_terms(model: str, x: dict[str, sp.Symbol], u: dict[str, sp.Symbol],
                 e: dict[str, sp.Symbol]):
    """Series displacements, parallel strut forces and actuator rows for ``model``."""
    zero = sp.Integer(0)
    series = {"f": zero, "r": zero}
    strut = {"f": e["F_stop_f"], "r": e["F_stop_r"]}
    rows: list[sp.Expr] = []
    if model == "slow-active":
        series = {"f": x["s_f"], "r": x["s_r"]}
        ds_f, dds_f = actuators.low_pass_second_order(
            x["s_f"], x["ds_f"], u["u_f"], P["omega_lpf_f"], P["zeta_lpf_f"])
        ds_r, dds_r = actuators.low_pass_second_order(
            x["s_r"], x["ds_r"], u["u_r"], P["omega_lpf_r"], P["zeta_lpf_r"])
        rows = [ds_f, ds_r, dds_f, dds_r]  # order of names.states: s_f, s_r, ds_f, ds_r
    elif model == "full-active":
        strut = {a: strut[a] + x[f"F_{a}"] for a in "fr"}
        rows = [actuators.first_order_lag(x["F_f"], u["u_f"], P["omega_fa_f"]),
                actuators.first_order_lag(x["F_r"], u["u_r"], P["omega_fa_r"])]
    elif model == "full-active-ideal":
        strut = {a: strut[a] + u[f"u_{a}"] for a in "fr"}
    return series, strut, rows


def _monitor(model: str, x, travel, travel_rate, u) -> list[sp.Expr]:
    if model == "passive":
        return []
    if model == "slow-active":
        force = [P["k_bf"] * (x["s_f"] - travel[0]), P["k_br"] * (x["s_r"] - travel[1])]
        speed = [x["ds_f"], x["ds_r"]]
    elif model == "full-active":
        force, speed = [x["F_f"], x["F_r"]], list(travel_rate)
    else:
        force, speed = [u["u_f"], u["u_r"]], list(travel_rate)
    return force + speed


@functools.lru_cache(maxsize=None)
def build(model: str) -> SymbolicModel:
    """Derive ``model`` from the Lagrangian; cached (derivation takes about a second)."""
    names.check_model(model)
    xs = signals(names.states(model))
    ws = signals(names.disturbances(model))
    us = signals(names.controls(model))
    es = signals(ELEMENT_FORCES)
    x = {s.name: s for s in xs}
    w = {s.name: s for s in ws}
    u = {s.name: s for s in us}
    e = {s.name: s for s in es}
    series, strut, actuator_rows = _strut_terms(model, x, u, e)
    inputs = halfcar.HalfCarInputs(
        s_f=series["f"], s_r=series["r"], strut_f=strut["f"], strut_r=strut["r"],
        wheel_f=e["F_tyre_f"], wheel_r=e["F_tyre_r"], h_f=w["h_f"], h_r=w["h_r"])
    acc, energy = halfcar.equations_of_motion(inputs)
    velocities = [x[n] for n in names.states("passive")[4:8]]
    f = sp.Matrix(velocities + list(acc) + actuator_rows)

    q = [x[n] for n in names.COORDINATES]
    z_bf, z_br = halfcar.body_points(q)
    travel = (z_bf - x["z_wf"], z_br - x["z_wr"])
    # d/dt of the travel by the chain rule on the plain state symbols
    travel_rate = tuple(sum(sp.diff(tr, q[i]) * velocities[i] for i in range(4)) for tr in travel)
    acc_by_name = dict(zip(names.COORDINATES, acc))
    z_values = {
        "tyre_f": x["z_wf"] - w["h_f"], "tyre_r": x["z_wr"] - w["h_r"],
        "heave_acc": acc_by_name["z_b"], "pitch_acc": acc_by_name["theta"],
        "travel_f": travel[0], "travel_r": travel[1],
        "cmd_f": u.get("u_f"), "cmd_r": u.get("u_r"),
    }
    y_values = {
        "y_heave_acc": acc_by_name["z_b"], "y_pitch_acc": acc_by_name["theta"],
        "y_wheel_acc_f": acc_by_name["z_wf"], "y_wheel_acc_r": acc_by_name["z_wr"],
        "y_travel_f": travel[0], "y_travel_r": travel[1], "y_pitch_rate": x["dtheta"],
    }
    z = sp.Matrix([z_values[n] for n in names.performance(model)])
    y = sp.Matrix([y_values[n] for n in names.measured(model)])
    m = sp.Matrix(_monitor(model, x, travel, travel_rate, u))
    loads = halfcar.static_loads()
    statics = sp.Matrix([loads[n] for n in STATIC_FORCES])
    return SymbolicModel(model, xs, ws, us, es, PARAMS, f, z, y, m, energy, statics)


def equilibrium_residual(model: SymbolicModel) -> sp.Matrix:
    """``f`` at the declared operating point, simplified: the zero matrix proves that
    ``x = 0`` is a static equilibrium for *every* parameter set (preloads balance gravity)."""
    return sp.simplify(model.f.subs(model.operating_point()))


def jacobians(model: SymbolicModel) -> dict[str, sp.Matrix]:
    """Symbolic linear blocks ``A ... Dm2`` at the static equilibrium.

    ``sin``/``cos`` of the pitch at ``theta = 0`` evaluate exactly; no other
    simplification is applied.
    """
    at = model.operating_point()
    groups = {"states": model.x, "disturbances": model.w, "controls": model.u}
    rows = {"states": model.f, "performance": model.z, "measured": model.y, "monitor": model.m}
    out = {}
    for block, (row_group, col_group) in names.MATRIX_BLOCKS.items():
        expr, wrt = rows[row_group], groups[col_group]
        if len(wrt) == 0 or expr.shape[0] == 0:
            out[block] = sp.zeros(expr.shape[0], len(wrt))
        else:
            # xreplace: the operating point is plain symbols -> numbers (much faster than subs)
            out[block] = expr.jacobian(sp.Matrix(wrt)).xreplace(at)
    return out


def gravity_symbol() -> sp.Symbol:
    """The gravity parameter, for checks that it drops out of the linear model."""
    return P["g"]


def parameter(name: str) -> sp.Symbol:
    """The sympy symbol of parameter ``name``."""
    return P[name]


__all__ = ["SymbolicModel", "build", "equilibrium_residual", "jacobians", "gravity_symbol",
           "parameter", "signal"]
