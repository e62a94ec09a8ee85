"""Tests of symsusp.mu on matrices whose mu is known in closed form or by brute force."""

import control
import numpy as np
import pytest

from symsusp import SymsuspError, mu

# Upper bounds are certified generalized eigenvalues inflated by 1e-9 relative;
# the local searches for the lower bound stop at ~1e-9 relative.  1e-6 leaves
# three orders of magnitude of slack while still catching any real error.
RTOL = 1e-6


def _complex(rng, shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def _check_certificates(M, blocks, r):
    """LMI holds at the reported upper bound; Delta is structured and destabilizing."""
    M = np.asarray(M, dtype=complex)
    scale = max(np.linalg.norm(M, 2) ** 2, 1.0) * max(np.linalg.norm(r.D, 2), 1.0)
    # rounding of a ~10x10 Hermitian eigenvalue problem: ~1e-13 relative
    assert mu.lmi_max_eig(M, r.upper, r.D, r.G, r.D_out) <= 1e-11 * scale
    assert np.all(np.linalg.eigvalsh(r.D) > 0) and np.all(np.linalg.eigvalsh(r.D_out) > 0)
    assert r.lower <= r.upper * (1 + RTOL)
    if r.delta is None:
        assert r.lower == 0
        return
    MD = M @ r.delta
    smin = np.linalg.svd(np.eye(MD.shape[0]) - MD, compute_uv=False)[-1]
    assert smin <= 1e-9 * (1 + np.linalg.norm(MD, 2))  # det(I - M Delta) = 0
    struct = mu.parse_blocks(blocks, M.shape)
    r0 = c0 = 0
    norms = []
    off_block = r.delta.copy()
    for b in struct.blocks:
        blk = r.delta[r0:r0 + b.rows, c0:c0 + b.cols]
        off_block[r0:r0 + b.rows, c0:c0 + b.cols] = 0
        if b.kind != "full":
            assert np.allclose(blk, blk[0, 0] * np.eye(b.rows), atol=1e-12)
        if b.kind == "real":
            assert abs(blk[0, 0].imag) <= 1e-12
        norms.append(np.linalg.norm(blk, 2))
        r0, c0 = r0 + b.rows, c0 + b.cols
    assert np.all(off_block == 0)
    assert np.isclose(max(norms), 1 / r.lower, rtol=1e-9)


def test_full_block_is_sigma_max():
    M = _complex(np.random.default_rng(1), (4, 4))
    r = mu.bounds(M, [(4, 4)])
    s = np.linalg.norm(M, 2)
    assert np.isclose(r.upper, s, rtol=RTOL) and np.isclose(r.lower, s, rtol=RTOL)
    _check_certificates(M, [(4, 4)], r)


def test_nonsquare_full_block_is_sigma_max():
    M = _complex(np.random.default_rng(2), (2, 3))  # Delta is 3 x 2 -> M is 2 x 3
    r = mu.bounds(M, [(3, 2)])
    assert np.isclose(r.upper, np.linalg.norm(M, 2), rtol=RTOL)
    assert np.isclose(r.lower, np.linalg.norm(M, 2), rtol=RTOL)
    _check_certificates(M, [(3, 2)], r)


def test_repeated_complex_scalar_is_spectral_radius():
    M = _complex(np.random.default_rng(3), (4, 4))
    r = mu.bounds(M, [(4, 0)])
    rho = np.abs(np.linalg.eigvals(M)).max()
    # the LMI works with D >= 1e-9 I after trace normalization: 1e-5 covers it
    assert np.isclose(r.upper, rho, rtol=1e-5) and np.isclose(r.lower, rho, rtol=RTOL)
    _check_certificates(M, [(4, 0)], r)


def test_real_rank_one_is_sum_abs():
    rng = np.random.default_rng(4)
    a, b = rng.standard_normal(5), rng.standard_normal(5)
    blocks = [(-1, 0)] * 5
    r = mu.bounds(np.outer(a, b), blocks)
    exact = np.sum(np.abs(a * b))
    assert np.isclose(r.upper, exact, rtol=RTOL) and np.isclose(r.lower, exact, rtol=RTOL)
    assert np.allclose(r.delta.imag, 0)
    _check_certificates(np.outer(a, b), blocks, r)


def _brute_force_two_scalars(M, complex_second):
    """mu for diag(delta1 real, delta2) on a 2x2 M by a fine grid over delta1.

    det(I - M diag(d1, d2)) = 0 is linear in d2: d2 = (1 - m11 d1) / (m22 - det(M) d1).
    For a real second block d2 must come out real, which holds for real M.
    """
    d1 = np.linspace(-20, 20, 400001)
    d2 = (1 - M[0, 0] * d1) / (M[1, 1] - np.linalg.det(M) * d1)
    if not complex_second:
        d2 = d2.real
    return 1 / np.min(np.maximum(np.abs(d1), np.abs(d2)))


def test_two_real_scalars_against_brute_force():
    M = np.array([[0.5, -1.2], [0.8, 0.3]])
    blocks = [(-1, 0), (-1, 0)]
    r = mu.bounds(M, blocks)
    exact = _brute_force_two_scalars(M, complex_second=False)
    # grid step 1e-4 on delta1 of size ~1: exact value known to ~1e-4 relative
    assert r.lower <= exact * (1 + 1e-4) <= r.upper * (1 + 2e-4)
    assert np.isclose(r.lower, exact, rtol=1e-4)
    _check_certificates(M, blocks, r)


def test_real_plus_complex_against_brute_force():
    M = np.array([[1.0 + 0.5j, -0.7], [0.4j, 0.6 - 0.2j]])
    blocks = [(-1, 0), (1, 1)]
    r = mu.bounds(M, blocks)
    exact = _brute_force_two_scalars(M, complex_second=True)
    assert r.lower <= exact * (1 + 1e-4) <= r.upper * (1 + 2e-4)
    assert np.isclose(r.lower, exact, rtol=1e-4)
    _check_certificates(M, blocks, r)


def test_purely_real_structure_on_complex_matrix_can_be_zero():
    # one real scalar facing a non-real number: no real delta makes 1 - m delta = 0
    r = mu.bounds(np.array([[1j]]), [(-1, 0)])
    assert r.lower == 0 and r.delta is None
    assert r.upper <= 1e-6  # mixed-mu upper bound -> 0 as G grows


def test_zero_matrix():
    r = mu.bounds(np.zeros((3, 3)), [(-1, 0), (2, 2)])
    assert r.upper == 0 and r.lower == 0


STRUCTURES = [
    [(-1, 0), (-1, 0), (1, 1), (1, 1)],
    [(-1, 0), (1, 0), (2, 2)],
    [(-2, 0), (1, 1), (1, 2)],
    [(2, 0), (-1, 1), (1, 1)],
    [(1, 1), (1, 1), (1, 1)],
    [(-1, 0)] * 3,
]


@pytest.mark.parametrize("blocks", STRUCTURES)
@pytest.mark.parametrize("seed", [0, 1])
def test_random_bounds_are_ordered_and_certified(blocks, seed):
    struct = mu.parse_blocks(blocks)
    M = _complex(np.random.default_rng(10 + seed), (struct.n_rows, struct.n_cols))
    r = mu.bounds(M, blocks)
    _check_certificates(M, blocks, r)
    # mu of a structure lies between the all-real... and the complex full-block bound
    assert r.upper <= np.linalg.norm(M, 2) * (1 + RTOL)


def test_frequency_response_array_gives_arrays():
    rng = np.random.default_rng(5)
    F = _complex(rng, (3, 3, 3))
    blocks = [(-1, 0), (1, 1), (1, 1)]
    r = mu.bounds(F, blocks)
    assert r.upper.shape == (3,) and len(r.D) == 3
    for k in range(3):
        single = mu.bounds(F[k], blocks, polish=False)
        assert np.isclose(r.upper[k], single.upper, rtol=RTOL)


@pytest.mark.parametrize("blocks, shape, fragment", [
    ([(2, 2)], (3, 3), "(2, 2)"),
    ([(0, 1)], (1, 1), "not allowed"),
    ([(-2, 1)], (2, 2), "not allowed"),
    ([(1.5, 1)], (1, 1), "integers"),
    ([], (1, 1), "empty"),
    ([(-1, 0), (2, 3)], (3, 3), "(4, 3)"),
])
def test_bad_block_structures_raise(blocks, shape, fragment):
    with pytest.raises(SymsuspError, match="blocks") as err:
        mu.bounds(np.ones(shape), blocks)
    assert fragment in str(err.value)


def test_bad_matrix_raises():
    with pytest.raises(SymsuspError, match="M"):
        mu.bounds(np.ones(3), [(3, 3)])
    with pytest.raises(SymsuspError, match="inf or nan"):
        mu.bounds(np.array([[np.nan]]), [(1, 1)])


def test_sweep_finds_resonance_peak():
    # lightly damped mode wn = 2 rad/s, zeta = 0.05: |G| peaks at wn sqrt(1 - 2 zeta^2)
    wn, zeta = 2.0, 0.05
    sys = control.ss(control.tf([wn ** 2], [1, 2 * zeta * wn, wn ** 2]))
    omega = np.logspace(-1, 1, 40)
    res = mu.sweep(sys, [(1, 1)], omega)
    w_peak = wn * np.sqrt(1 - 2 * zeta ** 2)
    peak = 1 / (2 * zeta * np.sqrt(1 - zeta ** 2))
    # 8 golden-section points shrink the bracket (two grid steps, 25%) to ~1%;
    # |G| is flat to first order at the peak, so the value is good to ~1e-4
    assert abs(res.peak_frequency - w_peak) / w_peak < 0.01
    assert np.isclose(res.peak_upper, peak, rtol=1e-3)
    assert res.peak_lower <= res.peak_upper * (1 + RTOL)
    assert np.all(np.diff(res.omega) > 0) and res.omega.size > omega.size
    assert np.all(res.lower <= res.upper * (1 + RTOL))


def test_sweep_with_real_parameter_on_statespace():
    # M(s) = k / (s + 1) facing one real scalar: mu = |M| where M is real (s = 0) only
    sys = control.ss([[-1.0]], [[1.0]], [[3.0]], [[0.0]])
    res = mu.sweep(sys, [(-1, 0)], [0.0, 0.5, 1.0, 5.0], refine=False)
    assert np.isclose(res.upper[0], 3.0, rtol=RTOL) and np.isclose(res.lower[0], 3.0, rtol=RTOL)
    assert res.peak_frequency == 0.0


def test_sweep_rejects_bad_input():
    with pytest.raises(SymsuspError, match="omega"):
        mu.sweep(np.ones((2, 1, 1)), [(1, 1)], [])
    with pytest.raises(SymsuspError, match="does not match"):
        mu.sweep(np.ones((2, 1, 1)), [(1, 1)], [1.0, 2.0, 3.0])
    with pytest.raises(SymsuspError, match="discrete"):
        mu.sweep(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1), [(1, 1)], [1.0])


