"""The batched D,G upper bound: certified, never looser than AB13MD,
at the D,G optimum, exact on rank-one problems up to its G bound, and the sweep's grid
pass built on it keeps the peak of the pointwise sweep."""

import control
import numpy as np
import pytest

from symsusp import mu
from symsusp.errors import SymsuspError
from symsusp.mu import batch
from symsusp.mu.structure import parse_blocks
from symsusp.mu.upper import lmi_max_eig

from .test_upper import AB13MD_SLACK, ab13md, lmi_optimum_by_bisection, young_rank_one_mu

STRUCTURES = [[(-1, 0), (-1, 0), (1, 1)], [(-1, 0), (1, 1), (2, 2)], [(-1, 0)] * 4,
              [(-1, 0)] * 3 + [(1, 0), (1, 0)]]


def random_stack(blocks, seed, count=4):
    rng = np.random.default_rng(seed)
    n = sum(abs(r) for r, _ in blocks)
    return np.array([rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))
                     for _ in range(count)])


@pytest.mark.parametrize("blocks", [STRUCTURES[0]] + [  # the fast part keeps one structure
    pytest.param(b, marks=pytest.mark.slow) for b in STRUCTURES[1:]])
def test_never_looser_than_ab13md_and_certified(blocks):
    stack = random_stack(blocks, 300)
    s = parse_blocks(blocks, stack.shape[1:])
    beta, D, G = batch.upper_batch(s, stack)
    refs = np.array([ab13md(M, blocks) for M in stack])
    assert np.all(beta <= refs * (1 + AB13MD_SLACK))  # AB13MD_SLACK: see test_upper
    for M, b, Dk, Gk in zip(stack, beta, D, G):
        # independent check of the certificate, on the exactly balanced matrix: the LMI's
        # largest eigenvalue at beta is <= 0 up to rounding of its entries
        Mt, Dt, Gt = batch._balanced(M, Dk, Gk)
        assert lmi_max_eig(Mt, b, Dt, Gt) <= 1e-12 * b ** 2
        # and no upper bound can be below a destabilizing perturbation's 1 / ||Delta||
        assert b >= mu.bounds(M, blocks, polish=False).lower * (1 - 1e-9)


@pytest.mark.parametrize("blocks", STRUCTURES[:2])
def test_reaches_the_lmi_optimum(blocks):
    stack = random_stack(blocks, 310, count=2)
    beta = batch.upper_batch(parse_blocks(blocks, stack.shape[1:]), stack)[0]
    opt = np.array([lmi_optimum_by_bisection(M, blocks) for M in stack])
    # bisection to 1e-7; the Dinkelbach steps stop at a full step and a half-balanced step
    # that each gain < 1e-9: measured 1.66e-5 above the optimum at worst on 12 seeded
    # problems (seeds 310-315 of these structures; AB13MD up to 2.2e-3 above): 5e-5
    assert np.all(beta >= opt * (1 - 1e-6))
    assert np.all(beta <= opt * (1 + 5e-5))


@pytest.mark.parametrize("blocks", [[(-1, 0), (-1, 0), (1, 1)], [(-1, 0), (1, 1), (2, 2)]])
def test_rank_one_is_exact_up_to_the_g_bound(blocks):
    rng = np.random.default_rng(320)
    n = sum(abs(r) for r, _ in blocks)
    vecs = [(rng.standard_normal(n) + 1j * rng.standard_normal(n),
             rng.standard_normal(n) + 1j * rng.standard_normal(n)) for _ in range(3)]
    stack = np.array([np.outer(a, b.conj()) for a, b in vecs])
    beta = batch.upper_batch(parse_blocks(blocks, (n, n)), stack)[0]
    exact = np.array([young_rank_one_mu(a, b, blocks) for a, b in vecs])
    assert np.all(beta >= exact * (1 - 1e-9))  # an upper bound of mu
    # with real blocks the optimal G is at infinity; |g| <= G_BOUND d reaches it within
    # ~1 / G_BOUND relative (measured 8.4e-5 at worst on 8 seeded problems)
    assert np.all(beta <= exact * (1 + 2.0 / batch.G_BOUND))


