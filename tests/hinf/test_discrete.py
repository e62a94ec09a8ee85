"""Discrete time: hinf_norm by the bilinear map against dense frequency sweeps, and
certified discrete synthesis (bilinear image, continuous synthesis, map back, certify in z)."""

import math

import control
import numpy as np
import pytest

from symsusp import SymsuspError, hinf
from symsusp.hinf.bilinear import to_continuous, to_discrete
from symsusp.sim import SAMPLE_TIME


def sweep_norm(sys, n=4001):
    """max over a dense grid of [0, pi/dt] of sigma_max(G(e^{j w dt})), evaluated here."""
    dt = 1.0 if sys.dt is True else sys.dt
    A, B, C, D = (np.asarray(getattr(sys, m), float) for m in "ABCD")
    w = np.linspace(0.0, math.pi / dt, n)
    zI = np.exp(1j * w * dt)[:, None, None] * np.eye(A.shape[0])
    G = D + C @ np.linalg.solve(zI - A, np.broadcast_to(B, (n,) + B.shape))
    s = np.linalg.svd(G, compute_uv=False)[:, 0]
    k = int(np.argmax(s))
    return float(s[k]), float(w[k])


def random_discrete(seed, n=4, m=2, p=3, dt=0.01):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= 0.95 / np.max(np.abs(np.linalg.eigvals(A)))  # spectral radius 0.95
    return control.ss(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)),
                      0.1 * rng.standard_normal((p, m)), dt)


@pytest.mark.parametrize("seed", range(4))
def test_discrete_hinf_norm_against_dense_sweep_and_ab13dd(seed):
    sys = random_discrete(seed)
    lo, hi, w = hinf.hinf_norm(sys)
    grid, w_grid = sweep_norm(sys)
    # the grid can only under-estimate the peak; 2e-3: a 4001-point grid (spacing 8e-4 rad
    # in w dt) misses a peak of half-width >= 0.05 rad (|poles| <= 0.95) by ~3e-4 at most
    assert grid <= hi and lo <= grid * (1 + 2e-3)
    assert lo <= hi <= lo * (1 + 1e-8)
    assert float(control.linfnorm(sys)[0]) == pytest.approx(lo, rel=1e-7)  # AB13DD, dico='D'
    assert 0.0 <= w <= math.pi / sys.dt * (1 + 1e-12)


def test_discrete_norm_closed_form_and_unstable_refused():
    # 1/(z - a): peak 1/(1 - a) at z = 1 (a > 0), 1/(1 + a) at z = -1 (Nyquist) for a < 0
    for a, value, w in ((0.5, 2.0, 0.0), (-0.5, 2.0, math.pi / 0.1)):
        lo, hi, peak = hinf.hinf_norm(control.ss([[a]], [[1.0]], [[1.0]], [[0.0]], 0.1))
        assert lo == pytest.approx(value, rel=1e-9) and peak == pytest.approx(w, abs=1e-6)
    with pytest.raises(SymsuspError, match=r"\|z\| < 1"):
        hinf.hinf_norm(control.ss([[1.2]], [[1.0]], [[1.0]], [[0.0]], 0.1))


def test_bilinear_map_roundtrip_and_frequency_correspondence():
    sys = random_discrete(7, dt=0.0025)
    back = to_discrete(to_continuous(sys), 0.0025)
    for w in (1.0, 100.0, 1000.0):
        z = np.exp(1j * w * 0.0025)
        nu = 2 / 0.0025 * math.tan(w * 0.0025 / 2)
        assert np.allclose(to_continuous(sys)(1j * nu), sys(z), rtol=1e-9)
        assert np.allclose(back(z), sys(z), rtol=1e-9)


def scalar_discrete_plant(dt=0.1):
    P = control.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                   [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]],
                   inputs=["w1", "w2", "u"], outputs=["z1", "z2", "y"])
    return control.sample_system(P, dt, "zoh")


