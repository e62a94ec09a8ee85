"""A literature suite: published problems with their published values, each certified.

Every case states its source, the published value and why its tolerance is what it is.
H-infinity norms are bracketed by :func:`symsusp.hinf.hinf_norm` (and compared with AB13DD);
syntheses are certified by the closed loop's poles and an independently measured norm;
mu bounds are re-checked from their D, G certificate with :func:`symsusp.mu.lmi_max_eig`.
"""

import math

import control
import numpy as np
import pytest

from symsusp import hinf, mu
from symsusp.hinf.norm import _crossings
from symsusp.mu.structure import parse_blocks
from tests.hinf.test_dgkf import near_full_information_plant
from tests.numerics.test_hinf import dgkf_gamma, scalar_plant

TOL = 1e-3  # synthesize's default gamma_tol

# --------------------------------------------------------------- H-infinity norms

AB13DD_A = [[0, 1, 0, 0, 0, 0], [-.5, -.0002, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0],
            [0, 0, -1, -.00002, 0, 0], [0, 0, 0, 0, 0, 1], [0, 0, 0, 0, -2, -.000002]]

NORM_CASES = {
    # SLICOT AB13DD documentation example (three lightly damped oscillators): published
    # "L-infinity norm 0.500000D+06, peak frequency 0.141421D+01" (6 digits printed: 1e-6
    # relative on the norm, half a unit of the last digit, 5e-6, on the frequency)
    "slicot-ab13dd-doc": (control.ss(AB13DD_A, [[1], [0], [1], [0], [1], [0]],
                                     [[1, 0, 1, 0, 1, 0]], [[0]]), 5.0e5, 1.41421, 1e-6, 5e-6),
    # closed form: w^2 / (s^2 + 2 zeta w s + w^2) peaks at 1 / (2 zeta sqrt(1 - zeta^2)),
    # at w sqrt(1 - 2 zeta^2) (zeta = 0.1, w = 3); exact, so only hinf_norm's 1e-9
    "second-order-resonance": (control.ss(control.tf([9.0], [1, 0.6, 9.0])),
                               1 / (2 * 0.1 * math.sqrt(1 - 0.01)), 3 * math.sqrt(1 - 0.02),
                               1e-8, 1e-6),
    # closed form: 1/(s + a) peaks at w = 0 with 1/a
    "first-order-lag": (control.ss(control.tf([1.0], [1, 0.25])), 4.0, 0.0, 1e-8, 1e-9),
}


#: Beside the AB13DD example's pole damped by 1e-6 (peak 5e5) the Hamiltonian test's
#: tolerances (an eigenvalue within 1e-6 of the axis, a singular value within 1e-6 of the
#: level) find crossings up to ~1e-6 above the peak, so the bisection stagnates and the
#: certified upper bound is the first level clear of them: measured 9.9e-7 .. 1.0e-6 above
#: the lower bound over three OpenBLAS kernels; 3e-6 leaves room for the last doubling step.
NORM_BRACKET = {"slicot-ab13dd-doc": 3e-6}


@pytest.mark.parametrize("name", sorted(NORM_CASES))
def test_published_hinf_norms(name):
    # rtol: the published digits, or for closed forms hinf_norm's bracket (2e-9 wide);
    # wtol (absolute, rad/s): the printed digits of the peak frequency, or the accuracy of
    # a peak located by singular-value evaluations near a flat maximum (~sqrt(eps))
    # bracket: hinf_norm's 1.2e-8 where the bisection converges (NORM_BRACKET otherwise)
    sys, value, peak, rtol, wtol = NORM_CASES[name]
    bracket = NORM_BRACKET.get(name, 1.2e-8)
    lo, hi, w = hinf.hinf_norm(sys)
    assert lo <= hi <= lo * (1 + bracket)
    # the upper bound is certified: the Hamiltonian test finds no crossing at it
    assert not _crossings(*(np.asarray(getattr(sys, m), float) for m in "ABCD"), hi)
    assert lo == pytest.approx(value, rel=rtol) and hi == pytest.approx(value, rel=rtol + bracket)
    assert w == pytest.approx(peak, abs=wtol)
    # the certified bracket agrees with SLICOT AB13DD (an independent algorithm)
    assert float(control.linfnorm(sys)[0]) == pytest.approx(lo, rel=1e-7)


# ----------------------------------------------------------- H-infinity synthesis