def test_zero_and_nearly_zero_rows():
    # rows 1, 2 and columns 5, 6 at 1e-5 of ||M||, as on the slow-active loop with
    # unmodelled blocks above 1e3 rad/s, where AB13MD takes seconds per point; and a zero
    # matrix, whose bound is 0
    rng = np.random.default_rng(11)
    A0 = rng.standard_normal((7, 7)) + 1j * rng.standard_normal((7, 7))
    scale = np.ones(7)
    scale[[1, 2]] = 1e-5
    M = A0 * scale[:, None] * np.where(np.arange(7) >= 5, 1e-5, 1.0)
    blocks = [(-1, 0)] * 5 + [(1, 0), (1, 0)]
    beta = batch.upper_batch(parse_blocks(blocks, (7, 7)), np.array([M, 0 * M]))[0]
    assert beta[0] <= ab13md(M, blocks) * (1 + AB13MD_SLACK)
    assert beta[1] == 0.0


def small_loop():
    rng = np.random.default_rng(5)
    A = rng.standard_normal((6, 6)) - 4 * np.eye(6)
    return control.ss(A, rng.standard_normal((6, 4)), rng.standard_normal((4, 6)),
                      0.1 * rng.standard_normal((4, 4)))


def test_sweep_grid_pass_batch_vs_pointwise():
    sys = small_loop()
    blocks = [(-1, 0), (-1, 0), (-1, 0), (1, 0)]
    omega = np.logspace(-1, 2, 12)
    b = mu.sweep(sys, blocks, omega, lower="peak", grid_upper="batch")
    p = mu.sweep(sys, blocks, omega, lower="peak", grid_upper="pointwise")
    grid = np.isin(b.omega, omega)
    methods = [b.bounds.method[i] for i in np.flatnonzero(grid)]
    assert methods.count("batch") >= omega.size - 3  # all but the polished peak points
    assert np.all(b.upper[grid] <= p.upper[np.isin(p.omega, omega)] * (1 + AB13MD_SLACK))
    # the peak is polished by the same LMI from either start: equal to its tolerance (1e-8)
    assert b.peak_upper == pytest.approx(p.peak_upper, rel=1e-7)
    assert b.peak_lower <= b.peak_upper


def test_grid_upper_is_checked_before_any_work():
    sys = small_loop()
    with pytest.raises(SymsuspError, match="grid_upper = 'fast'"):
        mu.sweep(sys, [(-1, 0)] * 3 + [(1, 0)], [1.0], grid_upper="fast")
    with pytest.raises(SymsuspError, match="diagonal scalings"):
        mu.sweep(sys, [(-2, 0), (-1, 0), (1, 0)], [1.0], grid_upper="batch")


def test_auto_takes_the_batch_for_real_blocks_with_diagonal_scalings():
    F = random_stack([(-1, 0), (-1, 0), (1, 0)], 12, count=2)
    omega = np.array([1.0, 2.0])
    r = mu.sweep(F, [(-1, 0), (-1, 0), (1, 0)], omega, refine=False, polish_peak=False,
                 lower=False)
    assert r.bounds.method == ("batch", "batch")
    # complex structures keep Osborne + BFGS; repeated scalars AB13MD on the relaxed one
    c = mu.sweep(F, [(1, 0)] * 3, omega, refine=False, polish_peak=False, lower=False)
    assert set(c.bounds.method) == {"osborne"}
    p = mu.sweep(F, [(-1, 0), (-1, 0), (1, 0)], omega, refine=False, polish_peak=False,
                 lower=False, grid_upper="pointwise")
    assert set(p.bounds.method) <= {"ab13md", "continuation"}


