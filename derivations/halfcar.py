"""The 4-DOF half car by Lagrange's equations.

Generalized coordinates ``q = (z_b, theta, z_wf, z_wr)`` (see :mod:`symsusp.model.names` for the
sign conventions), measured from the static equilibrium with the body level.

* Kinematics (exact in pitch): ``z_bf = z_b - l_f sin(theta)``, ``z_br = z_b + l_r sin(theta)``.
* Kinetic energy ``T = M_b z_b'^2/2 + J_y theta'^2/2 + m_wf z_wf'^2/2 + m_wr z_wr'^2/2``
  (``z_b`` is the centre of mass, so there is no coupling term).
* Potential energy: gravity on the three bodies plus the springs and tyres, each with the
  static preload that balances gravity at ``q = 0`` (a spring stretched by ``e`` from its
  equilibrium length stores ``k (e - F0/k)^2 / 2``, ``F0`` the static compression force).
  The slow-active spring is stretched by ``z_bf - z_wf - s_f`` (``s_f = u'_f``).
* Rayleigh dissipation ``R = c_bf (z_bf' - z_wf')^2/2 + c_br (z_br' - z_wr')^2/2``.
* Generalized forces of the strut forces ``F`` (actuator, end stop; positive pushing the
  body point up and the wheel down) and of wheel forces (tyre correction), by virtual work.

The Euler-Lagrange equations ``d/dt dL/dq' - dL/dq + dR/dq' = Q`` are formed explicitly
(``LagrangesMethod`` takes no dissipation function) and solved for ``q''`` with the
diagonal mass matrix, without simplification.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

from symsusp.model import names

from .symbols import P, signal, t


@dataclass(frozen=True)
class HalfCarInputs:
    """Symbols that enter the mechanics: actuator displacement ``s`` in series with each
    spring, strut forces ``F`` in parallel (actuator + end stop), wheel forces and road."""

    s_f: sp.Expr
    s_r: sp.Expr
    strut_f: sp.Expr
    strut_r: sp.Expr
    wheel_f: sp.Expr
    wheel_r: sp.Expr
    h_f: sp.Expr
    h_r: sp.Expr


def static_loads() -> dict[str, sp.Expr]:
    """Static compression forces of the springs and tyres, from the equilibrium of forces
    and moments on the level body (statically determinate for two axles)."""
    wheelbase = P["l_f"] + P["l_r"]
    spring_f0 = P["M_b"] * P["g"] * P["l_r"] / wheelbase
    spring_r0 = P["M_b"] * P["g"] * P["l_f"] / wheelbase
    return {
        "spring_f0": spring_f0,
        "spring_r0": spring_r0,
        "tyre_f0": spring_f0 + P["m_wf"] * P["g"],
        "tyre_r0": spring_r0 + P["m_wr"] * P["g"],
    }


def coordinates():
    """The generalized coordinates as functions of time, in ``names.COORDINATES`` order."""
    return dynamicsymbols(" ".join(names.COORDINATES))


def body_points(q):
    """Heights of the body above the front and rear axle (exact pitch kinematics)."""
    z_b, theta = q[0], q[1]
    return z_b - P["l_f"] * sp.sin(theta), z_b + P["l_r"] * sp.sin(theta)


def lagrangian_terms(q, inputs: HalfCarInputs):
    """Kinetic energy, potential energy, Rayleigh dissipation and virtual work of ``q``."""
    z_b, theta, z_wf, z_wr = q
    z_bf, z_br = body_points(q)
    d = [sp.diff(qi, t) for qi in q]
    preload = static_loads()
    T = (P["M_b"] * d[0] ** 2 + P["J_y"] * d[1] ** 2
         + P["m_wf"] * d[2] ** 2 + P["m_wr"] * d[3] ** 2) / 2
    spring_f = z_bf - z_wf - inputs.s_f
    spring_r = z_br - z_wr - inputs.s_r
    V = (P["g"] * (P["M_b"] * z_b + P["m_wf"] * z_wf + P["m_wr"] * z_wr)
         + P["k_bf"] * (spring_f - preload["spring_f0"] / P["k_bf"]) ** 2 / 2
         + P["k_br"] * (spring_r - preload["spring_r0"] / P["k_br"]) ** 2 / 2
         + P["k_wf"] * (z_wf - inputs.h_f - preload["tyre_f0"] / P["k_wf"]) ** 2 / 2
         + P["k_wr"] * (z_wr - inputs.h_r - preload["tyre_r0"] / P["k_wr"]) ** 2 / 2)
    R = (P["c_bf"] * sp.diff(z_bf - z_wf, t) ** 2
         + P["c_br"] * sp.diff(z_br - z_wr, t) ** 2) / 2
    # virtual work of the strut forces on (z_bf - z_wf), (z_br - z_wr) and of the wheel forces
    work = (inputs.strut_f * (z_bf - z_wf) + inputs.strut_r * (z_br - z_wr)
            + inputs.wheel_f * z_wf + inputs.wheel_r * z_wr)
    return T, V, R, work


def equations_of_motion(inputs: HalfCarInputs):
    """Accelerations ``q''`` of the half car as expressions in ``q, q'`` (plain symbols).

    Returns ``(accelerations, energy)`` where ``accelerations`` is a tuple in
    ``names.COORDINATES`` order and ``energy`` is ``T + V`` (for the free-response
    energy test), both in terms of the state symbols of :mod:`symsusp.model.names`.
    """
    q = coordinates()
    qd = [sp.diff(qi, t) for qi in q]
    qdd = [sp.diff(qi, t, 2) for qi in q]
    T, V, R, work = lagrangian_terms(q, inputs)
    L = T - V
    # Q_i = d(work)/d(q_i) with the forces held fixed: the forces are symbols, not
    # functions of q, so differentiating the virtual-work expression gives them exactly.
    residuals = [sp.diff(sp.diff(L, qdi), t) - sp.diff(L, qi) + sp.diff(R, qdi) - sp.diff(work, qi)
                 for qi, qdi in zip(q, qd)]
    mass = sp.Matrix([[sp.diff(r, a) for a in qdd] for r in residuals])
    if not mass.is_diagonal():
        raise AssertionError("half-car mass matrix is expected to be diagonal")
    rest = [r.subs({a: 0 for a in qdd}) for r in residuals]
    accelerations = [-rest[i] / mass[i, i] for i in range(4)]
    to_plain = {}
    for qdi, vname in zip(qd, names.states("passive")[4:8], strict=True):
        to_plain[qdi] = signal(vname)
    plain_positions = {qi: signal(n) for qi, n in zip(q, names.COORDINATES)}
    # velocities first: qdi contains qi
    accelerations = tuple(a.subs(to_plain).subs(plain_positions) for a in accelerations)
    energy = (T + V).subs(to_plain).subs(plain_positions)
    return accelerations, energy