def parrott_plant():
    """scalar_plant(1, 1, 1, 1, 1) with z3 = 5 w3, which no controller affects."""
    P = control.append(scalar_plant(1, 1, 1, 1, 1), control.ss([], [], [], [[5.0]], dt=0))
    return P[[0, 1, 3, 2], [0, 1, 3, 2]]


SYNTHESIS_CASES = {
    # DGKF (1989) scalar problem x' = x + w1 + u, z = [x; u], y = x + w2: gamma_opt = 1 + sqrt 3
    # (X = c1^2/(r - a), Y = b1^2/(s - a) solved by hand)
    "dgkf-scalar-unstable": (lambda: scalar_plant(1, 1, 1, 1, 1), 1, 1, 1 + math.sqrt(3)),
    # the same closed form for a stable pole (a = -1): gamma_opt from the scalar quadratics
    "dgkf-scalar-stable": (lambda: scalar_plant(-1, 1, 1, 1, 1), 1, 1,
                           dgkf_gamma(-1, 1, 1, 1, 1)),
    # and with unequal weights (a, b1, b2, c1, c2) = (2, .5, 1, 3, 1)
    "dgkf-scalar-weighted": (lambda: scalar_plant(2, 0.5, 1, 3, 1), 1, 1,
                             dgkf_gamma(2, 0.5, 1, 3, 1)),
    # Parrott: an unaffected channel z3 = 5 w3 sets gamma_opt = max(5, 1 + sqrt 3) = 5
    "parrott-d11": (parrott_plant, 1, 1, 5.0),
    # the near-full-information reproducer: 1/sqrt 2, reached by K = [-1, 0]
    "near-full-information": (near_full_information_plant, 2, 1, 1 / math.sqrt(2)),
}


@pytest.mark.parametrize("name", sorted(SYNTHESIS_CASES))
def test_published_optimal_gammas(name):
    make, nmeas, ncon, g_opt = SYNTHESIS_CASES[name]
    P = make()
    r = hinf.synthesize(P, nmeas, ncon)
    cl = P.lft(r.K, ncon, nmeas)
    assert np.all(np.linalg.eigvals(cl.A).real < 0)
    achieved = float(control.linfnorm(cl)[0])
    # gamma is certified (>= the independently measured norm) and within gamma_tol of the
    # published optimum; gamma_lower is a proven infeasible level (1e-9: norm accuracy)
    assert achieved <= r.gamma
    assert g_opt * (1 - 1e-9) <= r.gamma <= g_opt * (1 + TOL) * (1 + 1e-8)
    assert r.gamma_lower <= g_opt * (1 + 1e-9)
    assert r.gamma <= r.gamma_lower * (1 + TOL) * (1 + 1e-8)


# ------------------------------------------------------------------------------ mu

def ab13md_doc_matrix():
    """SLICOT AB13MD documentation example (Z read row by row, rows 4-6 repeat 1-3)."""
    r1 = [-1 + 6j, 2 - 3j, 3 + 8j, 3 + 8j, -5 - 9j, -6 + 2j]
    r2 = [4 + 2j, -2 + 5j, -6 - 7j, -4 + 11j, 8 - 7j, 12 - 1j]
    r3 = [5 - 4j, -4 - 8j, 1 - 3j, -6 + 14j, 2 - 5j, 4 + 16j]
    return np.array([r1, r2, r3, r1, r2, r3])


def distillation_inverse_based_response(omega):
    """Skogestad & Postlethwaite (2005), Sec. 8.12.3 and Table 8.1: the distillation column
    G = G0 / (75 s + 1) with the inverse-based controller K = 0.7 (75 s + 1)/(s + 1e-5) G0^-1,
    input uncertainty weight wI = (s + 0.2)/(0.5 s + 1), performance weight
    wP = 0.5 (10 s + 1)/(10 s + 1e-5).  N from [u_Delta; w] to [wI u; wP e]."""
    G0 = np.array([[87.8, -86.4], [108.2, -109.6]])
    I2 = np.eye(2)
    out = []
    for w in omega:
        s = 1j * w
        Gj = G0 / (75 * s + 1)
        Kj = 0.7 * (75 * s + 1) / (s + 1e-5) * np.linalg.inv(G0)
        wi, wp = (s + 0.2) / (0.5 * s + 1), 0.5 * (10 * s + 1) / (10 * s + 1e-5)
        Si = np.linalg.inv(I2 + Kj @ Gj)
        u_d, u_w = -Si @ Kj @ Gj, -Si @ Kj  # u = K v, v = -G (u + u_Delta) - w
        out.append(np.block([[wi * u_d, wi * u_w],
                             [wp * (Gj @ u_d + Gj), wp * (Gj @ u_w + I2)]]))
    return np.array(out)


