"""The derived models against an independent Newton-Euler model, sympy vs CasADi, physics."""

from __future__ import annotations

import casadi
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import symsusp
from derivations import models
from symsusp import names
from symsusp.model.params import VehicleParams
from tests.derivations import newton_euler


def _relative_close(a, b, rtol=1e-10):
    # Both sides are closed-form expressions evaluated in double precision; their entries
    # span ~1e-3..1e4, so a difference beyond 1e-10 of the block's largest entry means a
    # different formula, not round-off (which is ~1e-15 relative).
    scale = max(np.max(np.abs(a), initial=0.0), np.max(np.abs(b), initial=0.0), 1.0)
    return np.max(np.abs(a - b), initial=0.0) <= rtol * scale


def _params_strategy():
    d = VehicleParams().as_dict()

    def around(name, lo=0.5, hi=2.0):
        return st.floats(d[name] * lo, d[name] * hi, allow_nan=False, allow_infinity=False)

    fields = {k: around(k) for k in names.PARAMETERS if k not in ("l_f", "l_r", "g")}
    fields["l_f"] = st.floats(0.3, 2.5)
    fields["l_r"] = st.floats(0.3, 2.5)
    fields["c_bf"] = st.floats(0.0, 8000.0)
    fields["c_br"] = st.floats(0.0, 8000.0)
    fields["g"] = st.floats(0.0, 20.0)
    # the uncertainty ranges are irrelevant here (and would bound c_b from below)
    return st.fixed_dictionaries(fields).map(lambda kw: VehicleParams(**kw, uncertainty={}))


@pytest.mark.parametrize("model", names.MODELS)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params=_params_strategy())
def test_linear_model_equals_independent_newton_euler(model, params):
    derived = symsusp.matrices(model, params)
    reference = newton_euler.matrices(model, params)
    for block in names.MATRIX_BLOCKS:
        assert derived[block].shape == reference[block].shape, block
        assert _relative_close(derived[block], reference[block]), (
            f"{model} {block} differs from Newton-Euler:\n{derived[block] - reference[block]}")


@pytest.mark.parametrize("model", names.MODELS)
def test_casadi_jacobians_equal_sympy_jacobians(model):
    sym = models.build(model)
    jac = models.jacobians(sym)
    rng = np.random.default_rng(7)
    base = VehicleParams().as_dict()
    for _ in range(3):
        values = {k: v * rng.uniform(0.7, 1.3) for k, v in base.items()}
        params = VehicleParams(**values)
        numeric = symsusp.matrices(model, params)
        subs = dict(zip(sym.p, params.vector()))
        for block, expr in jac.items():
            rows, cols = expr.shape
            for i in range(rows):
                for j in range(cols):
                    value = float(expr[i, j].subs(subs))
                    assert numeric[block][i, j] == pytest.approx(value, rel=1e-12, abs=1e-9), (
                        f"{model} {block}[{i},{j}]")


@pytest.mark.parametrize("model", names.MODELS)
def test_generated_matrices_equal_casadi_at_defaults(model):
    from symsusp.model.plants import default_matrices

    stored = default_matrices(model)
    computed = symsusp.matrices(model)
    for block in stored:
        np.testing.assert_array_equal(stored[block], computed[block])


@pytest.mark.parametrize("model", names.MODELS)
def test_static_equilibrium_is_the_origin_and_gravity_drops_out(model):
    sym = models.build(model)
    # symbolic: f(0) = 0 for every parameter set
    assert models.equilibrium_residual(sym) == sp.zeros(*sym.f.shape)
    # symbolic: no Jacobian depends on g ...
    g = models.gravity_symbol()
    assert all(g not in block.free_symbols for block in models.jacobians(sym).values())
    # ... while the nonlinear dynamics do (gravity and preloads are in the model)
    assert g in sym.f.free_symbols
    # numeric: a root finder started away from the origin finds the origin
    f = symsusp.casadi_function(model, "dynamics")
    p = VehicleParams().vector()
    nx, nw, nu, ne = (len(s) for s in (sym.x, sym.w, sym.u, sym.e))
    xs = casadi.SX.sym("x", nx)
    residual = casadi.Function("r", [xs], [f(xs, np.zeros(nw), np.zeros(nu), np.zeros(ne), p)])
    solver = casadi.rootfinder("eq", "newton", residual, {"abstol": 1e-12})
    start = np.array([0.03, 0.01, -0.02, 0.02] + [0.0] * (nx - 4))
    x_eq = np.asarray(solver(start)).ravel()
    assert np.max(np.abs(x_eq)) < 1e-9
    # and numerically, g does not change the linear model
    a = symsusp.matrices(model, VehicleParams(g=0.0))
    b = symsusp.matrices(model, VehicleParams(g=9.81))
    for block in a:
        np.testing.assert_allclose(a[block], b[block], rtol=0, atol=1e-9)


