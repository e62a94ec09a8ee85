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
    # issue 12, reproducer 1 (near full information): 1/sqrt 2, reached by K = [-1, 0]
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
    # Young (1994) rank-one closed form, issue 12 reproducer 2: sqrt(7.25)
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