def test_sweep_lower_at_peak_only_matches_full_sweep_at_the_peak():
    import control

    sys = control.ss([[-0.2, 5.0], [-5.0, -0.2]], [[1.0, 0.0], [0.0, 1.0]],
                     [[1.0, 0.0], [0.0, 1.0]], np.zeros((2, 2)))
    omega = np.logspace(-1, 2, 40)
    blocks = [(-1, 0), (1, 0)]
    full = mu.sweep(sys, blocks, omega, lower=True)
    peak = mu.sweep(sys, blocks, omega, lower="peak")
    np.testing.assert_allclose(peak.upper, full.upper, rtol=1e-6)
    assert peak.peak_lower == pytest.approx(full.peak_lower, rel=1e-6)
    k = int(np.argmax(peak.upper))
    assert peak.lower[k] > 0 and np.count_nonzero(peak.lower) <= 3
    with pytest.raises(SymsuspError, match="lower"):
        mu.sweep(sys, blocks, omega, lower="sometimes")
    # the default is the peak only; 'all' is the same as True
    default = mu.sweep(sys, blocks, omega)
    np.testing.assert_array_equal(default.lower, peak.lower)
    np.testing.assert_array_equal(mu.sweep(sys, blocks, omega, lower="all").lower,
                                  full.lower)
    # without the peak polish the peak's lower bound is still computed (first-pass upper)
    bare = mu.sweep(sys, blocks, omega, polish_peak=False)
    assert bare.lower[k] > 0 and np.count_nonzero(bare.lower) <= 3
    assert bare.peak_lower == pytest.approx(full.peak_lower, rel=1e-6)