def _check_certificate(M, blocks, r):
    """Re-check the upper bound's D, G certificate (square structures: D_out = D)."""
    s = parse_blocks(blocks, M.shape)
    Mp = s.pad(np.asarray(M, complex))
    # rebuild the padded D, G from the cropped certificate and test the LMI at r.upper
    D = np.zeros((s.n_pad, s.n_pad), complex)
    G = np.zeros((s.n_pad, s.n_pad), complex)
    D[np.ix_(s.col_index, s.col_index)] = r.D
    G[np.ix_(s.col_index, s.row_index)] = r.G
    if s.n_pad == s.n_rows == s.n_cols:
        assert mu.lmi_max_eig(Mp, r.upper, D, G) <= 1e-9 * max(1.0, r.upper ** 2)


OMEGA_SP = np.logspace(-3, 3, 61)  # the book's grid (logspace(-3, 3, 61))

MU_MATRIX_CASES = {
    # SLICOT AB13MD documentation: 2 real, a full 2x2 and 2 complex scalar blocks; published
    # upper bound 0.4174753408D+02 (10 digits): our lower bound reaches it, so it is mu
    "slicot-ab13md-doc": (ab13md_doc_matrix(), [(-1, 0), (-1, 0), (2, 2), (1, 1), (1, 1)],
                          41.74753408, 2e-9, True),
    # Young (1994) rank-one closed form: sqrt(7.25)
    "young-rank-one": (np.outer([-2 - 1j, 2, 1 - 2j, 1j], [0, -2, -1, 1.0]),
                       [(-1, 0), (-2, 0), (1, 1)], math.sqrt(7.25), 2e-6, True),
    # Packard & Doyle (1993): one full block, mu = sigma_max
    "pd93-full-block": (np.array([[1.0, 2.0], [0.5, 1.0]]), [(2, 2)],
                        float(np.linalg.norm([[1.0, 2.0], [0.5, 1.0]], 2)), 1e-8, True),
    # Packard & Doyle (1993): repeated complex scalar, mu = spectral radius
    "pd93-repeated-complex": (np.array([[0.0, 4.0], [1.0, 0.0]]), [(2, 0)], 2.0, 1e-6, True),
    # real rank-one (Chen, Fan & Nett 1994; Young 1994): mu = sum |a_i b_i| for real a, b
    "real-rank-one": (np.outer([1.0, -2.0, 0.5], [3.0, 1.0, -4.0]), [(-1, 0)] * 3,
                      3.0 + 2.0 + 2.0, 1e-6, True),
}


@pytest.mark.parametrize("name", sorted(MU_MATRIX_CASES))
def test_published_mu_values(name):
    M, blocks, value, rtol, exact = MU_MATRIX_CASES[name]
    r = mu.bounds(M, blocks)
    _check_certificate(np.asarray(M), blocks, r)
    assert r.lower <= r.upper * (1 + 1e-7)
    # certified upper bound: at most the published value (within its rounding) ...
    assert r.upper <= value * (1 + rtol)
    if exact:  # ... and the lower bound reaches it: mu itself
        assert r.lower >= value * (1 - rtol)


SP_TABLE_8_1 = {
    # Skogestad & Postlethwaite, Table 8.1 (inverse-based controller), peak of the mu upper
    # bound over the book's 61-point grid: RP 5.7726, RS 0.5242, NS 0.500.  Published to 4-5
    # digits; mussv's and our D-scaling bounds agree to ~1e-7 here (3 complex blocks: the
    # bound is mu), so the tolerance is the printed rounding: 1e-4 (RP, RS), 1e-3 (NS)
    "RP": (slice(0, 4), [(1, 1), (1, 1), (2, 2)], 5.7726, 1e-4),
    "RS": (slice(0, 2), [(1, 1), (1, 1)], 0.5242, 1e-4),
    "NS": (slice(2, 4), [(2, 2)], 0.500, 1e-3),
}


