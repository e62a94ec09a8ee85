"""The mu upper bound: exact on rank-one problems (Young 1994), the D,G-LMI optimum on
generic ones, and never looser than SLICOT AB13MD (the rank-one reproducer)."""

import math

import numpy as np
import pytest
import scipy.optimize
import slycot

from symsusp import mu
from symsusp.mu.structure import parse_blocks
from symsusp.mu.upper import _lmi_step, _LmiBasis

#: The LMI's D floor (symsusp.mu.upper.LMI_EPS = 1e-7 of tr D = n) costs ~1e-7 relative
#: where the optimal D is singular (rank one), the solver's tolerance (LMI_SOLVER_TOL =
#: 1e-9) ~1e-7 more: measured 1.9e-7 .. 3.3e-7 on the reproducer below over three OpenBLAS
#: kernels; 2e-6 bounds both with margin, and is 1e4 x smaller than the defect the issue
#: reported.
RANK_ONE_RTOL = 2e-6


def young_rank_one_mu(a, b, blocks):
    """mu of M = a b^H (Young 1994): inf_x sum_real |Re z + x Im z| + sqrt(1+x^2) sum_cplx |z|.

    z_i = b_i^H a_i on scalar blocks (a_i: M's rows of block i, b_i: its columns) and
    |a_i| |b_i| on full blocks; the function of x is convex, minimized by bounded Brent.
    """
    real, cplx = [], []
    r0 = c0 = 0
    for r, c in blocks:
        if r < 0:
            k = -r
            real.append(np.vdot(b[c0:c0 + k], a[r0:r0 + k]))
            r0, c0 = r0 + k, c0 + k
        elif c == 0 or (r, c) == (1, 1):
            cplx.append(abs(np.vdot(b[c0:c0 + r], a[r0:r0 + r])))
            r0, c0 = r0 + r, c0 + r
        else:  # full r x c block: faces c rows and r columns of M
            cplx.append(np.linalg.norm(a[r0:r0 + c]) * np.linalg.norm(b[c0:c0 + r]))
            r0, c0 = r0 + c, c0 + r

    def f(x):
        return (sum(abs(z.real + x * z.imag) for z in real)
                + math.sqrt(1 + x * x) * sum(cplx))

    breaks = [-z.real / z.imag for z in real if abs(z.imag) > 1e-14]
    R = 10.0 + max([abs(v) for v in breaks], default=0.0)
    res = scipy.optimize.minimize_scalar(f, bounds=(-R, R), method="bounded",
                                         options={"xatol": 1e-13})
    return min([res.fun] + [f(v) for v in breaks])


def test_reproducer_2_rank_one_with_repeated_real_scalar():
    a = np.array([-2 - 1j, 2, 1 - 2j, 1j])
    b = np.array([0, -2, -1, 1.0])
    blocks = [(-1, 0), (-2, 0), (1, 1)]
    exact = young_rank_one_mu(a, b, blocks)
    assert exact == pytest.approx(math.sqrt(7.25), rel=1e-12)  # by hand: x = 5/2
    r = mu.bounds(np.outer(a, b.conj()), blocks)
    assert exact * (1 - 1e-9) <= r.upper <= exact * (1 + RANK_ONE_RTOL)
    assert r.lower <= r.upper
    assert r.upper < 0.3 * np.linalg.norm(np.outer(a, b), 2)  # was sigma_max = 9.4868


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("blocks", [[(-1, 0), (-1, 0), (1, 1)], [(-2, 0), (1, 1), (-1, 0)],
                                    [(-1, 0), (2, 2), (-1, 0)], [(-1, 0), (-1, 0), (-1, 0)]])
def test_rank_one_mixed_real_complex_is_exact(blocks, seed):
    rng = np.random.default_rng(seed)
    s = parse_blocks(blocks)
    a = rng.standard_normal(s.n_rows) + 1j * rng.standard_normal(s.n_rows)
    b = rng.standard_normal(s.n_cols) + 1j * rng.standard_normal(s.n_cols)
    exact = young_rank_one_mu(a, b, blocks)
    r = mu.bounds(np.outer(a, b.conj()), blocks)
    # the upper bound is certified, so never below mu (up to its 1e-9 margin)
    assert exact * (1 - 1e-9) <= r.upper <= exact * (1 + RANK_ONE_RTOL) + 1e-12