def test_discrete_synthesis_is_certified_in_discrete_time():
    Pd = scalar_discrete_plant()
    r = hinf.synthesize(Pd, 1, 1)
    assert r.K.dt == Pd.dt  # not a continuous design silently (control.hinfsyn's flaw)
    cl = Pd.lft(r.K, 1, 1)
    assert np.max(np.abs(np.linalg.eigvals(cl.A))) < 1
    grid, _ = sweep_norm(cl)
    assert grid <= r.gamma  # the certified gamma bounds the norm measured here
    assert r.gamma_lower <= r.gamma <= r.gamma_lower * (1 + 1e-3) * (1 + 1e-8)
    # no static controller does better than the optimum (brute force over u = k y)
    best = math.inf
    for k in np.linspace(-3.0, -0.2, 57):
        clk = Pd.lft(control.ss([], [], [], [[k]], Pd.dt), 1, 1)
        if np.max(np.abs(np.linalg.eigvals(clk.A))) < 1:
            best = min(best, float(control.linfnorm(clk)[0]))
    assert r.gamma_lower <= best


def test_direct_discrete_design_at_the_thesis_sample_time_beats_the_discretized_one():
    from symsusp.design import genplant
    from symsusp.study import designs as design

    P = genplant.generalized_plant("full-active", design.stored_spec("full-active"))
    nmeas, ncon = P.nmeas, P.ncon
    Pd = control.sample_system(P, SAMPLE_TIME, "zoh")
    rd = hinf.synthesize(Pd, nmeas, ncon)
    rc = hinf.synthesize(P, nmeas, ncon)
    Kt = hinf.discretize(rc, SAMPLE_TIME, "tustin").K
    cl = Pd.lft(Kt, ncon, nmeas)
    assert np.max(np.abs(np.linalg.eigvals(cl.A))) < 1
    discretized = float(control.linfnorm(cl)[0])
    # the direct design is optimal for the sampled plant: the discretized continuous
    # controller cannot beat its proven lower end
    assert rd.gamma_lower <= discretized * (1 + 1e-9)
    assert float(control.linfnorm(Pd.lft(rd.K, ncon, nmeas))[0]) <= rd.gamma


# ------------------------------------------------ poles near z = -1 and on it

