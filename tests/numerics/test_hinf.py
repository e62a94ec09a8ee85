"""Certified H-infinity synthesis (symsusp.hinf) against independent references."""

import math

import control
import numpy as np
import pytest

import symsusp
from symsusp import SymsuspError, hinf
from symsusp.design import weights

TOL = 1e-3  # default relative gamma tolerance of synthesize


# ------------------------------------------------------------------ helpers

def scalar_plant(a, b1, b2, c1, c2):
    """x' = a x + b1 w1 + b2 u, z = [c1 x; u], y = c2 x + w2 (DGKF normalized form)."""
    return control.ss([[a]], [[b1, 0.0, b2]], [[c1], [0.0], [c2]],
                      [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]],
                      inputs=["w1", "w2", "u"], outputs=["z1", "z2", "y"], states=["x"])


def dgkf_gamma(a, b1, b2, c1, c2):
    """Optimal gamma of scalar_plant from the closed-form scalar DGKF Riccati solutions.

    gamma is feasible iff the stabilizing X, Y >= 0 exist and X Y < gamma^2
    (Doyle-Glover-Khargonekar-Francis 1989); for n = 1 both Riccati equations are
    scalar quadratics with the stabilizing roots X = c1^2/(r - a), Y = b1^2/(s - a).
    """
    def feasible(g):
        r2 = a * a - (b1**2 / g**2 - b2**2) * c1**2
        s2 = a * a - (c1**2 / g**2 - c2**2) * b1**2
        if r2 <= 0 or s2 <= 0:
            return False
        r, s = math.sqrt(r2), math.sqrt(s2)
        if r <= a or s <= a:
            return False
        return (c1**2 / (r - a)) * (b1**2 / (s - a)) < g * g

    lo, hi = 1e-8, 1e8
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


def lft_response(P, K, w, nmeas, ncon):
    """N(jw) = P11 + P12 K (I - P22 K)^-1 P21 from P(jw) and K(jw) (no StateSpace.lft)."""
    Pj = np.atleast_2d(P(1j * w))
    Kj = np.atleast_2d(K(1j * w))
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    P11, P12, P21, P22 = Pj[:nz, :nw], Pj[:nz, nw:], Pj[nz:, :nw], Pj[nz:, nw:]
    return P11 + P12 @ Kj @ np.linalg.solve(np.eye(nmeas) - P22 @ Kj, P21)


def grid_norm(P, K, nmeas, ncon, freqs):
    return max(np.linalg.svd(lft_response(P, K, w, nmeas, ncon), compute_uv=False)[0]
               for w in freqs)


def parrott_lower_bound(P, nmeas, ncon, freqs):
    """max_w max(|U_perp^H P11|, |P11 V_perp|): no controller, stabilizing or not, does better."""
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    best = 0.0
    for w in freqs:
        Pj = np.atleast_2d(P(1j * w))
        P11, P12, P21 = Pj[:nz, :nw], Pj[:nz, nw:], Pj[nz:, :nw]
        U = np.linalg.svd(P12)[0][:, ncon:]
        V = np.linalg.svd(P21)[2][nmeas:].conj().T
        for M in (U.conj().T @ P11, P11 @ V):
            if M.size:
                best = max(best, np.linalg.svd(M, compute_uv=False)[0])
    return best