def lmi_optimum_by_bisection(M, blocks, rtol=1e-7):
    """inf beta such that the D,G LMI is feasible, by bisection on beta.

    Feasibility at beta: the SDP  min t  s.t.  M^H D M + j(GM - M^H G) - beta^2 D <= t I,
    tr D = n, D >= 0  has t* < 0.  Independent of bounds()'s iteration (Dinkelbach steps,
    target search, certification): only the sign of t* at each beta is used.
    """
    s = parse_blocks(blocks, M.shape)
    Mp = s.pad(np.asarray(M, complex))
    basis = _LmiBasis(s)
    lo, hi = 0.0, np.linalg.norm(Mp, 2) * 1.01
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        x = _lmi_step(basis, Mp, mid ** 2, 0.0)
        lo, hi = (lo, mid) if x is not None and x[-1] < 0 else (mid, hi)
    return hi


@pytest.mark.parametrize("seed", range(3))
def test_generic_mixed_problem_reaches_the_lmi_optimum(seed):
    blocks = [(-1, 0), (-2, 0), (1, 1)]
    rng = np.random.default_rng(100 + seed)
    M = rng.standard_normal((4, 4)) + 1j * rng.standard_normal((4, 4))
    opt = lmi_optimum_by_bisection(M, blocks)
    r = mu.bounds(M, blocks)
    # bisection to 1e-7, interior-point tolerance ~1e-8, D floor 1e-7: 1e-5 covers all
    assert r.upper == pytest.approx(opt, rel=1e-5)


AB13MD_SLACK = 2e-7


def ab13md(M, blocks):
    nblock = np.array([abs(r) for r, _ in blocks], dtype=int)
    itype = np.array([1 if r < 0 else 2 for r, _ in blocks], dtype=int)
    return float(slycot.ab13md(np.asarray(M, complex), nblock, itype)[0])


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("blocks", [[(-1, 0), (1, 1), (2, 2)], [(-1, 0), (-1, 0), (-1, 0)],
                                    [(1, 1), (1, 1), (-1, 0), (3, 3)]])
def test_never_looser_than_ab13md(blocks, seed):
    rng = np.random.default_rng(200 + seed)
    n = sum(abs(r) for r, _ in blocks)
    M = rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))
    ref = ab13md(M, blocks)
    # single matrix (polished) and a frequency response (fast path, no polish).  Slack
    # AB13MD_SLACK: AB13MD's printed number is not certified by its own scalings; the
    # certified value of those scalings exceeded it by at most 1.04e-7 relative on 600
    # seeded problems of these structures (and 1e-9 is our certificate's inflation)
    assert mu.bounds(M, blocks, lower=False).upper <= ref * (1 + AB13MD_SLACK)
    stack = np.array([M, 0.5 * M.T, M @ M / n])
    ups = mu.bounds(stack, blocks, lower=False).upper
    refs = [ab13md(Mk, blocks) for Mk in stack]
    assert np.all(ups <= np.array(refs) * (1 + AB13MD_SLACK))


def test_repeated_scalars_never_looser_than_ab13md_on_the_relaxed_structure():
    # (-2, 0) relaxed to two independent reals, (2, 0) to a full 2x2 block: a valid bound
    rng = np.random.default_rng(7)
    M = rng.standard_normal((5, 5)) + 1j * rng.standard_normal((5, 5))
    ref = ab13md(M, [(-1, 0), (-1, 0), (2, 2), (-1, 0)])
    r = mu.bounds(M, [(-2, 0), (2, 0), (-1, 0)], lower=False)
    assert r.upper <= ref * (1 + AB13MD_SLACK)  # AB13MD_SLACK: see test_never_looser_than_ab13md


def test_sweep_with_nearly_zero_rows_is_never_looser_than_ab13md():
    # a smooth frequency response whose rows 1, 2 and columns 5, 6 are ~1e-5 of ||M||, as
    # on the slow-active loop with unmodelled blocks above 1e3 rad/s, where AB13MD is
    # loose: the sweep keeps the previous frequency's scalings where they are tighter
    rng = np.random.default_rng(11)
    A0, A1 = (rng.standard_normal((7, 7)) + 1j * rng.standard_normal((7, 7)) for _ in range(2))
    scale = np.ones(7)
    scale[[1, 2]] = 1e-5
    F = np.array([(A0 + t * A1) * scale[:, None] * np.where(np.arange(7) >= 5, 1e-5, 1.0)
                  for t in np.linspace(0.0, 0.3, 6)])
    blocks = [(-1, 0)] * 5 + [(1, 0), (1, 0)]
    r = mu.sweep(F, blocks, np.linspace(1.0, 2.0, 6), refine=False, polish_peak=False,
                 lower=False)
    refs = np.array([ab13md(Fk, blocks) for Fk in F])
    assert np.all(r.upper <= refs * (1 + AB13MD_SLACK))  # AB13MD_SLACK: see above
