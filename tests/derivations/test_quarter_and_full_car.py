"""The quarter car and the 7-DOF full car against independent derivations.

* Newton's and Euler's equations written out here by hand (force and moment balances of the
  linearized car, no Lagrangian), compared with the generated linear plants at many seeded
  random parameter sets: every block of ``A, B, C, D``.
* Reductions a vehicle-dynamics engineer knows: the full car on a road whose left and right
  lanes are equal is the half car (heave, pitch, travel and tyre of one side); the half car
  with the pitch inertia ``J_y = M_b l_f l_r`` (dynamic index 1) decouples into two quarter
  cars, the front one being the quarter car's defaults.
"""

from __future__ import annotations

import numpy as np
import pytest

import symsusp

#: Twenty parameter sets per model: each a seeded draw of every parameter within 0.5..2x its
#: default (the lengths within 0.7..1.4x so that the geometry stays a car's).
SETS = 20
#: Both sides are closed-form expressions in double precision with entries spanning
#: ~1e-4..1e4; a formula difference is >= 1e-6 relative, round-off ~1e-15.
RTOL = 1e-10


def _random(model, rng):
    base = symsusp.model(model).default_params()
    values = {}
    for name, info in base.family.parameters.items():
        spread = (0.7, 1.4) if info.unit == "m" else (0.5, 2.0)
        values[name] = info.default * rng.uniform(*spread)
    return base.replace(**values, uncertainty={})


def _close(a, b):
    scale = max(np.max(np.abs(a), initial=0.0), np.max(np.abs(b), initial=0.0), 1.0)
    return np.max(np.abs(a - b), initial=0.0) <= RTOL * scale


def _assert_plant_equal(model, params, A, B, C, D):
    G = symsusp.model(model).plant(params)
    for name, mine in zip("ABCD", (A, B, C, D), strict=True):
        theirs = np.asarray(getattr(G, name))
        assert mine.shape == theirs.shape, name
        assert _close(mine, theirs), (name, np.max(np.abs(mine - theirs)))


# ----------------------------------------------------------------------------- quarter car
def quarter_car_newton(params, active: bool):
    """``(A, B, C, D)`` of the quarter car from Newton's law on each mass.

    States ``z_s, z_u, dz_s, dz_u[, F_a]``; inputs ``h[, u]``; outputs as declared
    (``tyre, heave_acc, travel[, cmd], y_body_acc, y_wheel_acc, y_travel[, act_force,
    act_speed]``).
    """
    p = params.values
    n = 5 if active else 4
    A = np.zeros((n, n))
    B = np.zeros((n, 2 if active else 1))
    A[0, 2] = A[1, 3] = 1.0
    # strut force on the body F = -k_s (z_s - z_u) - c_s (dz_s - dz_u) [+ F_a]; the wheel
    # gets -F and the tyre -k_t (z_u - h)
    strut = np.zeros(n)
    strut[[0, 1, 2, 3]] = [-p["k_s"], p["k_s"], -p["c_s"], p["c_s"]]
    if active:
        strut[4] = 1.0
        A[4, 4] = -p["omega_a"]
        B[4, 1] = p["omega_a"]
    A[2] = strut / p["m_s"]
    A[3] = -strut / p["m_u"]
    A[3, 1] -= p["k_t"] / p["m_u"]
    B[3, 0] = p["k_t"] / p["m_u"]
    rows_C, rows_D = [], []

    def out(c, d):
        rows_C.append(np.asarray(c, dtype=float))
        rows_D.append(np.asarray(d, dtype=float))

    e = np.eye(n)
    zero = [0.0] * B.shape[1]
    out(e[1], [-1.0] + zero[1:])  # tyre = z_u - h
    out(A[2], B[2])  # heave_acc
    out(e[0] - e[1], zero)  # travel
    if active:
        out(np.zeros(n), [0.0, 1.0])  # cmd = u
    out(A[2], B[2])  # y_body_acc
    out(A[3], B[3])  # y_wheel_acc
    out(e[0] - e[1], zero)  # y_travel
    if active:
        out(e[4], zero)  # act_force
        out(e[2] - e[3], zero)  # act_speed
    return A, B, np.array(rows_C), np.array(rows_D)


