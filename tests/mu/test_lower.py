"""The mu lower bound: scale-invariant, reaching the peak of block-triangular problems, and
a literature suite of problems whose mu is known.

Every bound is re-checked independently of the code that found it: the lower bound by
rebuilding the structured ``Delta`` it returns and checking ``det(I - M Delta) = 0`` (the
smallest singular value of ``I - M Delta``) with ``||Delta|| = 1 / lower`` block by block;
the upper bound against SLICOT AB13MD (an upper bound computed by other code: it must not
lie below our lower bound, and ours must not lie above it).
"""

import math

import numpy as np
import pytest
import slycot

from symsusp import mu
from tests.mu.test_upper import young_rank_one_mu

#: The lower bound's searches stop within CLOSE_ENOUGH = 1e-6 of a tight upper bound, and
#: the upper bound is certified at 1e-9 above the D,G optimum: where mu is known, the
#: lower bound is checked to 1e-6 relative (the brief's tolerance; the LMI's floor keeps
#: the upper bound ~1e-7 above mu where the optimal D is singular, e.g. block triangular).
RTOL = 1e-6


def _complex(rng, shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def check_delta(M, blocks, r):
    """``r.delta`` is structured (zero off the blocks, scalar blocks ``delta I`` and real
    where the block is real), makes ``I - M Delta`` singular, and its largest block norm
    is ``1 / r.lower``."""
    M = np.asarray(M, dtype=complex)
    Delta = r.delta
    assert Delta is not None and r.lower > 0
    struct = mu.parse_blocks(blocks, M.shape)
    rest = Delta.copy()
    norms, r0, c0 = [], 0, 0
    for b in struct.blocks:
        blk = Delta[r0:r0 + b.rows, c0:c0 + b.cols]
        rest[r0:r0 + b.rows, c0:c0 + b.cols] = 0
        if b.kind != "full":
            assert np.allclose(blk, blk[0, 0] * np.eye(b.rows), rtol=0, atol=1e-14 * abs(blk).max())
        if b.kind == "real":
            assert blk[0, 0].imag == 0 or abs(blk[0, 0].imag) <= 1e-14 * abs(blk[0, 0])
        norms.append(np.linalg.norm(blk, 2))
        r0, c0 = r0 + b.rows, c0 + b.cols
    assert np.all(rest == 0)
    # sigma_max(Delta) of a block-diagonal Delta is the largest block norm
    assert max(norms) == pytest.approx(1 / r.lower, rel=1e-12)
    assert np.linalg.norm(Delta, 2) == pytest.approx(1 / r.lower, rel=1e-12)
    MD = M @ Delta
    smin = np.linalg.svd(np.eye(MD.shape[0]) - MD, compute_uv=False)[-1]
    # the search's own threshold is 1e-10; 1e-9 relative is still ~1e7 eps
    assert smin <= 1e-9 * (1 + np.linalg.norm(MD, 2))


def ab13md_upper(M, blocks):
    """SLICOT AB13MD's bound on a structure AB13MD accepts: repeated real scalars become
    independent real scalars and repeated complex scalars full blocks (a coarser
    structure, so its bound is still an upper bound on mu).  Square full blocks only."""
    struct = mu.parse_blocks(blocks, np.shape(M))
    nblock, itype = [], []
    for b in struct.blocks:
        assert b.rows == b.cols, "AB13MD needs square blocks"
        if b.kind == "real":
            nblock += [1] * b.rows
            itype += [1] * b.rows
        else:
            nblock.append(b.rows)
            itype.append(2)
    bound = slycot.ab13md(np.asarray(M, dtype=complex), np.array(nblock), np.array(itype))[0]
    return float(bound)


def check_bounds(M, blocks, r, exact=None, rtol=RTOL):
    """Both bounds re-checked; with ``exact``, the lower bound reaches it to ``rtol``."""
    check_delta(M, blocks, r)
    ab = ab13md_upper(M, blocks)
    # AB13MD's printed number is not certified by its own scalings (it can miss them by
    # ~1e-7 .. 2e-5 relative, benchmarks/bench_mu_sweep.py): 1e-4 covers that
    assert r.lower <= ab * (1 + 1e-4)
    assert r.lower <= r.upper * (1 + 1e-12)
    if exact is not None:
        assert r.lower == pytest.approx(exact, rel=rtol)
        assert r.upper >= exact * (1 - 1e-9)


# --------------------------------------------------------------------------- reproducers
def _scale_case():
    """The 4x4 complex M0 of the scale reproducer: ``default_rng(8)``, two real 3x3
    standard-normal draws, then ``standard_normal((4,4)) + 1j standard_normal((4,4))``
    (of the readings tried, the one whose upper bound is 4.5103; with complex 3x3 draws
    it is 4.3891, without them 4.2370)."""
    rng = np.random.default_rng(8)
    rng.standard_normal((3, 3))
    rng.standard_normal((3, 3))
    return _complex(rng, (4, 4)), [(-1, 0), (1, 1), (2, 2)]


@pytest.mark.parametrize("c", [1.0, 1e4, 1e8, 1e12])
def test_lower_bound_is_scale_invariant(c):
    """lower/c was 4.5103 for c = 1, 1e4, 1e12 but 2.2972 for c = 1e8, the upper bound
    4.5103 throughout: the search now runs on M / upper, D-scaled."""
    M0, blocks = _scale_case()
    r = mu.bounds(c * M0, blocks)
    assert r.upper / c == pytest.approx(4.5103, abs=1e-4)
    assert abs(r.lower / c - 4.5103) <= 1e-4
    # here the upper bound is tight: the lower reaches it to the searches' stop
    assert r.lower == pytest.approx(r.upper, rel=RTOL)
    check_bounds(c * M0, blocks, r)
    assert ab13md_upper(c * M0, blocks) / c == pytest.approx(4.5103, abs=1e-4)


def test_lower_bound_scale_sweep_agrees_to_rounding():
    """The four scales give the same lower/c to ~1e-12 (one search on the same
    normalised problem), not merely within the tolerance."""
    M0, blocks = _scale_case()
    low = [mu.bounds(c * M0, blocks).lower / c for c in (1.0, 1e4, 1e8, 1e12)]
    assert max(low) - min(low) <= 1e-9 * max(low)


def _triangular(coupling, real=False, seed=0):
    """[[M11, coupling m12], [0, 0.3]]: a 2x2 full block with ||M11|| = 0.8 and a real
    scalar 0.3; det(I - M Delta) = det(I - M11 Delta_1) (1 - 0.3 delta), so mu = 0.8."""
    rng = np.random.default_rng(seed)
    M11 = rng.standard_normal((2, 2)) if real else _complex(rng, (2, 2))
    M11 *= 0.8 / np.linalg.norm(M11, 2)
    m12 = rng.standard_normal(2) if real else _complex(rng, (2,))
    M = np.zeros((3, 3), complex)
    M[:2, :2], M[:2, 2], M[2, 2] = M11, coupling * m12, 0.3
    return M, [(2, 2), (-1, 0)]


@pytest.mark.parametrize("coupling", [1.0, 1e2, 1e4, 1e6])
@pytest.mark.parametrize("real", [False, True])
def test_block_triangular_lower_bound_reaches_mu(coupling, real):
    """The lower bound stayed at the scalar's 0.3 for couplings 1 .. 1e6 (mu = 0.8)."""
    M, blocks = _triangular(coupling, real)
    r = mu.bounds(M, blocks)
    assert abs(r.lower - 0.8) <= 1e-6
    check_bounds(M, blocks, r, exact=0.8)


@pytest.mark.parametrize("coupling", [1.0, 1e6])
def test_block_triangular_reached_from_the_scaled_singular_vectors_alone(coupling,
                                                                        monkeypatch):
    """Without the single-block starts, the D-scaled principal vectors' starts reach 0.8
    too (the scalings balance the coupling away)."""
    from symsusp.mu import lower

    monkeypatch.setattr(lower, "_single_block_deltas", lambda param, M: [])
    M, blocks = _triangular(coupling, seed=1)
    r = mu.bounds(M, blocks)
    check_bounds(M, blocks, r, exact=0.8)


# --------------------------------------------------------------------------- literature
def test_rank_one_complex_scalars():
    """Rank-one M = a b^H with 1x1 complex blocks: mu = sum |a_i| |b_i| (Packard & Doyle,
    "The complex structured singular value", Automatica 29(1), 1993, the rank-one case;
    exact, the D bound is tight).  Tolerance RTOL."""
    rng = np.random.default_rng(21)
    a, b = _complex(rng, 5), _complex(rng, 5)
    M, blocks = np.outer(a, b.conj()), [(1, 1)] * 5
    check_bounds(M, blocks, mu.bounds(M, blocks), exact=float(np.sum(np.abs(a * b))))


def test_rank_one_mixed_real_complex():
    """Rank-one mixed real/complex M = a b^H: Young's formula (P. M. Young, "The rank one
    mixed mu problem and 'Kharitonov-type' analysis", Automatica 30(12), 1994; evaluated
    by ``young_rank_one_mu``, a convex scalar minimization to 1e-13).  Tolerance RTOL."""
    rng = np.random.default_rng(22)
    a, b = _complex(rng, 5), _complex(rng, 5)
    blocks = [(-1, 0), (-1, 0), (1, 1), (-1, 0), (1, 1)]
    M = np.outer(a, b.conj())
    exact = young_rank_one_mu(a, b, blocks)
    check_bounds(M, blocks, mu.bounds(M, blocks), exact=exact)


def test_block_diagonal_is_the_largest_block():
    """Block-diagonal M: det(I - M Delta) is the product of the blocks' determinants, so
    mu = max(sigma_max(M_1) for the full block, rho(M_2) for the complex scalar, the
    largest real eigenvalue of M_3 for the real scalar) (closed form).  Each block in turn
    made the largest.  Tolerance RTOL."""
    rng = np.random.default_rng(23)
    F = _complex(rng, (2, 2))
    blocks = [(2, 2), (1, 1), (-1, 0)]
    for values in ((2.0, 0.5, -0.3), (0.5, 2.0, 0.3), (0.5, 0.3, -2.0)):
        M = np.zeros((4, 4), complex)
        M[:2, :2] = F * values[0] / np.linalg.norm(F, 2)
        M[2, 2] = values[1] * np.exp(0.7j)
        M[3, 3] = values[2]
        check_bounds(M, blocks, mu.bounds(M, blocks), exact=max(abs(v) for v in values))


def test_triangular_complex_scalars_with_strong_coupling():
    """Upper-triangular M with 1x1 complex blocks: det(I - M Delta) = prod(1 - m_ii
    delta_i), so mu = max |m_ii| however large the entries above the diagonal (closed
    form; the unstructured sigma_max is ~1e5 here).  Tolerance RTOL."""
    rng = np.random.default_rng(24)
    M = np.triu(_complex(rng, (4, 4)), 1) * 1e5 + np.diag([0.4, -1.3j, 0.9, 0.2 + 0.2j])
    blocks = [(1, 1)] * 4
    check_bounds(M, blocks, mu.bounds(M, blocks), exact=1.3)


def test_real_repeated_scalar_is_the_real_spectral_radius():
    """One real scalar repeated, delta I: I - delta M is singular for delta = 1/lambda with
    lambda a real eigenvalue of M only, so mu = the largest |real eigenvalue| (closed form;
    here M = T diag(R(2.5), -1.7, 0.6) T^-1, R a rotation-scaling with eigenvalues
    2.5 e^{+-0.9j} that a complex scalar would see).  Tolerance RTOL."""
    rng = np.random.default_rng(25)
    c, s = 2.5 * math.cos(0.9), 2.5 * math.sin(0.9)
    J = np.zeros((4, 4))
    J[:2, :2] = [[c, -s], [s, c]]
    J[2, 2], J[3, 3] = -1.7, 0.6
    T = rng.standard_normal((4, 4))
    M = T @ J @ np.linalg.inv(T)
    r = mu.bounds(M, [(-4, 0)])
    check_bounds(M, [(-4, 0)], r, exact=1.7)
    assert np.allclose(r.delta.imag, 0)


def test_two_real_scalars_antidiagonal():
    """M = [[0, a], [b, 0]] with two real scalars: det(I - M Delta) = 1 - a b delta_1
    delta_2, zero for real deltas with |delta_1| = |delta_2| = 1/sqrt|ab| of the sign of
    ab (closed form: mu = sqrt|ab|, either sign).  Tolerance RTOL."""
    for a, b in ((3.0, 1.2), (-2.0, 4.5)):
        M = np.array([[0.0, a], [b, 0.0]])
        check_bounds(M, [(-1, 0), (-1, 0)], mu.bounds(M, [(-1, 0), (-1, 0)]),
                     exact=math.sqrt(abs(a * b)))


@pytest.mark.parametrize("blocks, exact", [
    ([(2, 0)], 1.0),  # delta I: the spectral radius
    ([(1, 1), (1, 1)], 3.0),  # diagonal: rank one, |2| |1| + |-1| |1|
    ([(-1, 0), (-1, 0)], 3.0),  # real diagonal: rank one real, sum |a_i b_i|
    ([(2, 2)], math.sqrt(10.0)),  # full: sigma_max
])
def test_skogestad_postlethwaite_two_by_two(blocks, exact):
    """M = [[2, 2], [-1, -1]] (Skogestad & Postlethwaite, "Multivariable Feedback Control",
    2nd ed., 2005, ch. 8, the mu example of a 2x2 matrix): rho(M) = 1 <= mu <= sigma_max =
    sqrt(10), and mu = 3 for a diagonal Delta (M is rank one, [2, -1]^T [1, 1]); the values
    are re-derived here in closed form.  Tolerance RTOL."""
    M = np.array([[2.0, 2.0], [-1.0, -1.0]])
    check_bounds(M, blocks, mu.bounds(M, blocks), exact=exact)


@pytest.mark.parametrize("blocks", [[(2, 2), (1, 1), (2, 2)], [(2, 0), (3, 3)]])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_upper_bound_is_exact_for_few_complex_blocks(blocks, seed):
    """Purely complex structures with 2S + F <= 3 (S repeated scalars, F full blocks): the
    D upper bound equals mu (Packard & Doyle 1993, Automatica 29(1), section 9), so the
    lower bound must reach the upper (to RTOL, the searches' stop)."""
    struct = mu.parse_blocks(blocks)
    M = _complex(np.random.default_rng(30 + seed), (struct.n_rows, struct.n_cols))
    r = mu.bounds(M, blocks)
    if blocks[0] == (2, 0):  # AB13MD sees the scalar as a full block: check Delta only
        check_delta(M, blocks, r)
    else:
        check_bounds(M, blocks, r)
    assert r.lower == pytest.approx(r.upper, rel=RTOL)


# --------------------------------------------------------------------------- sweep cost
def _generic_system(n=10, states=12, seed=3):
    """A seeded stable n x n system with lightly damped modes over 0.3 .. 300 rad/s."""
    import control

    rng = np.random.default_rng(seed)
    A = np.zeros((states, states))
    for k, w in enumerate(np.logspace(np.log10(0.3), np.log10(300), states // 2)):
        z = rng.uniform(0.05, 0.3)
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[-z * w, w], [-w, -z * w]]
    T = rng.standard_normal((states, states))
    return control.ss(T @ A @ np.linalg.inv(T), rng.standard_normal((states, n)),
                      rng.standard_normal((n, states)) / states,
                      0.1 * rng.standard_normal((n, n)))


def test_sweep_default_searches_at_the_peak_only(monkeypatch):
    """The sweep's cost reproducer (a generic 10x10 response, blocks [(-1, 0), (4, 4),
    (5, 5)]): by default (lower='peak') the lower-bound search runs at the peak and its two
    neighbours only, not at every frequency; lower='all' runs it everywhere, with the same
    peak.  (Its time is measured in benchmarks/bench_mu.py --generic, not here.)"""
    import importlib

    bounds_module = importlib.import_module("symsusp.mu.bounds")
    grid_module = importlib.import_module("symsusp.mu.grid")
    monkeypatch.setenv("SYMSUSP_JOBS", "1")  # the searches counted in this process
    system = _generic_system()
    blocks, omega = [(-1, 0), (4, 4), (5, 5)], np.logspace(-1, 3, 40)
    calls = []
    search = bounds_module._lower_bound
    monkeypatch.setattr(bounds_module, "_lower_bound",
                        lambda *a, **k: calls.append(1) or search(*a, **k))
    default = mu.sweep(system, blocks, omega)
    searched = len(calls)
    calls.clear()
    everywhere = mu.sweep(system, blocks, omega, lower="all")
    assert searched <= 3 and 1 <= np.count_nonzero(default.lower) <= 3
    assert len(calls) >= omega.size and np.all(everywhere.lower > 0)
    assert default.peak_upper == everywhere.peak_upper
    assert default.peak_lower == pytest.approx(everywhere.peak_lower, rel=RTOL)
    k = int(np.argmax(default.upper))
    Mk = grid_module._freqresp(system, [default.omega[k]])[0]
    check_delta(Mk, blocks, mu.MuBounds(default.upper[k], default.lower[k], None, None, None,
                                        default.bounds.delta[k]))


@pytest.mark.slow
def test_lower_bound_everywhere_follows_the_peak_on_slow_active():
    """lower='all' on the slow-active loop's parametric blocks (real scalars only): each
    point's search starts from its neighbour's Delta, and where that search ends far below
    the neighbour's ratio to the upper bound the other starts run too.  Without that, the
    continuation fell into poor local optima (on 120 points a median 1 - lower/upper of
    0.58; now ~6e-6); 1e-3 leaves room for rounding while catching that."""
    from symsusp import robustness as rob
    from symsusp.design.genplant import closed_loop
    from symsusp.models import uncertainty
    from symsusp.models.model import as_model
    from symsusp.study.designs import default_design

    model = as_model("slow-active")
    params = model.default_params()
    design = default_design(model, params)
    loop = closed_loop(model, None, params) if design is None else design.closed_loop
    M = rob.perturbation_system(rob.uncertain_loop(loop, unmodelled=False))
    blocks = uncertainty.blocks(model, params, unmodelled=False)
    omega = np.logspace(-1, 4, 60)
    r = mu.sweep(M, blocks, omega, refine=False, lower="all")
    gap = 1 - r.lower / r.upper
    assert np.all(r.lower > 0) and np.median(gap) <= 1e-3