def near_nyquist_plant(a, dt=1.0):
    """x+ = a x + w1 + u, z = [x; u], y = x + w2 (discrete, one state at z = a)."""
    return control.ss([[a]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                      [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], dt)


def sb10dd_optimum(P, nmeas, ncon, lo=1.0, hi=10.0, steps=40):
    """The smallest gamma at which SLICOT SB10DD returns a controller whose discrete loop
    is stable and measured (AB13DD) at most gamma: a reference found by SB10DD alone
    (bisection over its admissibility answers), independent of hinf.synthesize."""
    import slycot

    A, B, C, D = (np.asarray(getattr(P, m), float) for m in "ABCD")

    def admissible(g):
        try:
            out = slycot.sb10dd(A.shape[0], B.shape[1], C.shape[0], ncon, nmeas, g, A, B, C, D)
        except Exception:  # noqa: BLE001 - any SB10DD refusal counts as "not admissible"
            return False
        cl = P.lft(control.ss(*out[1:5], P.dt), ncon, nmeas)
        return (np.max(np.abs(np.linalg.eigvals(cl.A))) < 1
                and float(control.linfnorm(cl)[0]) <= g * (1 + 1e-9))

    assert admissible(hi) and not admissible(lo)
    for _ in range(steps):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if admissible(mid) else (mid, hi)
    return hi


@pytest.mark.parametrize("a", [0.9999, -0.9999, 0.999999, -0.999999, -1.0])
def test_poles_near_and_on_z_minus_one_reach_the_sb10dd_optimum(a):
    # Reproducer: a = -0.9999 gave gamma 2.0004 (lower 0) and a = -0.999999 4.3710 (lower
    # 0) with "confirmed infeasible by DGKF" at every gamma from 10 to 74.7; a = -1 was
    # refused ("bilinear map undefined").  Flipping the sign of every signal each step maps
    # a onto -a, so the optimum is that of a = +|a| (SB10DD: ~1.802 in all five).
    P = near_nyquist_plant(a)
    reference = sb10dd_optimum(P, 1, 1)
    r = hinf.synthesize(P, 1, 1)
    # within gamma_tol = 1e-3 of SB10DD's optimum (either side: both are bisections to
    # 1e-3 or finer of the same infimum), certified, with a proven lower end below it
    assert r.gamma == pytest.approx(reference, rel=1e-3)
    assert 0.0 < r.gamma_lower <= reference
    assert r.gamma <= r.gamma_lower * (1 + 1e-3) * (1 + 1e-8)
    # no infeasibility claim at or above a gamma SB10DD's own controller achieves
    claims = [g for g, status in r.diagnostics.history if status == "infeasible"]
    assert claims and max(claims) < reference
    # the certificate against a dense frequency grid (a lower bound on the true norm)
    cl = P.lft(r.K, 1, 1)
    assert np.max(np.abs(np.linalg.eigvals(cl.A))) < 1
    grid, _ = sweep_norm(cl, n=20001)
    assert grid <= r.gamma
    assert r.K.dt == P.dt


def test_flipped_plant_has_the_same_optimum_and_flipped_controller_works():
    from symsusp.hinf.bilinear import flip

    P = near_nyquist_plant(0.3, dt=0.01)
    r = hinf.synthesize(P, 1, 1)
    rf = hinf.synthesize(flip(P), 1, 1)
    # z -> -z maps the unit disc onto itself: same optimum, and flip(K) stabilizes flip(P)
    # with the same closed-loop norm
    assert rf.gamma == pytest.approx(r.gamma, rel=1e-3)
    cl = flip(P).lft(flip(r.K), 1, 1)
    assert np.max(np.abs(np.linalg.eigvals(cl.A))) < 1
    assert float(control.linfnorm(cl)[0]) == pytest.approx(r.closed_loop_norm, rel=1e-9)


def test_discrete_norm_beside_z_minus_one_is_measured_in_z():
    # G = 0.3 + 1/(z - a), a = -0.999999: 1/(z - a) maps the unit circle onto a circle
    # centred on the real axis, from 1/(1 - a) (z = 1) to -1/(1 + a) (z = -1); adding 0.3,
    # the point farthest from 0 is the left end: ||G|| = 1/(1 + a) - 0.3 at z = -1, exactly.
    # The old route through the bilinear image put this pole at s = -4e6.
    a = -0.999999
    sys = control.ss([[a]], [[1.0]], [[1.0]], [[0.3]], 1.0)
    lo, hi, w = hinf.hinf_norm(sys)
    exact = 1.0 / (1.0 + a) - 0.3
    assert lo <= exact * (1 + 1e-9) and hi >= exact * (1 - 1e-9)
    assert hi <= lo * (1 + BRACKET_NEAR_CIRCLE) and w == pytest.approx(math.pi)
    assert float(control.linfnorm(sys)[0]) == pytest.approx(lo, rel=1e-9)


def test_discrete_unstabilizable_mode_is_reported_in_z():
    # a mode at z = 1.5 that u cannot move: reported as z = 1.5, not as its bilinear image
    # (s = 4 at dt = 0.1)
    P = control.ss([[1.5, 0.0], [0.0, 0.5]], [[1.0, 0.0, 0.0], [1.0, 0.0, 1.0]],
                   [[1.0, 1.0], [0.0, 0.0], [1.0, 1.0]], [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]],
                   0.1)
    for call in (lambda: hinf.check_assumptions(P, 1, 1), lambda: hinf.synthesize(P, 1, 1)):
        with pytest.raises(SymsuspError, match=r"not stabilizable: the mode at z = 1\.5\+0j"):
            call()