@pytest.mark.parametrize("name", sorted(SP_TABLE_8_1))
def test_skogestad_postlethwaite_table_8_1(name):
    sl, blocks, value, rtol = SP_TABLE_8_1[name]
    N = distillation_inverse_based_response(OMEGA_SP)[:, sl, sl]
    r = mu.bounds(N, blocks, lower=False)
    peak = float(np.max(r.upper))
    assert peak == pytest.approx(value, rel=rtol)
    k = int(np.argmax(r.upper))
    _check_certificate(N[k], blocks, mu.bounds(N[k], blocks, lower=False, polish=False))


# ------------------------------------- discrete-time and ill-conditioned synthesis

def _sweep(sys, n=20001):
    """A lower bound on ||sys||_inf: max sigma_max over a dense grid of the unit circle
    (discrete) or of [0, 1e4 max|pole|] (continuous), evaluated here."""
    A, B, C, D = (np.asarray(getattr(sys, m), float) for m in "ABCD")
    if sys.isdtime(strict=True):
        pts = np.exp(1j * np.linspace(0.0, math.pi, n))
    else:
        top = 1e4 * max(1.0, float(np.max(np.abs(np.linalg.eigvals(A)))))
        pts = 1j * np.concatenate([[0.0], np.logspace(-6, math.log10(top), n)])
    G = D + C @ np.linalg.solve(pts[:, None, None] * np.eye(A.shape[0]) - A,
                                np.broadcast_to(B, (pts.size,) + B.shape))
    return float(np.max(np.linalg.svd(G, compute_uv=False)[:, 0]))


def _bilinear(P, c):
    """The exact bilinear image z = (1 + s/c)/(1 - s/c) of a continuous plant (dt = 1)."""
    from symsusp.hinf.bilinear import to_discrete

    return to_discrete(P, 1.0, c)


def _similar(P, s):
    """P in the coordinates T x, T = diag(s, 1, 1/s) (three states)."""
    T, Ti = np.diag([s, 1.0, 1.0 / s]), np.diag([1.0 / s, 1.0, s])
    A, B, C, D = (np.asarray(getattr(P, m), float) for m in "ABCD")
    return control.ss(T @ A @ Ti, T @ B, C @ Ti, D, P.dt)


def padded_scalar_plant():
    """scalar_plant(1, 1, 1, 1, 1) with two stable states x2' = x1 - 2 x2, x3' = x2 - 3 x3
    that no output sees: unobservable, so every transfer function, hence gamma_opt =
    1 + sqrt 3, is that of the scalar plant."""
    A = [[1.0, 0, 0], [1.0, -2.0, 0], [0, 1.0, -3.0]]
    B = [[1.0, 0, 1.0], [0, 0, 0], [0, 0, 0]]
    C = [[1.0, 0, 0], [0, 0, 0], [1.0, 0, 0]]
    return control.ss(A, B, C, [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])


def time_scaled(P, w0):
    """P(s/w0) = (w0 A, sqrt(w0) B, sqrt(w0) C, D): the same frequency response on a
    frequency axis stretched by w0, so the same H-infinity norms and optimum (K(s) ->
    K(s/w0) maps the stabilizing controllers onto each other)."""
    r = math.sqrt(w0)
    return control.ss(w0 * np.asarray(P.A), r * np.asarray(P.B), r * np.asarray(P.C), P.D)


def discrete_parrott_plant():
    """near_nyquist_plant(0.5) with z3 = 5 w3, which no controller affects."""
    from tests.hinf.test_discrete import near_nyquist_plant

    P = control.append(near_nyquist_plant(0.5), control.ss([], [], [], [[5.0]], 1.0))
    return P[[0, 1, 3, 2], [0, 1, 3, 2]]


def uncontrolled_nyquist_plant():
    """x+ = -0.9999 x + w1, z = [x; u], y = x + w2: u does not reach x."""
    return control.ss([[-0.9999]], [[1.0, 0.0, 0.0]], [[1.0], [0.0], [1.0]],
                      [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], 1.0)


