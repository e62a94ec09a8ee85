"""``transfer_matrices``: the modal evaluation of large loops against the direct solve."""

from __future__ import annotations

import numpy as np

from symsusp.sim import stationary


def _direct(A, B, C, D, s):
    n = A.shape[0]
    return np.stack([C @ np.linalg.solve(si * np.eye(n) - A, B) + D for si in s])


def _stable(n, rng):
    # a random stable matrix with well separated, lightly damped and real poles
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    T = np.diag(-rng.uniform(0.05, 50.0, n)) + np.triu(rng.standard_normal((n, n)), 1) * 0.3
    return Q @ T @ Q.T


def test_large_system_modal_form_matches_the_direct_solve():
    rng = np.random.default_rng(3)
    n = stationary.MODAL_MIN_STATES + 16
    A = _stable(n, rng)
    B, C, D = rng.standard_normal((n, 3)), rng.standard_normal((4, n)), rng.standard_normal((4, 3))
    s = 1j * np.logspace(-2, 3, 300)
    stationary._MODAL.clear()
    G = stationary.transfer_matrices(A, B, C, D, s)
    assert stationary._MODAL, "the modal path was not taken"
    ref = _direct(A, B, C, D, s)
    # the solve is accurate to ~1e-14 of the largest entry; the modal form is accepted at 1e-10
    assert np.abs(G - ref).max() <= 1e-10 * np.abs(ref).max()


def test_defective_matrix_falls_back_to_the_direct_solve():
    n = stationary.MODAL_MIN_STATES + 4
    A = -np.eye(n) + np.diag(np.ones(n - 1), 1)  # one Jordan block: V is singular
    B, C, D = np.ones((n, 1)), np.ones((1, n)), np.zeros((1, 1))
    s = 1j * np.linspace(0.0, 10.0, 50)
    stationary._MODAL.clear()
    G = stationary.transfer_matrices(A, B, C, D, s)
    assert list(stationary._MODAL.values()) == [None], "the modal form was not refused"
    ref = _direct(A, B, C, D, s)
    assert np.abs(G - ref).max() <= 1e-12 * np.abs(ref).max()