def test_schur_and_traces_equal_the_dense_contraction():
    # traces tr(F_i W) and Schur complement Re tr(F_i W F_j Z) of the terms of
    # S(x) = sum x_i F_i, contracted directly from the terms F_i, against the O(n^3)
    # assembly of the solver (two different Hermitian W, Z, as in the HKM direction)
    rng = np.random.default_rng(0)
    lay = batch._Layout(parse_blocks([(-1, 0), (1, 1), (-1, 0), (2, 2), (1, 0)]))
    n, N = lay.n, 3
    M = rng.standard_normal((N, n, n)) + 1j * rng.standard_normal((N, n, n))
    lam = rng.uniform(1.0, 2.0, N)
    x = np.concatenate([np.full((N, 1), 50.0), rng.uniform(0.5, 1.5, (N, lay.nb)),
                        0.1 * rng.standard_normal((N, lay.mg))], axis=1)
    P, Q = lay.bases(M)
    E = np.array([np.diag(c) for c in lay.chi])
    F = np.concatenate([np.broadcast_to(np.eye(n), (N, 1, n, n)),
                        lam[:, None, None, None] * E[None] - P, -Q], axis=1)
    S = np.einsum("fk,fkab->fab", x, F)
    assert np.abs(batch._slack(lay, M, lam, x) - S).max() < 1e-12 * np.abs(S).max()
    assert np.linalg.eigvalsh(S)[:, 0].min() > 0
    W = np.linalg.inv(S)
    B = rng.standard_normal((N, n, n)) + 1j * rng.standard_normal((N, n, n))
    Z = B @ batch._adjoint(B) + np.eye(n)
    traces = np.real(np.trace(W[:, None] @ F, axis1=2, axis2=3))
    for X, Y in ((W, W), (W, Z)):
        dense = np.real(np.einsum("fiab,fbc,fjcd,fda->fij", F, X, F, Y))
        H = batch._schur(lay, M, X, Y, lam)
        assert np.abs(H - dense).max() < 1e-12 * np.abs(dense).max()
        assert np.abs(H - H.transpose(0, 2, 1)).max() < 1e-12 * np.abs(dense).max()
    assert np.abs(batch._traces(lay, M, W, lam) - traces).max() < 1e-12 * np.abs(traces).max()


def test_cholesky_flags_what_is_not_positive_definite():
    # the step lengths use R^H S R = I with R = L^-H: checked, and a stack with one
    # indefinite or non-finite matrix is flagged point by point, not raised
    rng = np.random.default_rng(1)
    A = rng.standard_normal((4, 5, 5)) + 1j * rng.standard_normal((4, 5, 5))
    S = A @ batch._adjoint(A) + 0.1 * np.eye(5)
    L, ok = batch._cholesky(S)
    assert ok.all()
    R = batch._adjoint(np.linalg.inv(L))
    assert np.abs(batch._adjoint(R) @ S @ R - np.eye(5)).max() < 1e-10  # condition < ~1e4
    S[1] = -S[1]
    S[2, 0, 0] = np.nan
    assert batch._cholesky(S)[1].tolist() == [True, False, False, True]


def test_step_length_equals_the_eigenvalue_rule():
    # the Cholesky shortcut (a whole step where X + dX / TO_BOUNDARY is positive definite)
    # must give what the eigenvalue rule gives: min(1, TO_BOUNDARY * distance to the
    # boundary of the semidefinite and the linear cones)
    rng = np.random.default_rng(2)
    N, n = 200, 5
    A = rng.standard_normal((N, n, n)) + 1j * rng.standard_normal((N, n, n))
    X = A @ batch._adjoint(A) + 0.1 * np.eye(n)
    B = rng.standard_normal((N, n, n)) + 1j * rng.standard_normal((N, n, n))
    dX = (B + batch._adjoint(B)) * rng.choice([0.01, 0.3, 3.0], N)[:, None, None]
    s = rng.uniform(0.5, 2.0, (N, 3))
    ds = rng.standard_normal((N, 3)) * rng.choice([0.1, 3.0], N)[:, None]
    low = np.array([np.linalg.eigvalsh(np.linalg.solve(np.linalg.cholesky(x), dx)
                                       @ np.linalg.inv(np.linalg.cholesky(x)).conj().T)[0]
                    for x, dx in zip(X, dX)])
    cone = np.where(low < 0, -1 / np.minimum(low, -1e-300), np.inf)
    expected = np.minimum(1.0, batch.TO_BOUNDARY * np.minimum(
        cone, batch._to_boundary_lin(s, ds)))
    for Li in (None, np.linalg.inv(batch._cholesky(X)[0])):
        alpha, ok = batch._step_length(X, dX, s, ds, Li)
        assert ok.all()
        assert np.allclose(alpha, expected, rtol=1e-9, atol=0)
    assert 0.1 < np.mean(expected == 1.0) < 0.9  # both branches are exercised