@pytest.mark.parametrize("model, active", [("quarter-car", False), ("quarter-car-active", True)])
def test_quarter_car_equals_newtons_law_at_random_parameters(model, active):
    rng = np.random.default_rng(11)
    for _ in range(SETS):
        params = _random(model, rng)
        _assert_plant_equal(model, params, *quarter_car_newton(params, active))


# ----------------------------------------------------------------------------- full car
CORNERS = ("fl", "fr", "rl", "rr")


def full_car_newton_euler(params, active: bool):
    """``(A, B)`` of the full car from the force and moment balances of the linearized car.

    Body point of corner ``c`` at ``z_b - x_c theta + y_c phi`` (``x`` ahead, ``y`` left of
    the centre of mass); strut force on the body ``F_c = -k (e_c) - c (de_c) [+ F_a,c]`` with
    the extension ``e_c = top_c - z_w,c``, plus the anti-roll bar of the axle
    ``-k_arb (e_l - e_r)`` on the left strut and ``+k_arb (e_l - e_r)`` on the right one.
    ``M z_b'' = sum F``, ``J_y theta'' = sum(-x F)``, ``J_x phi'' = sum(y F)``,
    ``m_w z_w'' = -F - k_w (z_w - h)``.
    """
    p = params.values
    n_q = 7
    n = 2 * n_q + (4 if active else 0)
    x = {"fl": p["l_f"], "fr": p["l_f"], "rl": -p["l_r"], "rr": -p["l_r"]}
    y = {"fl": p["b_f"] / 2, "fr": -p["b_f"] / 2, "rl": p["b_r"] / 2, "rr": -p["b_r"] / 2}
    # extension e_c and its rate as rows over the state [q; dq; F]
    ext, rate = {}, {}
    for i, c in enumerate(CORNERS):
        row = np.zeros(n)
        row[0], row[1], row[2], row[3 + i] = 1.0, -x[c], y[c], -1.0
        ext[c] = row
        rate[c] = np.zeros(n)
        rate[c][n_q:2 * n_q] = row[:n_q]
    force = {}
    for i, c in enumerate(CORNERS):
        f = -p[f"k_b_{c}"] * ext[c] - p[f"c_b_{c}"] * rate[c]
        if active:
            f = f.copy()
            f[2 * n_q + i] += 1.0
        force[c] = f
    for axle in ("f", "r"):
        diff = ext[axle + "l"] - ext[axle + "r"]
        force[axle + "l"] = force[axle + "l"] - p[f"k_arb_{axle}"] * diff
        force[axle + "r"] = force[axle + "r"] + p[f"k_arb_{axle}"] * diff
    A = np.zeros((n, n))
    B = np.zeros((n, 4 + (4 if active else 0)))
    A[:n_q, n_q:2 * n_q] = np.eye(n_q)
    A[n_q + 0] = sum(force[c] for c in CORNERS) / p["M_b"]
    A[n_q + 1] = sum(-x[c] * force[c] for c in CORNERS) / p["J_y"]
    A[n_q + 2] = sum(y[c] * force[c] for c in CORNERS) / p["J_x"]
    for i, c in enumerate(CORNERS):
        row = -force[c].copy()
        row[3 + i] -= p[f"k_w_{c}"]
        A[n_q + 3 + i] = row / p[f"m_w_{c}"]
        B[n_q + 3 + i, i] = p[f"k_w_{c}"] / p[f"m_w_{c}"]
        if active:
            A[2 * n_q + i, 2 * n_q + i] = -p[f"omega_fa_{c}"]
            B[2 * n_q + i, 4 + i] = p[f"omega_fa_{c}"]
    return A, B