def random_plant(seed, n=4, nw=2, nz=2, nu=1, ny=1, d22=False):
    """A random plant meeting the assumptions (generic full-rank D12, D21); some modes unstable."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) - 0.5) * np.eye(n)  # rightmost pole at +0.5
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    D[:nz, :nw] = 0.1 * rng.standard_normal((nz, nw))
    D[:nz, nw:] = rng.standard_normal((nz, nu))
    D[nz:, :nw] = rng.standard_normal((ny, nw))
    if d22:
        D[nz:, nw:] = 0.3 * rng.standard_normal((ny, nu))
    return _plant(A, B, C, D, nw, nu, nz, ny)


FREQS = np.concatenate([[0.0], np.logspace(-3, 3, 600)])


# ------------------------------------------------------------- assumptions

def _plant(A, B, C, D, nw, nu, nz, ny):
    inputs = [f"w{i}" for i in range(nw)] + [f"u{i}" for i in range(nu)]
    return control.ss(A, B, C, D, inputs=inputs,
                      outputs=[f"z{i}" for i in range(nz)] + [f"y{i}" for i in range(ny)],
                      states=[f"s{i}" for i in range(np.shape(A)[0])])


def test_discrete_plants_are_checked_in_discrete_time():
    # the ZOH-sampled scalar plant meets the discrete assumptions (modes with |z| >= 1
    # stabilizable, no zeros on the unit circle); a mode at z = 1 that u cannot reach
    # (an integrator on a disturbance) is named in z
    P = scalar_plant(-1, 1, 1, 1, 1).sample(0.1)
    assert hinf.check_assumptions(P, 1, 1).D12.tolist() == [[0.0], [1.0]]
    Pi = control.ss([[1.0, 0.0], [0.0, 0.5]], [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
                    [[1.0, 1.0], [0.0, 0.0], [1.0, 1.0]], [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]],
                    0.1)
    with pytest.raises(SymsuspError, match=r"not stabilizable: the mode at z = 1\+0j"):
        hinf.check_assumptions(Pi, 1, 1)


@pytest.mark.parametrize("nmeas, ncon, match", [(0, 1, "nmeas = 0"), (3, 1, "nmeas = 3"),
                                                (1, 3, "ncon = 3"), (1.0, 1, "integer")])
def test_rejects_wrong_sizes(nmeas, ncon, match):
    with pytest.raises(SymsuspError, match=match):
        hinf.check_assumptions(scalar_plant(-1, 1, 1, 1, 1), nmeas, ncon)


def test_not_stabilizable_names_the_state():
    # s0 is unstable and untouched by u; s1 is stable and actuated
    P = _plant([[1.0, 0], [0, -1.0]], [[1.0, 0, 0], [0, 0, 1.0]], [[1.0, 1], [0, 0], [1, 1]],
               [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], 2, 1, 2, 1)
    with pytest.raises(SymsuspError, match=r"not stabilizable.*\['s0'\].*low-pass"):
        hinf.check_assumptions(P, 1, 1)


def test_not_detectable_names_the_state():
    P = _plant([[1.0, 0], [0, -1.0]], [[1.0, 0, 1.0], [1.0, 0, 1.0]], [[1.0, 1], [0, 0], [0, 1]],
               [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], 2, 1, 2, 1)
    with pytest.raises(SymsuspError, match=r"not detectable.*\['s0'\]"):
        hinf.check_assumptions(P, 1, 1)


def test_rank_deficient_d12_names_the_control():
    # u1 has no effort weight: only u0 reaches z directly
    P = _plant([[-1.0]], [[1.0, 0, 0, 1.0, 1.0]], [[1.0], [0], [0], [1.0], [1.0]],
               [[0, 0, 0, 0, 0], [0, 0, 0, 1.0, 0], [0, 0, 0, 0, 0],
                [0, 1.0, 0, 0, 0], [0, 0, 1.0, 0, 0]], 3, 2, 3, 2)
    with pytest.raises(SymsuspError, match=r"D12.*rank 1 < 2.*\['u1'\].*effort weight"):
        hinf.check_assumptions(P, 2, 2)


def test_rank_deficient_d21_names_the_measurement():
    # y1 has no noise
    P = _plant([[-1.0]], [[1.0, 0, 1.0, 1.0]], [[1.0], [0], [0], [1.0], [1.0]],
               [[0, 0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0],
                [0, 1.0, 0, 0], [0, 0, 0, 0]], 2, 2, 3, 2)
    with pytest.raises(SymsuspError, match=r"D21.*rank 1 < 2.*\['y1'\].*noise on every"):
        hinf.check_assumptions(P, 2, 2)


def test_p12_zero_on_imaginary_axis():
    # an integrator that no performance output penalizes: P12 has a zero at s = 0
    P = _plant([[0.0]], [[1.0, 0, 1.0]], [[0.0], [0.0], [1.0]],
               [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], 2, 1, 2, 1)
    with pytest.raises(SymsuspError, match=r"P12 .*invariant zero.*s = 0\+0j"):
        hinf.check_assumptions(P, 1, 1)


def test_p21_zero_on_imaginary_axis():
    # an integrator that no disturbance excites: P21 has a zero at s = 0
    P = _plant([[0.0]], [[0.0, 0, 1.0]], [[1.0], [0.0], [1.0]],
               [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], 2, 1, 2, 1)
    with pytest.raises(SymsuspError, match=r"P21 .*invariant zero.*s = 0\+0j.*low-pass"):
        hinf.check_assumptions(P, 1, 1)


def test_road_as_white_velocity_is_rejected():
    # road height = integral of white noise (pole at s = 0 in the disturbance filter)
    P = _plant([[-1.0, 1.0], [0.0, 0.0]], [[0, 0, 1.0], [1.0, 0, 0]],
               [[1.0, 0], [0, 0], [1.0, 0]], [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], 2, 1, 2, 1)
    with pytest.raises(SymsuspError, match=r"not stabilizable.*\['s1'\].*pole at s = 0"):
        hinf.check_assumptions(P, 1, 1)


def test_valid_plant_passes_and_returns_blocks():
    b = hinf.check_assumptions(random_plant(0), 1, 1)
    assert b.u == ("u0",) and b.y == ("y0",) and b.D12.shape == (2, 1)


# ------------------------------------------------------------ known optima

@pytest.mark.parametrize("coeffs", [(1, 1, 1, 1, 1), (-1, 1, 1, 1, 1), (2, 0.5, 1, 3, 1),
                                    (-0.3, 2, 0.7, 1, 0.4)])
def test_scalar_dgkf_optimum_is_bracketed(coeffs):
    g_opt = dgkf_gamma(*coeffs)
    if coeffs[:3] == (1, 1, 1):
        assert g_opt == pytest.approx(1 + math.sqrt(3), rel=1e-10)  # hand-solved case
    r = hinf.synthesize(scalar_plant(*coeffs), 1, 1)
    # the certified gamma is an achieved norm, so >= g_opt up to the norm accuracy (1e-9)
    assert g_opt * (1 - 1e-9) <= r.gamma <= g_opt * (1 + TOL) * (1 + 1e-6)
    assert r.gamma_lower <= g_opt * (1 + 1e-9)
    assert r.gamma <= r.gamma_lower * (1 + TOL) * (1 + 1e-6)


def test_unaffectable_d11_channel_sets_the_optimum():
    # add z3 = 5 w3, which no controller can change: gamma_opt = max(5, 1 + sqrt(3)) = 5
    base = scalar_plant(1, 1, 1, 1, 1)
    extra = control.ss([], [], [], [[5.0]], dt=0)
    P = control.append(base, extra)  # inputs w1 w2 u w3, outputs z1 z2 y z3
    P = P[[0, 1, 3, 2], [0, 1, 3, 2]]  # reorder: w = (w1, w2, w3), u; z = (z1, z2, z3), y
    r = hinf.synthesize(P, 1, 1)
    assert 5.0 * (1 - 1e-9) <= r.gamma <= 5.0 * (1 + TOL) * (1 + 1e-6)
    assert parrott_lower_bound(P, 1, 1, FREQS) == pytest.approx(5.0, rel=1e-9)


def test_first_order_plant_against_static_brute_force_and_parrott():
    # x' = x + w + u, z = [x + 0.5 w; 0.8 u], y = x + 0.3 w (one w, non-normalized D's)
    P = control.ss([[1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
                   [[0.5, 0], [0, 0.8], [0.3, 0]])
    r = hinf.synthesize(P, 1, 1)
    best_static = math.inf
    for k in np.linspace(-10.0, -1.05, 800):  # u = k y stabilizes iff 1 + k < 0
        cl = P.lft(control.ss([], [], [], [[k]]), 1, 1)
        best_static = min(best_static, float(control.linfnorm(cl)[0]))
    # dynamic K can only do better than the best static gain; no K beats Parrott
    assert r.gamma <= best_static * (1 + TOL) * (1 + 1e-6)
    assert parrott_lower_bound(P, 1, 1, FREQS) <= r.gamma


# ------------------------------------------------------------ certification

@pytest.mark.parametrize("seed", range(4))
def test_random_plants_gamma_never_below_achieved_norm(seed):
    P = random_plant(seed, n=4, nw=2, nz=2, nu=1, ny=1, d22=seed % 2 == 1)
    r = hinf.synthesize(P, 1, 1)
    # independent closed loop: eigenvalues of the lft built here, and N(jw) on a grid
    assert np.all(np.linalg.eigvals(P.lft(r.K, 1, 1).A).real < 0)
    peak = r.diagnostics.peak_frequency
    freqs = np.concatenate([FREQS, [peak] if math.isfinite(peak) else []])
    # the grid's singular values are a second floating-point evaluation of the same loop
    # (built here by P.lft): with a controller whose A reaches ~3e6 (seed 3) the two agree
    # to rounding, measured 1.3e-9 apart with one OpenBLAS kernel, within NORM_ROUNDOFF
    assert grid_norm(P, r.K, 1, 1, freqs) <= r.gamma * (1 + hinf.NORM_ROUNDOFF)
    assert r.closed_loop_norm <= r.gamma
    # linfnorm (AB13DD) and our Hamiltonian bisection agree (both ~1e-9 accurate)
    assert r.diagnostics.norm_hamiltonian[1] == pytest.approx(r.closed_loop_norm, rel=1e-7)
    assert parrott_lower_bound(P, 1, 1, FREQS) <= r.gamma
    d = r.diagnostics
    low_end = max(g for g, status in d.history if status != "certified" and g < d.gamma_bisection)
    # the certified gamma is the measured norm: up to NORM_ROUNDOFF above the gamma the
    # controller was built for (SB10AD's or our DGKF central controller, both ~1e-9 off)
    assert r.gamma_lower <= low_end < r.gamma
    assert r.gamma <= d.gamma_bisection * (1 + hinf.NORM_ROUNDOFF) <= low_end * (1 + TOL) * (1 + 1e-8)


@pytest.mark.slow  # control.hinfsyn takes 10-30 s on these plants
@pytest.mark.parametrize("seed", [11, 17])
def test_not_worse_than_control_hinfsyn(seed):
    # seeds where hinfsyn's own loop is stable (for 10 and 18 it is not, and there is nothing
    # to compare against): the precondition is asserted, so the comparison always runs
    P = random_plant(seed, n=3, nw=2, nz=2, nu=1, ny=1)  # full-rank D12: hinfsyn is safe
    K0, _, _, _ = control.hinfsyn(P, 1, 1)
    cl0 = P.lft(K0, 1, 1)
    assert np.all(np.linalg.eigvals(cl0.A).real < 0), "hinfsyn's loop is unstable for this seed"
    achieved0 = float(control.linfnorm(cl0)[0])
    r = hinf.synthesize(P, 1, 1)
    assert r.gamma <= achieved0 * (1 + TOL) * (1 + 1e-6)


def test_result_names_and_fields():
    P = random_plant(3, n=3, nw=2, nz=2, nu=2, ny=2)
    r = hinf.synthesize(P, 2, 2)
    assert r.K.input_labels == ["y0", "y1"] and r.K.output_labels == ["u0", "u1"]
    assert r.closed_loop.input_labels == ["w0", "w1"]
    assert r.closed_loop.output_labels == ["z0", "z1"]
    assert r.iterations == len(r.diagnostics.history)
    assert len(r.diagnostics.rcond) == 4 and r.time > 0
    with pytest.raises(AttributeError):
        r.gamma = 0.0  # frozen


def test_backoff_gives_certified_suboptimal_controller():
    P = scalar_plant(1, 1, 1, 1, 1)
    r = hinf.synthesize(P, 1, 1, backoff=1.1)
    d = r.diagnostics
    assert d.gamma_synthesis == pytest.approx(1.1 * d.gamma_bisection, rel=1e-12)
    assert r.closed_loop_norm <= r.gamma <= 1.1 * d.gamma_bisection
    assert r.gamma >= (1 + math.sqrt(3)) * (1 - 1e-9)


@pytest.mark.parametrize("kwargs, match", [({"gamma_tol": 0.0}, "gamma_tol"),
                                           ({"backoff": 0.9}, "backoff"),
                                           ({"gamma_max": -1.0}, "gamma_max")])
def test_bad_options(kwargs, match):
    with pytest.raises(SymsuspError, match=match):
        hinf.synthesize(scalar_plant(1, 1, 1, 1, 1), 1, 1, **kwargs)


def test_gamma_max_too_small_is_reported():
    with pytest.raises(SymsuspError, match="gamma_max"):
        hinf.synthesize(scalar_plant(1, 1, 1, 1, 1), 1, 1, gamma_start=0.1, gamma_max=1.0)


@pytest.mark.parametrize("seed", range(3))
def test_hamiltonian_norm_matches_linfnorm(seed):
    rng = np.random.default_rng(100 + seed)
    state = np.random.get_state()  # control.rss draws from numpy's global generator
    np.random.seed(100 + seed)
    try:
        sys = control.rss(6, 2, 3, strictly_proper=False)
    finally:
        np.random.set_state(state)
    sys = control.ss(sys.A - 0.05 * np.eye(6), sys.B, sys.C, rng.standard_normal((2, 3)) * 0.1)
    lo, hi, _ = hinf.hinf_norm(sys)
    ref = float(control.linfnorm(sys)[0])
    # hi <= (1 + 2 rtol)(1 + 10 rtol) lo, rtol 1e-9: where the bisection stagnates the level
    # (1 + 10 rtol) above the crossings is clear of crossings on these well-damped systems
    assert lo <= hi <= lo * (1 + 2e-9) * (1 + 1e-8) * (1 + 1e-15)
    assert lo == pytest.approx(ref, rel=1e-7)  # both algorithms target ~1e-9


def test_single_threaded_blas_sets_and_restores_thread_counts():
    from threadpoolctl import threadpool_info

    from symsusp import blas

    def counts():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    before = counts()
    assert before  # numpy's, scipy's and slycot's OpenBLAS are loaded
    with blas.single_threaded():
        assert all(n == 1 for n in counts())
        with blas.single_threaded():  # nested use (synthesize -> certify) is fine
            pass
        assert all(n == 1 for n in counts())
    assert counts() == before
    with pytest.raises(RuntimeError), blas.single_threaded():
        raise RuntimeError("restored on error too")
    assert counts() == before


# --------------------------------------------------------- post-processing

# seeds chosen so that every outcome occurs (and is asserted, so none can silently vanish):
# (seed, one-state reduction keeps the loop stable, unstable poles of the full controller)
REDUCTION_CASES = [(5, True, 0), (7, False, 0), (1, True, 2)]


@pytest.mark.parametrize("seed, reduced_stable, unstable", REDUCTION_CASES)
def test_reduce_keeps_loop_stable_and_recertifies(seed, reduced_stable, unstable):
    P = random_plant(seed, n=5, nw=2, nz=2, nu=1, ny=1)
    r = hinf.synthesize(P, 1, 1, backoff=1.2)
    full = hinf.reduce(r, P, r.K.nstates)
    assert full.gamma == pytest.approx(r.gamma, rel=1e-9)
    assert r.diagnostics.controller_unstable_poles == unstable
    red = hinf.reduce(r, P, r.K.nstates - 1, strict=False)
    assert red.K.nstates == r.K.nstates - 1
    assert red.K.input_labels == r.K.input_labels
    assert red.stable == reduced_stable
    if reduced_stable:
        assert np.all(np.linalg.eigvals(P.lft(red.K, 1, 1).A).real < 0)
        assert grid_norm(P, red.K, 1, 1, FREQS) <= red.gamma
    else:
        assert red.gamma == math.inf
        with pytest.raises(SymsuspError, match="does not stabilize"):
            hinf.reduce(r, P, r.K.nstates - 1)
    if unstable:  # balanced truncation keeps the unstable part: fewer states cannot hold it
        with pytest.raises(SymsuspError, match="unstable pole"):
            hinf.reduce(r, P, unstable - 1)


def test_reduce_too_far_is_flagged_or_raises():
    P = scalar_plant(1, 1, 1, 1, 1)  # open-loop unstable
    r = hinf.synthesize(P, 1, 1)
    K0 = control.ss([], [], [], [[0.0]], inputs=["y"], outputs=["u"], dt=0)
    bad = hinf.reduce(K0, P, 0, strict=False)  # K = 0 leaves the unstable pole
    assert not bad.stable and bad.gamma == math.inf
    with pytest.raises(SymsuspError, match="does not stabilize"):
        hinf.reduce(K0, P, 0)
    assert hinf.reduce(r, P, 1).stable


def test_discretize_stable_and_unstable_sampling():
    P = scalar_plant(1, 1, 1, 1, 1)
    r = hinf.synthesize(P, 1, 1)
    for method in ("tustin", "zoh"):
        d = hinf.discretize(r, 1e-3, method, P=P)
        assert d.stable and d.max_abs_pole < 1 and d.K.dt == 1e-3
        assert d.K.input_labels == ["y"] and d.K.output_labels == ["u"]
        # the discrete controller matches the continuous one well below Nyquist
        assert abs(d.K(np.exp(1j * 1e-3 * 1.0)) - r.K(1j * 1.0)) < 1e-3 * abs(r.K(1j * 1.0))
    slow = hinf.discretize(r, 20.0, "zoh", P=P, strict=False)
    assert not slow.stable and slow.max_abs_pole >= 1
    with pytest.raises(SymsuspError, match="sampled-data loop"):
        hinf.discretize(r, 20.0, "zoh", P=P)
    with pytest.raises(SymsuspError, match="dt"):
        hinf.discretize(r, 0.0)


# --------------------------------------------------------------- half car

def _half_car_plant():
    import symsusp

    G = symsusp.plant("full-active")
    road = weights.diag(*[
        control.ss([[-4 * np.pi]], [[4 * np.pi * 0.01]], [[1.0]], [[0.0]],
                   inputs=[f"r_{h}"], outputs=[h], states=[f"road_{h}"], name=f"road_{h}")
        for h in symsusp.model("passive").disturbances])
    W = weights.diag(weights.tyre(100.0), weights.iso2631_second(1.0, ["heave_acc", "pitch_acc"]),
                     weights.travel(20.0), weights.effort(1e-4))
    ysum = [control.summing_junction([y, f"noise_{y}"], f"{y}_m", name=f"sum_{y}")
            for y in symsusp.model("slow-active").measured]
    measured = symsusp.model("slow-active").measured
    w_in = [f"r_{h}" for h in symsusp.model("passive").disturbances] + [f"n_{y}" for y in measured]
    outs = W.output_labels + [f"{y}_m" for y in symsusp.model("slow-active").measured]
    P = control.interconnect([G, road, W, weights.noise(), *ysum],
                             inplist=w_in + list(symsusp.model("slow-active").controls), outlist=outs,
                             inputs=w_in + list(symsusp.model("slow-active").controls), outputs=outs,
                             check_unused=False)
    return control.ss(P.A, P.B, P.C, P.D, inputs=P.input_labels, outputs=P.output_labels)


def test_weighted_half_car_design_is_certified():
    P = _half_car_plant()
    nmeas, ncon = len(symsusp.model("slow-active").measured), len(symsusp.model("slow-active").controls)
    r = hinf.synthesize(P, nmeas, ncon)
    assert P.nstates == 22
    assert r.K.output_labels == ["u_f", "u_r"]
    assert np.all(np.linalg.eigvals(P.lft(r.K, ncon, nmeas).A).real < 0)
    freqs = np.concatenate([np.logspace(-1, 4, 300), [r.diagnostics.peak_frequency]])
    assert grid_norm(P, r.K, nmeas, ncon, freqs) <= r.gamma
    # SB10AD returns (stabilizing) controllers that miss gamma near the optimum, so the
    # bisection's low end can be a rejected gamma rather than a reported-infeasible one
    d = r.diagnostics
    low_end = max(g for g, status in d.history if status != "certified" and g < d.gamma_bisection)
    assert d.gamma_bisection <= low_end * (1 + TOL) * (1 + 1e-12)
    assert r.gamma_lower <= low_end and r.gamma <= d.gamma_bisection


def test_reduce_unstable_controller_keeps_unstable_part():
    # K with poles +1 (kept), -2 and -50 (the weakly coupled -50 mode is truncated)
    K = control.ss(np.diag([1.0, -2.0, -50.0]), [[1.0], [1.0], [0.01]], [[1.0, 1.0, 0.01]],
                   [[0.0]], inputs=["y"], outputs=["u"])
    red = hinf.reduce(K, scalar_plant(1, 1, 1, 1, 1), 2, strict=False)
    poles = np.sort(np.linalg.eigvals(red.K.A).real)
    np.testing.assert_allclose(poles[-1], 1.0, rtol=1e-10)  # unstable pole untouched
    assert poles[0] < 0 and red.K.nstates == 2
    with pytest.raises(SymsuspError, match="order must be >= 1"):
        hinf.reduce(K, scalar_plant(1, 1, 1, 1, 1), 0)


# ------------------------------------------- default designs: reduce and discretize

#: Simulation sample time of the thesis [s].
SIM_DT = 0.0025


@pytest.fixture(scope="module", params=["slow-active", "full-active"])
def default_design(request):
    """(model, P, result): the stored default design, or thesis_like weights without it."""
    import warnings

    from symsusp.design import genplant
    from symsusp.study import designs as design
    model = request.param
    try:
        spec = design.load_designs()[model]["spec"]
    except (SymsuspError, KeyError):  # designs.json missing, or no entry for model yet
        spec = genplant.WeightSpec.thesis_like(model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # interconnect: the plant's h_f, h_r come from the road
        P = genplant.generalized_plant(model, spec)
    return model, P, hinf.synthesize(P, *genplant.sizes(model))


def _physical_loop_radius(model, Kd, dt):
    """Spectral radius of the ZOH-sampled plant u -> y in positive feedback with Kd."""
    import symsusp

    m = symsusp.matrices(model)
    G = control.ss(m["A"], m["B2"], m["C2"], m["D22"])
    Gd = control.sample_system(G, dt, method="zoh")
    loop = control.feedback(Gd, control.ss(Kd.A, Kd.B, Kd.C, Kd.D, dt), sign=1)
    return float(np.max(np.abs(np.linalg.eigvals(loop.A))))


def test_default_design_reduction_recertifies(default_design):
    model, P, r = default_design
    nk = r.K.nstates
    # measured on the default designs: nk - 6 raises gamma by <= 0.01 %, nk - 8 by up to
    # 1.2 % (full-active) and the smallest orders 2x (benchmarks/bench_hinf.py --reduction)
    order = nk - 6
    red = hinf.reduce(r, P, order)
    assert red.stable and red.K.nstates == order
    assert red.K.input_labels == r.K.input_labels and red.K.output_labels == r.K.output_labels
    # re-certified: the reported gamma bounds the norm measured here independently
    achieved = float(control.linfnorm(P.lft(red.K, 2, 7))[0])
    assert achieved <= red.gamma * (1 + 1e-9)
    assert np.all(np.linalg.eigvals(P.lft(red.K, 2, 7).A).real < 0)
    # no controller beats a gamma SB10AD reported infeasible; 2 % >> the measured 0.01 %
    assert r.gamma_lower <= red.gamma <= 1.02 * r.gamma
    # balanced truncation error bound ||K - Kr||_inf <= 2 sum(discarded Hankel sv)
    hsv = np.sort(control.hankel_singular_values(r.K))[::-1]
    diff = control.ss(r.K.A, r.K.B, r.K.C, r.K.D) - control.ss(red.K.A, red.K.B, red.K.C,
                                                               red.K.D)
    assert float(control.linfnorm(diff)[0]) <= 2 * hsv[order:].sum() * (1 + 1e-6)


def test_default_design_discretized_loop_is_stable(default_design):
    model, P, r = default_design
    for K in (r, hinf.reduce(r, P, r.K.nstates - 6)):
        for method in ("tustin", "zoh"):
            d = hinf.discretize(K, SIM_DT, method, P=P)
            assert d.stable and d.K.dt == SIM_DT
            # independent check on the physical loop (P.lft adds only the stable, sampled
            # road/weight poles, so its radius is the larger one)
            rho = _physical_loop_radius(model, d.K, SIM_DT)
            assert rho < 1.0 and rho <= d.max_abs_pole + 1e-12


def test_near_optimal_controllers_missing_gamma_by_solver_error_are_kept():
    # Measured on the default full-active design: just above gamma_opt, SB10AD's
    # controllers achieve gamma itself, and the measured norm exceeds gamma by 1.3e-9..1.7e-9
    # (solver error).  Rejecting them used to stop the bracket at [0.0798669, 0.0798677]
    # (1e-5 wide at gamma_tol = 1e-6); kept, the reported bracket meets the tolerance.
    from symsusp.design import genplant
    from symsusp.study import designs as design
    P = genplant.generalized_plant("full-active", design.load_designs()["full-active"]["spec"])
    nmeas, ncon = genplant.sizes("full-active")
    tol = 1e-6
    r = hinf.synthesize(P, nmeas, ncon, gamma_tol=tol)
    assert r.gamma_lower > 0
    # 2 x tol: the certified gamma is the measured norm, up to NORM_ROUNDOFF above the
    # bisection's gamma, which is within tol of the last infeasible one
    assert r.gamma <= r.gamma_lower * (1 + 2 * tol)
    # never below the norm recomputed here, independently of synthesize
    assert float(control.linfnorm(P.lft(r.K, ncon, nmeas))[0]) <= r.gamma
    assert hinf.NORM_ROUNDOFF <= 1e-8  # slack stays at solver-error level, not a tolerance


def test_bracket_is_closed_by_controllers_that_miss_their_gamma(monkeypatch):
    # With no slack for solver error, the controllers just above gamma_opt all miss their
    # gamma (by 1e-9 .. 5e-7, by OpenBLAS kernel), so the bisection stops short; their
    # stable loops still certify their measured norms, and the bracket must close on them
    from symsusp.design import genplant
    from symsusp.hinf import synthesis
    from symsusp.study import designs as design
    monkeypatch.setattr(synthesis, "NORM_ROUNDOFF", 0.0)
    P = genplant.generalized_plant("full-active", design.load_designs()["full-active"]["spec"])
    nmeas, ncon = genplant.sizes("full-active")
    tol = 1e-6
    r = hinf.synthesize(P, nmeas, ncon, gamma_tol=tol)
    assert 0 < r.gamma_lower and r.gamma <= r.gamma_lower * (1 + tol)
    assert any("the bracket was closed" in n for n in r.diagnostics.notes)
    assert float(control.linfnorm(P.lft(r.K, ncon, nmeas))[0]) <= r.gamma * (1 + 1e-9)