#: Closed-form optima.  The bilinear map z = (1 + s/c)/(1 - s/c) maps the open left
#: half-plane onto the open unit disc and the imaginary axis onto the unit circle, and it
#: commutes with the LFT: a controller K(s) of P(s) is, mapped, a controller of the image
#: with the same closed-loop norm, and conversely.  So the image's optimum is the
#: continuous plant's, exactly, whatever c; a small c puts the image's poles near z = -1
#: (s = 1 -> z = (1 + 1/c)/(1 - 1/c) = -1.002 at c = 1e-3), a large one near z = +1.
DISCRETE_CASES = {
    # DGKF scalar plant (gamma_opt = 1 + sqrt 3), unstable pole imaged at z = -1.002
    "bilinear-dgkf-unstable-near-minus-one": (
        lambda: _bilinear(scalar_plant(1, 1, 1, 1, 1), 1e-3), 1, 1, 1 + math.sqrt(3)),
    # stable pole s = -1 imaged at z = (1 - 1e4)/(1 + 1e4) = -0.99980
    "bilinear-dgkf-stable-near-minus-one": (
        lambda: _bilinear(scalar_plant(-1, 1, 1, 1, 1), 1e-4), 1, 1,
        dgkf_gamma(-1, 1, 1, 1, 1)),
    # the same 1e3 times closer: z = -1.000002 and z = -0.999998 (the image's pole is
    # 1e-6 from the standard Tustin map's singular point z = -1)
    "bilinear-dgkf-unstable-2e-6-from-minus-one": (
        lambda: _bilinear(scalar_plant(1, 1, 1, 1, 1), 1e-6), 1, 1, 1 + math.sqrt(3)),
    "bilinear-dgkf-stable-2e-6-from-minus-one": (
        lambda: _bilinear(scalar_plant(-1, 1, 1, 1, 1), 1e-6), 1, 1,
        dgkf_gamma(-1, 1, 1, 1, 1)),
    # unstable pole imaged at z = (1 + 1e-4)/(1 - 1e-4) = 1.0002 (fast sampling)
    "bilinear-dgkf-near-plus-one": (
        lambda: _bilinear(scalar_plant(1, 1, 1, 1, 1), 1e4), 1, 1, 1 + math.sqrt(3)),
    # weighted scalar plant, Tustin at dt = 0.1 (c = 20): pole at z = 1.1/0.9
    "bilinear-dgkf-weighted": (
        lambda: _bilinear(scalar_plant(2, 0.5, 1, 3, 1), 20.0), 1, 1,
        dgkf_gamma(2, 0.5, 1, 3, 1)),
    # Parrott in discrete time: z3 = 5 w3 bounds every closed loop below by 5, and the
    # block-diagonal loop with the rest's optimal controller reaches max(5, gamma_rest);
    # gamma_rest ~ 1.6 < 5 (certified in test_discrete_parrott_rest_is_below_five)
    "discrete-parrott-d11": (discrete_parrott_plant, 1, 1, 5.0),
    # u cannot reach x: z1 = w1/(z + 0.9999) for every K, whose peak (z = -1, Nyquist) is
    # 1/(1 - 0.9999) = 1e4, and K = 0 adds nothing: gamma_opt = 1e4 exactly
    "discrete-uncontrolled-nyquist-peak": (uncontrolled_nyquist_plant, 1, 1, 1e4),
    # the padded plant's discrete image (Tustin, dt = 0.01) under T = diag(1e4, 1, 1e-4)
    "bilinear-padded-similarity-1e4": (
        lambda: _similar(_bilinear(padded_scalar_plant(), 200.0), 1e4), 1, 1,
        1 + math.sqrt(3)),
}

#: Ill-conditioned continuous problems with closed-form optima (similarity, time scale).
ILL_CONDITIONED_CASES = {
    # unobservable padding (gamma_opt = 1 + sqrt 3) under T = diag(1e4, 1, 1e-4): entries
    # of A from 1e-8 to 3, B from 0 to 1e4
    "padded-similarity-1e4": (lambda: _similar(padded_scalar_plant(), 1e4), 1, 1,
                              1 + math.sqrt(3)),
    # the DGKF plant on a time scale stretched by 1e6 (poles at 1e6) and 1e-6
    "time-scaled-1e6": (lambda: time_scaled(scalar_plant(1, 1, 1, 1, 1), 1e6), 1, 1,
                        1 + math.sqrt(3)),
    "time-scaled-1e-6": (lambda: time_scaled(scalar_plant(1, 1, 1, 1, 1), 1e-6), 1, 1,
                         1 + math.sqrt(3)),
}