@pytest.mark.parametrize("model, active", [("full-car", False), ("full-car-active", True)])
def test_full_car_equals_newton_euler_at_random_parameters(model, active):
    rng = np.random.default_rng(12)
    car = symsusp.model(model)
    for _ in range(SETS):
        params = _random(model, rng)
        A, B = full_car_newton_euler(params, active)
        G = car.plant(params)
        assert _close(A, np.asarray(G.A)), np.max(np.abs(A - G.A))
        assert _close(B, np.asarray(G.B)), np.max(np.abs(B - G.B))
        # the accelerations the car reports are the rows of [A B] of their coordinates
        for output, state in (("heave_acc", "dz_b"), ("pitch_acc", "dtheta"),
                              ("roll_acc", "dphi")):
            i, j = G.output_labels.index(output), car.states.index(state)
            assert _close(np.asarray(G.C[i]), A[j]) and _close(np.asarray(G.D[i]), B[j])


# ----------------------------------------------------------------------------- reductions
def _response(G, s):
    A, B, C, D = (np.asarray(getattr(G, m), float) for m in "ABCD")
    return D + C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B)


FREQS_HZ = (0.3, 1.3, 2.0, 9.0, 14.0, 40.0)


def test_full_car_on_equal_lanes_is_the_half_car():
    """The defaults make the half car one side of the full car: on a road whose lanes are
    equal nothing rolls, the anti-roll bars are idle, and each side is the half car."""
    full, half = symsusp.model("full-car").plant(), symsusp.model("passive").plant()
    pairs = [("heave_acc", "heave_acc"), ("pitch_acc", "pitch_acc"), ("travel_fl", "travel_f"),
             ("travel_rr", "travel_r"), ("tyre_fr", "tyre_f"), ("tyre_rl", "tyre_r")]
    for f in FREQS_HZ:
        s = 2j * np.pi * f
        Gf, Gh = _response(full, s), _response(half, s)
        col = {n: i for i, n in enumerate(full.input_labels)}
        for axle, track in (("f", "h_f"), ("r", "h_r")):
            both = [col[f"h_{axle}l"], col[f"h_{axle}r"]]
            for out_full, out_half in pairs:
                i, k = full.output_labels.index(out_full), half.output_labels.index(out_half)
                got = Gf[i, both].sum()
                want = Gh[k, half.input_labels.index(track)]
                assert abs(got - want) <= RTOL * max(abs(want), 1.0), (f, out_full, track)
            # and the roll stays at rest
            roll = full.output_labels.index("roll_acc")
            assert abs(Gf[roll, both].sum()) <= RTOL * max(abs(Gf[roll, both[0]]), 1.0)


def test_half_car_with_dynamic_index_one_is_two_quarter_cars():
    half = symsusp.model("passive")
    params = half.default_params()
    v = params.values
    params = params.replace(J_y=v["M_b"] * v["l_f"] * v["l_r"])
    quarter = symsusp.model("quarter-car")
    q_params = quarter.default_params().replace(
        m_s=v["M_b"] * v["l_r"] / (v["l_f"] + v["l_r"]), m_u=v["m_wf"], k_s=v["k_bf"],
        c_s=v["c_bf"], k_t=v["k_wf"])
    assert q_params.m_s == pytest.approx(quarter.default_params().m_s, rel=1e-3)  # the defaults
    Gh, Gq = half.plant(params), quarter.plant(q_params)
    for f in FREQS_HZ:
        s = 2j * np.pi * f
        rh, rq = _response(Gh, s), _response(Gq, s)
        for out_h, out_q in (("tyre_f", "tyre"), ("travel_f", "travel")):
            i, k = Gh.output_labels.index(out_h), Gq.output_labels.index(out_q)
            want = rq[k, 0]
            assert abs(rh[i, Gh.input_labels.index("h_f")] - want) <= RTOL * max(abs(want), 1.0)
            # the rear road does not reach the front corner
            assert abs(rh[i, Gh.input_labels.index("h_r")]) <= RTOL * max(abs(want), 1.0)
