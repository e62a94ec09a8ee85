"""Singular H-infinity problems (rank-deficient D12 or D21) by epsilon-regularisation, with
the controller certified on the original plant."""

import math

import control
import numpy as np
import pytest

from symsusp import SymsuspError, hinf


def state_feedback_plant(a):
    """x' = a x + w + u, z = [x; u], y = x: full information, no noise (D21 = 0)."""
    return control.ss([[a]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0], [0, 1.0], [0, 0]],
                      inputs=["w", "u"], outputs=["z1", "z2", "y"], states=["x"])


def best_static_norm(P, gains):
    """Smallest closed-loop norm over static u = k y (python-control's lft, AB13DD)."""
    best = math.inf
    for k in gains:
        cl = P.lft(control.ss([], [], [], [[k]]), 1, 1)
        if np.all(np.linalg.eigvals(cl.A).real < 0):
            best = min(best, float(control.linfnorm(cl)[0]))
    return best


@pytest.mark.parametrize("a, infimum", [(-1.0, 1 / math.sqrt(2)), (1.0, 1.0)])
def test_state_feedback_reaches_the_infimum(a, infimum):
    # Closed forms: with u = -k x the norm is sqrt(1 + k^2)/|a - k| at w = 0, minimal at
    # k = -1/a for a = -1 (1/sqrt 2) and decreasing to 1 as k -> inf for a = 1 (infimum
    # not attained); static state feedback is optimal for this full-information problem
    P = state_feedback_plant(a)
    assert best_static_norm(P, -np.logspace(-2, 4, 300)) == pytest.approx(infimum, rel=1e-3)
    with pytest.raises(SymsuspError, match="regularize"):
        hinf.synthesize(P, 1, 1)
    gammas = []
    for eps in (1e-2, 1e-4):
        r = hinf.synthesize(P, 1, 1, regularize=eps)
        cl = P.lft(r.K, 1, 1)  # the ORIGINAL plant
        assert np.all(np.linalg.eigvals(cl.A).real < 0)
        assert float(control.linfnorm(cl)[0]) <= r.gamma
        assert r.gamma >= infimum * (1 - 1e-9) and r.gamma_lower == 0.0
        assert any("regularized" in note for note in r.diagnostics.notes)
        gammas.append(r.gamma)
    # eps -> 0 approaches the infimum: within 2 % at eps = 1e-2 (its own gamma_opt moves
    # by O(eps)), within 0.2 % at 1e-4 (measured: 1e-3 and ~2e-5 above for a = -1)
    assert gammas[0] <= infimum * 1.02 and gammas[1] <= infimum * 1.002
    assert gammas[1] <= gammas[0] * (1 + 1e-3)


def test_rank_deficient_d12_is_regularized_and_certified_on_the_original_plant():
    # no effort weight: z = x only (D12 = 0); y = x + w2
    P = control.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [1.0]], [[0, 0, 0], [0, 1.0, 0]],
                   inputs=["w1", "w2", "u"], outputs=["z", "y"])
    with pytest.raises(SymsuspError, match="D12"):
        hinf.synthesize(P, 1, 1)
    r = hinf.synthesize(P, 1, 1, regularize=1e-3)
    cl = P.lft(r.K, 1, 1)
    assert np.all(np.linalg.eigvals(cl.A).real < 0)
    measured = float(control.linfnorm(cl)[0])
    assert measured <= r.gamma <= measured * (1 + 1e-7)
    # the regularized plant's certified norm bounds the original one's from above
    bracket = [n for n in r.diagnostics.notes if "regularized" in n][0]
    assert "eps = 0.001 on D12" in bracket


def test_regularize_is_checked_and_a_regular_problem_is_unchanged():
    P = control.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                   [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    for bad in (0.0, -1.0, math.inf, True):
        with pytest.raises(SymsuspError, match="regularize"):
            hinf.synthesize(P, 1, 1, regularize=bad)
    r0, r1 = hinf.synthesize(P, 1, 1), hinf.synthesize(P, 1, 1, regularize=1e-3)
    assert r1.gamma == r0.gamma and r1.gamma_lower == r0.gamma_lower