@pytest.mark.parametrize("name", sorted(DISCRETE_CASES) + sorted(ILL_CONDITIONED_CASES))
def test_discrete_and_ill_conditioned_optimal_gammas(name):
    make, nmeas, ncon, g_opt = {**DISCRETE_CASES, **ILL_CONDITIONED_CASES}[name]
    P = make()
    r = hinf.synthesize(P, nmeas, ncon)
    cl = P.lft(r.K, ncon, nmeas)
    poles = np.linalg.eigvals(cl.A)
    if P.isdtime(strict=True):
        assert r.K.dt == P.dt and np.max(np.abs(poles)) < 1
    else:
        assert np.max(poles.real) < 0
    # certified: a dense-grid lower bound on the achieved norm stays below gamma
    assert _sweep(cl) <= r.gamma
    # within gamma_tol of the closed-form optimum (1e-9: the norm computation's accuracy,
    # relative), and the proven lower end is below it (no false infeasibility)
    assert g_opt * (1 - 1e-9) <= r.gamma <= g_opt * (1 + TOL) * (1 + 1e-8)
    assert 0.0 < r.gamma_lower <= g_opt * (1 + 1e-9)
    claims = [g for g, status in r.diagnostics.history if status == "infeasible"]
    assert max(claims) <= g_opt * (1 + 1e-9)


def test_discrete_parrott_rest_is_below_five():
    from tests.hinf.test_discrete import near_nyquist_plant

    assert hinf.synthesize(near_nyquist_plant(0.5), 1, 1).gamma < 5.0


def sb10dd_doc_plant():
    """SLICOT SB10DD documentation example (SB10DD.dat; 6 states, w 3, u 2, z 3, y 2;
    matrices read row by row, dt = 1)."""
    A = [[-0.7, 0.0, 0.3, 0.0, -0.5, -0.1], [-0.6, 0.2, -0.4, -0.3, 0.0, 0.0],
         [-0.5, 0.7, -0.1, 0.0, 0.0, -0.8], [-0.7, 0.0, 0.0, -0.5, -1.0, 0.0],
         [0.0, 0.3, 0.6, -0.9, 0.1, -0.4], [0.5, -0.8, 0.0, 0.0, 0.2, -0.9]]
    B = [[-1.0, -2.0, -2.0, 1.0, 0.0], [1.0, 0.0, 1.0, -2.0, 1.0],
         [-3.0, -4.0, 0.0, 2.0, -2.0], [1.0, -2.0, 1.0, 0.0, -1.0],
         [0.0, 1.0, -2.0, 0.0, 3.0], [1.0, 0.0, 3.0, -1.0, -2.0]]
    C = [[1.0, -1.0, 2.0, -2.0, 0.0, -3.0], [-3.0, 0.0, 1.0, -1.0, 1.0, 0.0],
         [0.0, 2.0, 0.0, -4.0, 0.0, -2.0], [1.0, -3.0, 0.0, 0.0, 3.0, 1.0],
         [0.0, 1.0, -2.0, 1.0, 0.0, -2.0]]
    D = [[1.0, -1.0, -2.0, 0.0, 0.0], [0.0, 1.0, 0.0, 1.0, 0.0],
         [2.0, -1.0, -3.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0, -1.0],
         [0.0, 0.0, 1.0, 2.0, 1.0]]
    return control.ss(A, B, C, D, 1.0)


def sb10fd_doc_plant():
    """SLICOT SB10FD documentation example (SB10FD.dat; continuous, 6 states, w 3, u 2,
    z 3, y 2; the data of SB10AD's example)."""
    A = [[-1.0, 0.0, 4.0, 5.0, -3.0, -2.0], [-2.0, 4.0, -7.0, -2.0, 0.0, 3.0],
         [-6.0, 9.0, -5.0, 0.0, 2.0, -1.0], [-8.0, 4.0, 7.0, -1.0, -3.0, 0.0],
         [2.0, 5.0, 8.0, -9.0, 1.0, -4.0], [3.0, -5.0, 8.0, 0.0, 2.0, -6.0]]
    B = [[-3.0, -4.0, -2.0, 1.0, 0.0], [2.0, 0.0, 1.0, -5.0, 2.0],
         [-5.0, -7.0, 0.0, 7.0, -2.0], [4.0, -6.0, 1.0, 1.0, -2.0],
         [-3.0, 9.0, -8.0, 0.0, 5.0], [1.0, -2.0, 3.0, -6.0, -2.0]]
    C = [[1.0, -1.0, 2.0, -4.0, 0.0, -3.0], [-3.0, 0.0, 5.0, -1.0, 1.0, 1.0],
         [-7.0, 5.0, 0.0, -8.0, 2.0, -2.0], [9.0, -3.0, 4.0, 0.0, 3.0, 7.0],
         [0.0, 1.0, -2.0, 1.0, -6.0, -2.0]]
    D = [[1.0, -2.0, -3.0, 0.0, 0.0], [0.0, 4.0, 0.0, 1.0, 0.0],
         [5.0, -3.0, -4.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0, -3.0],
         [0.0, 0.0, 1.0, 7.0, 1.0]]
    return control.ss(A, B, C, D)


