"""An independent Newton-Euler model of the linear half car, written by hand for the tests.

It shares nothing with ``derivations/`` but the sign conventions of the half car's declaration:
the forces on each body are summed directly (small pitch angles, coordinates from the
static equilibrium so that gravity and preloads cancel), and every matrix column is the
response of the right-hand side to one unit state or input.
"""

from __future__ import annotations

import numpy as np

import symsusp
from symsusp.models.model import MATRIX_BLOCKS


def _rhs(model, p, x, w, u):
    """State derivative, outputs (z, y, monitor) of the linear model by force balance."""
    P = p.as_dict()
    travel_f = x["z_b"] - P["l_f"] * x["theta"] - x["z_wf"]
    travel_r = x["z_b"] + P["l_r"] * x["theta"] - x["z_wr"]
    rate_f = x["dz_b"] - P["l_f"] * x["dtheta"] - x["dz_wf"]
    rate_r = x["dz_b"] + P["l_r"] * x["dtheta"] - x["dz_wr"]
    series_f = x.get("s_f", 0.0)
    series_r = x.get("s_r", 0.0)
    actuator_f = {"full-active": x.get("F_f", 0.0), "full-active-ideal": u.get("u_f", 0.0)}.get(model, 0.0)
    actuator_r = {"full-active": x.get("F_r", 0.0), "full-active-ideal": u.get("u_r", 0.0)}.get(model, 0.0)
    # upward force of each strut on the body (and downward on its wheel)
    strut_f = -P["k_bf"] * (travel_f - series_f) - P["c_bf"] * rate_f + actuator_f
    strut_r = -P["k_br"] * (travel_r - series_r) - P["c_br"] * rate_r + actuator_r
    acc = {
        "z_b": (strut_f + strut_r) / P["M_b"],
        "theta": (-P["l_f"] * strut_f + P["l_r"] * strut_r) / P["J_y"],
        "z_wf": (-strut_f - P["k_wf"] * (x["z_wf"] - w["h_f"])) / P["m_wf"],
        "z_wr": (-strut_r - P["k_wr"] * (x["z_wr"] - w["h_r"])) / P["m_wr"],
    }
    dx = {"z_b": x["dz_b"], "theta": x["dtheta"], "z_wf": x["dz_wf"], "z_wr": x["dz_wr"],
          "dz_b": acc["z_b"], "dtheta": acc["theta"], "dz_wf": acc["z_wf"], "dz_wr": acc["z_wr"]}
    if model == "slow-active":
        for a in "fr":
            om, ze = P[f"omega_lpf_{a}"], P[f"zeta_lpf_{a}"]
            dx[f"s_{a}"] = x[f"ds_{a}"]
            dx[f"ds_{a}"] = om**2 * (u[f"u_{a}"] - x[f"s_{a}"]) - 2 * ze * om * x[f"ds_{a}"]
    if model == "full-active":
        for a in "fr":
            dx[f"F_{a}"] = P[f"omega_fa_{a}"] * (u[f"u_{a}"] - x[f"F_{a}"])
    out = {
        "tyre_f": x["z_wf"] - w["h_f"], "tyre_r": x["z_wr"] - w["h_r"],
        "heave_acc": acc["z_b"], "pitch_acc": acc["theta"],
        "travel_f": travel_f, "travel_r": travel_r,
        "cmd_f": u.get("u_f", 0.0), "cmd_r": u.get("u_r", 0.0),
        "y_heave_acc": acc["z_b"], "y_pitch_acc": acc["theta"],
        "y_wheel_acc_f": acc["z_wf"], "y_wheel_acc_r": acc["z_wr"],
        "y_travel_f": travel_f, "y_travel_r": travel_r, "y_pitch_rate": x["dtheta"],
    }
    if model == "slow-active":
        out.update(act_force_f=P["k_bf"] * (series_f - travel_f),
                   act_force_r=P["k_br"] * (series_r - travel_r),
                   act_speed_f=x["ds_f"], act_speed_r=x["ds_r"])
    elif model != "passive":
        out.update(act_force_f=actuator_f, act_force_r=actuator_r,
                   act_speed_f=rate_f, act_speed_r=rate_r)
    return dx, out


def matrices(model, params) -> dict[str, np.ndarray]:
    """All linear blocks of ``model`` by unit responses of the force balance."""
    xs, ws, us = symsusp.model(model).states, symsusp.model(model).disturbances, symsusp.model(model).controls
    rows = {"states": xs, "performance": symsusp.model(model).performance,
            "measured": symsusp.model(model).measured, "monitor": symsusp.model(model).monitor}
    cols = {"states": xs, "disturbances": ws, "controls": us}
    out = {}
    for block, (row_group, col_group) in MATRIX_BLOCKS.items():
        M = np.zeros((len(rows[row_group]), len(cols[col_group])))
        for j, name in enumerate(cols[col_group]):
            x = dict.fromkeys(xs, 0.0)
            w = dict.fromkeys(ws, 0.0)
            u = dict.fromkeys(us, 0.0)
            {"states": x, "disturbances": w, "controls": u}[col_group][name] = 1.0
            dx, y = _rhs(model, params, x, w, u)
            values = dx if row_group == "states" else y
            M[:, j] = [values[r] for r in rows[row_group]]
        out[block] = M
    return out