def test_long_sweeps_report_progress_with_an_eta(monkeypatch, caplog, capsys):
    import importlib

    sweep_module = importlib.import_module("symsusp.mu.grid")

    monkeypatch.setattr(sweep_module, "PROGRESS_SECONDS", -1.0)  # report after every point
    M = np.array([[[0.5, 0.1], [0.2, 0.3]]] * 3, dtype=complex)
    with caplog.at_level("INFO", logger="symsusp"):
        mu.sweep(M, [(1, 0), (1, 0)], np.array([1.0, 2.0, 3.0]), refine=False, lower=False)
    assert capsys.readouterr().out == ""
    assert "mu sweep: 2/3 done (now at 2 rad/s), ETA" in caplog.text


def test_lower_bound_searches_stop_once_within_reach_of_the_upper_bound(monkeypatch):
    """Given the upper bound, the local searches stop at the first that comes within
    CLOSE_ENOUGH of it (the others could gain less); without it every start runs.  On a
    rank-one real problem (mu = sum |a_i b_i|, reached by the first aligned start) the
    result is the same either way."""
    from symsusp.mu import lower
    from symsusp.mu.structure import parse_blocks

    rng = np.random.default_rng(4)
    a, b = rng.standard_normal(5), rng.standard_normal(5)
    M, blocks = np.outer(a, b), [(-1, 0)] * 5
    exact = np.sum(np.abs(a * b))
    struct = parse_blocks(blocks, M.shape)
    starts = [np.conj(b) / np.linalg.norm(b)] * 3
    calls = []
    solve = lower._solve_lower
    monkeypatch.setattr(lower, "_solve_lower", lambda *args: calls.append(1) or solve(*args))
    everything = lower._lower_bound(struct, M.astype(complex), starts)[0]
    searches = len(calls)
    calls.clear()
    early = lower._lower_bound(struct, M.astype(complex), starts, upper=exact)[0]
    # every start: the principal vector and the 3 given, aligned two ways, the 5
    # single-block Deltas and 2 random vectors
    assert searches == 2 * (1 + 3) + 5 + 2 and len(calls) == 1
    assert early == pytest.approx(exact, rel=1e-9) and everything == pytest.approx(exact,
                                                                                  rel=1e-9)


def test_sweep_without_polish_keeps_the_grid_upper_bound_at_the_peak():
    """lower='peak' with polish_peak=False: the peak's lower bound is computed, and the
    upper bounds are those of the grid pass (or tighter ones) -- never looser than with
    lower=False."""
    sys = control.ss([[-0.2, 5.0], [-5.0, -0.2]], [[1.0, 0.0], [0.0, 1.0]],
                     [[1.0, 0.0], [0.0, 1.0]], np.zeros((2, 2)))
    omega = np.logspace(-1, 2, 40)
    blocks = [(-1, 0), (1, 0)]
    grid = mu.sweep(sys, blocks, omega, refine=False, polish_peak=False, lower=False)
    peak = mu.sweep(sys, blocks, omega, refine=False, polish_peak=False)
    assert np.all(peak.upper <= grid.upper)
    assert np.count_nonzero(peak.upper != grid.upper) <= 3
    k = int(np.argmax(peak.upper))
    assert 0 < peak.lower[k] <= peak.upper[k]