def _published_controller(routine, P, gamma):
    import slycot

    A, B, C, D = (np.asarray(getattr(P, m), float) for m in "ABCD")
    out = getattr(slycot, routine)(6, 5, 5, 2, 2, gamma, A, B, C, D, 1e-8)
    Ak, Bk, Ck, Dk = out[1:5] if routine == "sb10dd" else out[:4]
    return control.ss(Ak, Bk, Ck, Dk, P.dt)


def test_slicot_sb10dd_documentation_example():
    # SB10DD.res prints, at GAMMA = 111.294, AK's first row -18.0030 52.0376 26.0831
    # -0.4271 -40.9022 18.0857 and DK = [9.0317 7.5348; -3.4006 -2.8219] (4 decimals:
    # 5e-5 absolute); reproducing them checks the transcription of the data
    P = sb10dd_doc_plant()
    Kpub = _published_controller("sb10dd", P, 111.294)
    assert np.allclose(np.asarray(Kpub.A)[0], [-18.0030, 52.0376, 26.0831, -0.4271, -40.9022,
                                                18.0857], atol=5e-5)
    assert np.allclose(Kpub.D, [[9.0317, 7.5348], [-3.4006, -2.8219]], atol=5e-5)
    cl_pub = P.lft(Kpub, 2, 2)
    achieved = float(control.linfnorm(cl_pub)[0])  # 111.2939 <= 111.294: feasible
    assert achieved <= 111.294
    r = hinf.synthesize(P, 2, 2)
    cl = P.lft(r.K, 2, 2)
    assert _sweep(cl) <= r.gamma
    # the published controller is a feasibility certificate: gamma_opt <= achieved, so no
    # infeasibility claim above it, and our gamma within gamma_tol of it or below
    assert r.gamma_lower <= achieved and r.gamma <= achieved * (1 + TOL)
    # reproducer: the controller mapped back from the bilinear image left a closed-loop
    # pole at |z| = 0.999896 where SB10DD's own (the published one) has 0.817; ours is
    # SB10DD's at the bisection's gamma (0.8173 measured; 0.9 leaves room for the
    # central controller's drift between gammas 2e-4 apart)
    assert np.max(np.abs(np.linalg.eigvals(cl.A))) < 0.9
    assert np.max(np.abs(np.linalg.eigvals(cl_pub.A))) == pytest.approx(0.817, abs=1e-3)


def test_slicot_sb10fd_documentation_example_and_its_discrete_images():
    # SB10FD.res prints, at GAMMA = 15, AK's first row -2.8043 14.7367 4.6658 8.1596 0.0848
    # 2.5290 (4 decimals); its controller is a feasibility certificate (norm 13.32 <= 15)
    P = sb10fd_doc_plant()
    Kpub = _published_controller("sb10fd", P, 15.0)
    assert np.allclose(np.asarray(Kpub.A)[0], [-2.8043, 14.7367, 4.6658, 8.1596, 0.0848,
                                                2.5290], atol=5e-5)
    achieved = float(control.linfnorm(P.lft(Kpub, 2, 2))[0])
    assert achieved <= 15.0
    r = hinf.synthesize(P, 2, 2)
    assert r.gamma_lower <= achieved and r.gamma <= achieved
    # its exact bilinear images (the optimum is the same, see DISCRETE_CASES) with c = 2
    # (Tustin at dt = 1, two poles at |z| = 1.23), 0.05 (poles near z = +1 and -1) and
    # 50: each bracket is proven, so each must overlap the continuous one
    for c in (2.0, 0.05, 50.0):
        Pd = _bilinear(P, c)
        rd = hinf.synthesize(Pd, 2, 2)
        cl = Pd.lft(rd.K, 2, 2)
        assert np.max(np.abs(np.linalg.eigvals(cl.A))) < 1 and _sweep(cl) <= rd.gamma
        assert rd.gamma_lower <= r.gamma and r.gamma_lower <= rd.gamma
        assert rd.gamma == pytest.approx(r.gamma, rel=TOL)
