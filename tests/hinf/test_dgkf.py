"""Our own DGKF test and central controller (symsusp.hinf.dgkf), and synthesize's use of them
where SB10AD's answers are wrong (the near-full-information reproducer)."""

import math

import control
import numpy as np
import pytest
import slycot

from symsusp import hinf
from symsusp.hinf.assumptions import blocks
from symsusp.hinf.dgkf import central_controller, dgkf_test
from tests.numerics.test_hinf import dgkf_gamma, random_plant, scalar_plant

TOL = 1e-3  # synthesize's default gamma_tol


def near_full_information_plant():
    """The near-full-information reproducer: x' = -x + w1 + u, z = [x; u], y = [x + .01 w2; w1 + .01 w3]."""
    return control.ss([[-1.]], [[1, 0, 0, 1.]], [[1.], [0], [1], [0]],
                      [[0, 0, 0, 0], [0, 0, 0, 1.], [0, .01, 0, 0], [1., 0, .01, 0]])


def test_reproducer_1_bracket_is_consistent_and_meets_gamma_tol():
    P = near_full_information_plant()
    g_opt = 1 / math.sqrt(2)
    # independent upper bound: the static K = [-1, 0] achieves exactly 1/sqrt(2)
    cl = P.lft(control.ss([], [], [], [[-1.0, 0.0]]), 1, 2)
    assert np.all(np.linalg.eigvals(cl.A).real < 0)
    assert float(control.linfnorm(cl)[0]) == pytest.approx(g_opt, rel=1e-12)
    r = hinf.synthesize(P, 2, 1)
    # gamma is an achieved (measured) norm, so >= gamma_opt up to the norm's 1e-9 accuracy
    assert g_opt * (1 - 1e-9) <= r.gamma <= g_opt * (1 + TOL) * (1 + 1e-8)
    assert r.gamma_lower <= g_opt * (1 + 1e-9)
    assert 0 < r.gamma_lower <= r.gamma <= r.gamma_lower * (1 + TOL) * (1 + 1e-8)
    assert float(control.linfnorm(P.lft(r.K, 1, 2))[0]) <= r.gamma
    # the failure: SB10AD calls gamma = 10 infeasible; if this slycot still does,
    # the bracket above was reached through our own test and controller
    try:
        slycot.sb10ad(1, 4, 4, 1, 2, 10.0, P.A, P.B, P.C, P.D, job=4)
        sb10ad_wrong = False
    except slycot.exceptions.SlycotArithmeticError:
        sb10ad_wrong = True
    if sb10ad_wrong:
        assert any(why.startswith("DGKF central controller")
                   for _, why in r.diagnostics.reasons)
        assert any("confirmed by DGKF" in why for _, why in r.diagnostics.reasons)


@pytest.mark.parametrize("coeffs", [(1, 1, 1, 1, 1), (-1, 1, 1, 1, 1), (2, 0.5, 1, 3, 1),
                                    (-0.3, 2, 0.7, 1, 0.4)])
def test_dgkf_test_against_scalar_closed_form(coeffs):
    # the scalar closed form (test_hinf.dgkf_gamma) solves the Riccati quadratics by hand
    g_opt = dgkf_gamma(*coeffs)
    b = blocks(scalar_plant(*coeffs), 1, 1)
    assert dgkf_test(b, g_opt * (1 + 1e-4)).status == "feasible"
    assert dgkf_test(b, g_opt * (1 - 1e-4)).status == "infeasible"


@pytest.mark.parametrize("seed", range(6))
def test_central_controller_is_certified_on_random_plants(seed):
    # generic plants with D11 != 0, non-normalised D12/D21 and (odd seeds) D22 != 0
    P = random_plant(seed, n=4, nw=2, nz=2, nu=1, ny=1, d22=seed % 2 == 1)
    r = hinf.synthesize(P, 1, 1)
    b = blocks(P, 1, 1)
    for factor in (1.01, 1.5, 10.0):
        gamma = r.gamma * factor
        K = central_controller(b, gamma)
        assert K is not None
        cl = P.lft(K, 1, 1)
        assert np.all(np.linalg.eigvals(cl.A).real < 0)
        # the central controller achieves a norm below gamma (independent AB13DD measure)
        assert float(control.linfnorm(cl)[0]) < gamma
    # below the certified bracket's low end the conditions fail
    assert dgkf_test(b, r.gamma_lower * (1 - 1e-3)).status == "infeasible"


def test_dgkf_feasibility_agrees_with_synthesis_bracket_on_multi_io_plant():
    P = random_plant(3, n=3, nw=3, nz=3, nu=2, ny=2, d22=True)
    r = hinf.synthesize(P, 2, 2, gamma_tol=1e-4)
    b = blocks(P, 2, 2)
    assert dgkf_test(b, r.gamma * (1 + 1e-3)).status == "feasible"
    assert dgkf_test(b, r.gamma_lower * (1 - 1e-3)).status == "infeasible"
    K = central_controller(b, r.gamma * 1.01)
    c = hinf.certify(P, K, 2, 2)
    assert c.stable and c.gamma < r.gamma * 1.01