def test_stacked_certificates_equal_the_pointwise_ones():
    # every bound of the stack as _certified_beta gives it on the balanced matrix, to the
    # rounding of the generalized eigenvalue (|A| up to ~1e3 here: ~1e-12 relative), and
    # inf where the scalings are not usable
    from symsusp.mu.upper import _certified_beta

    rng = np.random.default_rng(3)
    N, n = 40, 5
    Mp = rng.standard_normal((N, n, n)) + 1j * rng.standard_normal((N, n, n))
    de = 10.0 ** rng.uniform(-6, 6, (N, n))
    gp = rng.standard_normal((N, n)) * de * rng.choice([0.0, 1.0, 100.0], (N, 1))
    de[3, 2], gp[4, 1] = 0.0, np.nan
    beta = batch._certified_stack(Mp, de, gp)
    for k in range(N):
        if k in (3, 4):
            assert beta[k] == np.inf
            continue
        Mb, Db, Gb = batch._balanced(Mp[k], np.diag(de[k]).astype(complex),
                                     np.diag(gp[k]).astype(complex))
        assert beta[k] == pytest.approx(_certified_beta(Mb, Db, Gb), rel=1e-9)
        # the LMI at beta, to the certificate's tolerance (1e-13 of its largest entries)
        A = Mb.conj().T @ Db @ Mb + 1j * (Gb @ Mb - Mb.conj().T @ Gb)
        tol = 1e-13 * max(np.abs(A).max(), beta[k] ** 2 * np.abs(Db).max())
        assert lmi_max_eig(Mb, beta[k], Db, Gb) <= tol


def test_singular_systems_are_flagged_not_raised():
    # a singular bordered Newton system stops its own point only
    K = np.stack([np.eye(3), np.zeros((3, 3)), 2 * np.eye(3)])
    sol, ok = batch._solve(K, np.ones((3, 3, 1)))
    assert ok.tolist() == [True, False, True]
    assert np.allclose(sol, [[1, 1, 1], [0, 0, 0], [0.5, 0.5, 0.5]])


def test_grid_chunks_in_worker_processes_give_the_same_bounds(monkeypatch):
    """The grid's chunks are solved in forked workers (symsusp.workers.map_forked); the
    bounds must not depend on how many: chunks are fixed by BATCH_POINTS alone."""
    from symsusp.mu import grid

    monkeypatch.setattr(grid, "BATCH_POINTS", 6)
    sys = small_loop()
    blocks = [(-1, 0), (-1, 0), (-1, 0), (1, 0)]
    omega = np.logspace(-1, 2, 20)  # 4 chunks
    runs = {}
    for workers in ("1", "2"):
        monkeypatch.setenv("SYMSUSP_JOBS", workers)
        runs[workers] = mu.sweep(sys, blocks, omega, refine=False, polish_peak=False,
                                 lower=False, grid_upper="batch")
    assert np.array_equal(runs["1"].upper, runs["2"].upper)
    assert runs["1"].bounds.method == runs["2"].bounds.method == ("batch",) * omega.size


@pytest.mark.parametrize("blocks", STRUCTURES[:2])
def test_polish_from_a_start_is_certified_and_reaches_the_lmi_optimum(blocks):
    """The sweep's peak polish (polish_batch, from AB13MD's scalings): certified on the
    exactly balanced matrix, never above its start, and at the D,G optimum found by an
    independent bisection (the tolerances of test_reaches_the_lmi_optimum)."""
    from symsusp.mu.upper import _certified_beta, _upper_ab13md

    stack = random_stack(blocks, 330, count=2)
    s = parse_blocks(blocks, stack.shape[1:])
    for M in stack:
        Mp = s.pad(M)
        D0, G0 = _upper_ab13md(s, Mp)
        start = _certified_beta(Mp, D0, G0)
        beta, D, G = batch.polish_batch(s, Mp, D0, G0)
        Mt, Dt, Gt = batch._balanced(Mp, D, G)
        assert lmi_max_eig(Mt, beta, Dt, Gt) <= 1e-12 * beta ** 2
        # both certified with the same 1e-9 margin; the steps only keep a lower lambda
        assert beta <= start * (1 + 1e-12)
        opt = lmi_optimum_by_bisection(M, blocks)
        assert opt * (1 - 1e-6) <= beta <= opt * (1 + 5e-5)