#: hinf_norm's bracket beside a pole within 1e-4 of the unit circle: just above such a
#: peak the pencil keeps eigenvalues within 1e-6 of the circle where the singular value is
#: within 1e-6 of the level (the crossing test's tolerances), so the bisection stagnates
#: and the upper bound is the first level clear of them (hinf.norm._clear_level), measured
#: 1.002e-6 above the lower bound in all five cases here; 1e-5 leaves room for doubling
#: steps.
#: The lower bound is an evaluated gain and agrees with AB13DD to 1e-7.
BRACKET_NEAR_CIRCLE = 1e-5


@pytest.mark.parametrize("theta", [0.01, 1.0, 2.5, 3.13])
def test_discrete_norm_of_a_resonance_at_radius_0_9999(theta):
    # poles r e^{+-j theta}, r = 0.9999: the peak (~1/((1 - r) |e^{j theta} - r e^{-j
    # theta}|)) is at most 1e-4 rad wide; a local grid of 20001 points over +-2e-3 rad
    # around theta resolves it to ~1e-8 relative, AB13DD is an independent algorithm
    r = 0.9999
    p = r * np.exp(1j * theta)
    A = np.array([[2 * p.real, -abs(p) ** 2], [1.0, 0.0]])
    sys = control.ss(A, [[1.0], [0.0]], [[0.3, -0.2]], [[0.05]], 0.5)
    lo, hi, w = hinf.hinf_norm(sys)
    assert lo <= hi <= lo * (1 + BRACKET_NEAR_CIRCLE)
    t = np.linspace(max(theta - 2e-3, 0.0), min(theta + 2e-3, math.pi), 20001)
    Av, Bv, Cv, Dv = (np.asarray(getattr(sys, m), float) for m in "ABCD")
    G = Dv + Cv @ np.linalg.solve(np.exp(1j * t)[:, None, None] * np.eye(2) - Av,
                                  np.broadcast_to(Bv, (t.size, 2, 1)))
    local = float(np.max(np.abs(G)))
    assert local <= hi and lo <= local * (1 + 1e-6)
    assert float(control.linfnorm(sys)[0]) == pytest.approx(lo, rel=1e-7)
    assert w * 0.5 == pytest.approx(theta, abs=2e-4)


def random_generalized_plant(seed, extra_pole=None, n=4, dt=0.01):
    """A random discrete plant (w 2, u 1, z 2, y 1; spectral radius 1.05, so unstable),
    optionally with one more mode at ``extra_pole``, driven and seen like the others."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= 1.05 / np.max(np.abs(np.linalg.eigvals(A)))
    if extra_pole is not None:
        A = np.block([[A, np.zeros((n, 1))], [np.zeros((1, n)), np.array([[extra_pole]])]])
        n += 1
    D = np.zeros((3, 3))
    D[0, :2] = 0.1 * rng.standard_normal(2)
    D[1, 2] = D[2, 1] = 1.0
    D[2, 0] = 0.2
    return control.ss(A, rng.standard_normal((n, 3)), rng.standard_normal((3, n)), D, dt)


@pytest.mark.parametrize("extra_pole", [None, -0.99999, 0.99999])
@pytest.mark.parametrize("seed", range(3))
def test_random_discrete_plants_against_sb10dd(seed, extra_pole):
    # SB10DD's own optimum (bisection over its admissible controllers) is an independent
    # reference: ours is within gamma_tol of it, no infeasibility claim reaches it, and the
    # certificate holds against a dense grid
    P = random_generalized_plant(seed, extra_pole)
    r = hinf.synthesize(P, 1, 1)
    # bracket [0.9, 1.1] r.gamma, checked inside (SB10DD admissible at the top, not at
    # the bottom), halved 25 times: 3e-9 relative
    reference = sb10dd_optimum(P, 1, 1, lo=0.9 * r.gamma, hi=1.1 * r.gamma, steps=25)
    assert r.gamma == pytest.approx(reference, rel=1e-3)
    assert r.gamma_lower <= reference
    assert all(g < reference for g, status in r.diagnostics.history if status == "infeasible")
    assert sweep_norm(P.lft(r.K, 1, 1), n=20001)[0] <= r.gamma
