"""Badly scaled plants: a state similarity changes no transfer function, so it must change
neither the assumptions' verdict nor the optimal gamma."""

import control
import numpy as np
import pytest

from symsusp import SymsuspError, hinf


def coupled_plant():
    """Three states, one unstable mode (s = 0.893) reached by u and seen by y through x1;
    z = [x1 + x2 + x3; u], y = x1 + w2."""
    A = np.array([[0.5, 1.0, 1.0], [0.0, -1.0, 1.0], [1.0, 0.0, -3.0]])
    B = np.array([[1.0, 0.0, 1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])  # w1, w2, u
    C = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])  # z1, z2, y
    D = np.array([[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    return A, B, C, D


def scaled(A, B, C, D, s, dt=0):
    """The plant in the coordinates T x, T = diag(s, 1, 1/s)."""
    T = np.diag([s, 1.0, 1.0 / s])
    Ti = np.diag([1.0 / s, 1.0, s])
    return control.ss(T @ A @ Ti, T @ B, C @ Ti, D, dt)


@pytest.mark.parametrize("s", [1e3, 1e4, 1e5])
def test_state_similarity_changes_neither_the_verdict_nor_gamma(s):
    # Reproducer: after T = diag(1e4, 1, 1e-4) the PBH test on the raw data found the
    # unstable mode "not stabilizable" (defect 2.4e-12 relative; 2.4e-9 at 1e3, where it
    # said "not detectable" instead); balancing first (a diagonal similarity, verdict
    # unchanged) restores the unscaled plant's numbers
    A, B, C, D = coupled_plant()
    reference = hinf.synthesize(control.ss(A, B, C, D), 1, 1)
    P = scaled(A, B, C, D, s)
    hinf.check_assumptions(P, 1, 1)
    r = hinf.synthesize(P, 1, 1)
    # both brackets contain the same optimum: they overlap, each within gamma_tol
    assert r.gamma_lower <= reference.gamma and reference.gamma_lower <= r.gamma
    assert r.gamma == pytest.approx(reference.gamma, rel=1e-3)
    cl = P.lft(r.K, 1, 1)
    assert np.all(np.linalg.eigvals(cl.A).real < 0)
    assert float(control.linfnorm(cl)[0]) <= r.gamma


@pytest.mark.parametrize("s", [1e4])
def test_state_similarity_of_a_discrete_plant(s):
    A, B, C, D = coupled_plant()
    Pd = control.sample_system(control.ss(A, B, C, D), 0.1, "zoh")
    reference = hinf.synthesize(Pd, 1, 1)
    Ad, Bd, Cd, Dd = (np.asarray(getattr(Pd, m)) for m in "ABCD")
    r = hinf.synthesize(scaled(Ad, Bd, Cd, Dd, s, 0.1), 1, 1)
    assert r.gamma == pytest.approx(reference.gamma, rel=1e-3)
    assert r.gamma_lower <= reference.gamma and reference.gamma_lower <= r.gamma


def test_truly_unstabilizable_mode_still_refused_after_balancing():
    # the same plant with u cut off from the unstable mode's chain (B2 = 0 except on x3,
    # and x3 not feeding x1, x2): not stabilizable, whatever the scaling
    A, B, C, D = coupled_plant()
    A = A.copy()
    A[0, 2] = A[1, 2] = 0.0
    B = B.copy()
    B[:, 2] = [0.0, 0.0, 1.0]
    for s in (1.0, 1e4):
        with pytest.raises(SymsuspError, match=r"\(A, B2\) is not stabilizable: the mode at "
                                               r"s = 0\.5\+0j"):
            hinf.check_assumptions(scaled(A, B, C, D, s), 1, 1)


def test_near_miss_is_worded_as_possibly_ill_conditioned():
    # u reaches the unstable mode through a coupling of 1e-11: numerically not
    # stabilizable (defect ~1e-11, above clear rounding), so the message says that the
    # plant may be ill-conditioned rather than asserting the property
    A, B, C, D = coupled_plant()
    A = A.copy()
    A[0, 2], A[1, 2] = 1e-11, 0.0
    B = B.copy()
    B[:, 2] = [0.0, 0.0, 1.0]
    with pytest.raises(SymsuspError, match="to working precision, or the plant is "
                                           "ill-conditioned"):
        hinf.check_assumptions(control.ss(A, B, C, D), 1, 1)