def test_sweep_peak_polish_matches_the_lmi_steps_of_bounds():
    """The sweep polishes its peak with polish_batch; mu.bounds of the same matrix with
    the Clarabel LMI steps agrees: both reach the D,G optimum (the 5e-5 of
    test_reaches_the_lmi_optimum; measured <= 5.2e-9 apart on seeds 340-351)."""
    rng = np.random.default_rng(345)
    A = -np.diag(np.arange(1.0, 7.0)) + 0.3 * rng.standard_normal((6, 6))  # stable
    sys = control.ss(A, rng.standard_normal((6, 4)), rng.standard_normal((4, 6)),
                     0.3 * rng.standard_normal((4, 4)))
    blocks = [(-1, 0), (-1, 0), (-1, 0), (1, 1)]
    sw = mu.sweep(sys, blocks, np.logspace(-1, 1, 30), lower=False)
    k = int(np.argmax(sw.upper))
    assert sw.bounds.method[k] == "batch-polish"  # the polish lowered the first pass here
    M = control.evalfr(sys, 1j * sw.omega[k])
    assert sw.upper[k] == pytest.approx(mu.bounds(M, blocks, lower=False).upper, rel=5e-5)


def test_grid_chunk_checks_every_certificate_as_the_pointwise_path_does():
    """_batch_chunk re-checks the batch's certificates all at once: the bounds and the
    cropped scalings are those of _bounds_one with the same first pass, a zero matrix goes
    through _bounds_one, and a bound below what the scalings certify fails the check."""
    from symsusp.mu import grid
    from symsusp.mu.bounds import _bounds_one, _recheck, _Warm

    blocks = STRUCTURES[0]
    F = random_stack(blocks, 21, count=5)
    struct = parse_blocks(blocks, F.shape[1:])
    F[2] = 0.0
    stacked = grid._batch_chunk(struct, F, False)
    beta, D, G = batch.upper_batch(struct, F)
    for k, f in enumerate(F):
        one = _bounds_one(struct, f, False, False, _Warm(), first=(D[k], G[k], "batch", beta[k]))
        assert stacked[k].upper == one.upper and stacked[k].method == one.method
        for a, b in ((stacked[k].D, one.D), (stacked[k].D_out, one.D_out), (stacked[k].G, one.G)):
            np.testing.assert_array_equal(a, b)
    assert stacked[2].method == "zero" and stacked[2].upper == 0.0
    held = np.array([0, 1, 3, 4])
    assert _recheck(F[held], D[held], G[held], beta=beta[held]).all()
    assert not _recheck(F[held], D[held], G[held], beta=beta[held] * (1 - 1e-6)).any()


def _slow_active_loop_response(indices):
    """The slow-active robustness loop (default design, parametric blocks) at points of
    the 600-point default grid, as benchmarks/bench_mu_sweep.py builds it."""
    from symsusp import robustness as rob
    from symsusp.models import uncertainty
    from symsusp.models.model import as_model
    from symsusp.mu.grid import _freqresp
    from symsusp.study.designs import default_design
    model = as_model("slow-active")
    params = model.default_params()
    loop = default_design(model, params).closed_loop
    M = rob.perturbation_system(rob.uncertain_loop(loop))
    lo, hi = np.log10(rob.DEFAULT_OMEGA[0]), np.log10(rob.DEFAULT_OMEGA[-1])
    omega = np.logspace(lo, hi, 600)[indices]
    return _freqresp(M, omega), uncertainty.blocks(model, params)


def test_level_probe_finds_optima_far_away_in_d(monkeypatch):
    # Slow-active's grid points 347-351 (~83 rad/s): from each point's own start the
    # Dinkelbach steps stop 8e-6 .. 1.5e-5 above the bound AB13MD's own scalings certify,
    # whose D is smaller by 1e4 .. 1e6 in some blocks; the probe a level 1e-6 lower finds it
    from symsusp.mu.upper import _certified_beta, _upper_ab13md
    F, blocks = _slow_active_loop_response(np.arange(347, 352))
    s = parse_blocks(blocks, F.shape[1:])
    Mp = np.array([s.pad(f) for f in F])
    cert = np.array([_certified_beta(M, *_upper_ab13md(s, M)) for M in Mp])
    alone = np.array([batch.upper_batch(s, M[None])[0][0] for M in Mp])
    assert np.all(alone <= cert * (1 + 1e-9))
    monkeypatch.setattr(batch, "_level_probe", lambda *args: None)
    without = np.array([batch.upper_batch(s, M[None])[0][0] for M in Mp])
    assert np.all(without > cert * (1 + 5e-6))  # what the probe is for