def test_passive_modes_are_physical():
    from symsusp.model.plants import modes

    found = modes("passive")
    oscillatory = [m for m in found if m["oscillatory"]]
    print("passive modes:", [(round(m["frequency_hz"], 3), round(m["damping_ratio"], 3))
                             for m in oscillatory])
    assert len(oscillatory) == 4
    body = sorted(m["frequency_hz"] for m in oscillatory)[:2]
    wheel = sorted(m["frequency_hz"] for m in oscillatory)[2:]
    assert all(1.0 <= f <= 2.0 for f in body), body
    assert all(10.0 <= f <= 15.0 for f in wheel), wheel
    assert all(0.05 < m["damping_ratio"] < 0.7 for m in oscillatory)


@pytest.mark.parametrize("model", names.MODELS)
def test_open_loop_is_asymptotically_stable(model):
    A = symsusp.matrices(model)["A"]
    assert np.max(np.linalg.eigvals(A).real) < -0.1


@pytest.mark.parametrize("model", names.MODELS)
def test_static_road_offset_gives_zero_tyre_compression_and_travel(model):
    P = symsusp.plant(model)
    dc = P.dcgain()
    rows = [P.output_labels.index(n) for n in ("tyre_f", "tyre_r", "travel_f", "travel_r")]
    cols = [P.input_labels.index(n) for n in ("h_f", "h_r")]
    # a 1 m offset of both wheels: the whole car rises, nothing is compressed
    response = dc[np.ix_(rows, cols)] @ np.ones(2)
    np.testing.assert_allclose(response, 0.0, atol=1e-9)
    heave = dc[P.output_labels.index("heave_acc"), cols].sum()
    assert abs(heave) < 1e-9


def test_mechanical_energy_never_increases_in_free_response():
    """Nonlinear free response (exact kinematics, gravity, preloads) from a large offset."""
    sym = models.build("passive")
    energy = sp.lambdify(sym.x + sym.p, sym.energy.subs(
        {s: 0 for s in sym.w + sym.u + sym.e}), "numpy")
    f = symsusp.casadi_function("passive", "dynamics")
    p = VehicleParams().vector()
    x = casadi.MX.sym("x", 8)
    ode = {"x": x, "ode": f(x, np.zeros(2), np.zeros(0), np.zeros(4), p)}
    grid = np.linspace(0.0, 3.0, 601)
    sim = casadi.integrator("free", "cvodes", ode, 0.0, grid[1:],
                            {"abstol": 1e-12, "reltol": 1e-12})
    x0 = np.array([0.05, 0.08, -0.02, 0.03, 0.2, -0.3, 0.5, -0.4])
    xs = np.hstack([x0[:, None], np.asarray(sim(x0=x0)["xf"])])
    e = np.array([energy(*xs[:, k], *p) for k in range(xs.shape[1])])
    steps = np.diff(e)
    # energy changes by ~1e-9 J per step at the integrator tolerance; anything above 1e-6 J
    # of increase is physics, not round-off (initial energy is ~2e2 J above rest)
    assert np.max(steps) < 1e-6, np.max(steps)
    rest = energy(*np.zeros(8), *p)
    assert e[0] - rest > 10.0
    assert e[-1] - rest < 0.05 * (e[0] - rest)  # well damped: most energy gone in 3 s
