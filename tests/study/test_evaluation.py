"""Evaluation engine: time-domain statistics against Lyapunov predictions, per-cent change,
tables, seeds and the frequency-domain helpers."""

import json
import math

import control
import numpy as np
import pytest
import scipy.linalg

from symsusp import SymsuspError, VehicleParams, names, plant
from symsusp.sim import SAMPLE_TIME
from symsusp.sim.linear import SimulationResult, _discrete_road_generator, stationary_rms, zoh_matrices
from symsusp.sim.roads import default_speed, road_filter
from symsusp.study import evaluation

DT = SAMPLE_TIME


def _augmented(sys, road, params):
    """Discrete (At, Ct, Q) of plant + road generator, exactly as stationary_rms builds it."""
    f = road_filter(road)
    delay = (params.l_f + params.l_r) / default_speed(road)
    Ag, Bg, Cg, var_v = _discrete_road_generator(f, delay, DT, "exact")
    A, B = zoh_matrices(sys.A, sys.B, DT)
    cols = [list(sys.input_labels).index(h) for h in names.DISTURBANCES]
    n, ng = sys.nstates, Ag.shape[0]
    At = np.block([[A, B[:, cols] @ Cg], [np.zeros((ng, n)), Ag]])
    Ct = np.hstack([np.asarray(sys.C), np.asarray(sys.D)[:, cols] @ Cg])
    Bt = np.vstack([np.zeros((n, 1)), Bg])
    return At, Ct, var_v * Bt @ Bt.T


def _mean_square_prediction(sys, road, params, N, max_lag=4000):
    """Expected sample mean square of every output over N samples from rest, and its std.

    Expected value: the mean of C P_k C' over k < N, P_k = P - A^k P A'^k (the run starts
    at rest, so this includes the start-up transient); sum_k A^k P A'^k = S solves
    S = A S A' + P (the tail beyond N is ~ e^{-N dt * decay rate}, negligible).
    Std (stationary Gaussian process): Var(mean x^2) = (2/N^2) sum_{|k|<N} (N - |k|)
    R(k)^2 with R(k) = C A^k P C'.
    """
    At, Ct, Q = _augmented(sys, road, params)
    P_inf = scipy.linalg.solve_discrete_lyapunov(At, Q)
    S = scipy.linalg.solve_discrete_lyapunov(At, P_inf)
    expected = np.einsum("ij,jk,ik->i", Ct, P_inf - S / N, Ct)
    R = []
    M = P_inf @ Ct.T  # A^k P C'
    for _ in range(max_lag):
        R.append(np.einsum("ij,ji->i", Ct, M))
        M = At @ M
    R = np.array(R)
    k = np.arange(max_lag)[:, None]
    weights = np.where(k == 0, 1.0, 2.0) * (N - k)
    var = 2.0 / N**2 * np.sum(weights * R**2, axis=0)
    return expected, np.sqrt(var)


def test_passive_60s_rms_meets_the_lyapunov_prediction():
    params = VehicleParams()
    P = plant("passive", params)
    res = evaluation.run_road(P, "passive", "smooth", duration=60.0, seed=0, params=params)
    data = evaluation.evaluate({"passive": {"smooth": res}}, params=params)
    N = len(res.t)
    expected, std = _mean_square_prediction(P, "smooth", params, N)
    stationary = stationary_rms(P, "smooth", params=params, dt=DT)
    for i, name in enumerate(P.output_labels):
        if name not in [q.name for q in evaluation.quantities("passive")]:
            continue
        measured = data["metrics"]["passive"]["smooth"]["quantities"][name]["rms"] ** 2
        # 4 standard deviations of the sample mean square of this very process: a false
        # alarm has probability < 1e-4 per quantity (6 quantities).
        assert abs(measured - expected[i]) < 4 * std[i], name
        # the band is not vacuous: one 60 s run pins the mean square to < 50 % (RMS ~ 20 %)
        assert 4 * std[i] < 0.5 * stationary[name] ** 2
        # the start-up transient lowers the 60 s mean square by < 2 %
        assert abs(expected[i] / stationary[name] ** 2 - 1) < 0.02


def test_passive_rms_over_ten_seeds_meets_the_lyapunov_prediction_tightly():
    params = VehicleParams()
    P = plant("passive", params)
    seeds = range(10)
    runs = [evaluation.run_road(P, "passive", "rough", duration=60.0, seed=s, params=params)
            for s in seeds]
    expected, std = _mean_square_prediction(P, "rough", params, len(runs[0].t))
    for i, name in enumerate(P.output_labels[:6]):
        mean_square = np.mean([np.mean(r[name] ** 2) for r in runs])
        # independent seeds: the std of the average is std / sqrt(10); 4 sigma
        assert abs(mean_square - expected[i]) < 4 * std[i] / math.sqrt(len(seeds)), name


def _fake(model, scale, n=4096, dt=DT):
    t = np.arange(n) * dt
    base = np.sin(2 * np.pi * 2.0 * t)
    out = {q.name: scale * base for q in evaluation.quantities(model)}
    if model != "passive":
        out.update({"act_force_f": 100 * base, "act_force_r": 100 * base,
                    "act_speed_f": base, "act_speed_r": base})
    return SimulationResult(t, out)


def test_percent_change_is_against_passive_per_quantity_and_stat():
    results = {"passive": {"smooth": _fake("passive", 1.0)},
               "full-active": {"smooth": _fake("full-active", 0.5)}}
    data = evaluation.evaluate(results)
    pct = data["metrics"]["full-active"]["smooth"]["percent_vs_passive"]
    assert set(pct) == {q.name for q in evaluation.quantities("passive")}  # no cmd_*
    for q in pct:
        assert pct[q]["rms"] == pytest.approx(-50.0, abs=1e-9)
        assert pct[q]["peak"] == pytest.approx(-50.0, abs=1e-9)
        assert pct[q]["psd_max"] == pytest.approx(-75.0, abs=1e-9)  # power scales with 0.5^2
    # Wk weighting is linear: weighted RMS halves as well; VDV too (fourth root of ^4)
    assert pct["heave_acc"]["wk_rms"] == pytest.approx(-50.0, abs=1e-9)
    assert pct["heave_acc"]["vdv"] == pytest.approx(-50.0, abs=1e-9)
    assert data["metrics"]["passive"]["smooth"]["percent_vs_passive"]["tyre_f"]["rms"] == 0.0
    json.dumps(data, allow_nan=False)  # JSON-serializable


def test_evaluate_metrics_values_and_effort():
    res = _fake("slow-active", 2.0)
    data = evaluation.evaluate({"slow-active": {"rough": res}})
    m = data["metrics"]["slow-active"]["rough"]
    assert m["quantities"]["heave_acc"]["rms"] == pytest.approx(2 / math.sqrt(2), rel=1e-3)
    assert m["quantities"]["heave_acc"]["peak"] == pytest.approx(2.0, rel=1e-3)
    # Welch bin spacing 1/(4096 dt) = 0.098 Hz: the peak bin is within one bin of 2 Hz
    assert abs(m["quantities"]["pitch_acc"]["psd_max_freq"] - 2.0) < 0.1
    assert m["effort"]["cmd_unit"] == "m"
    assert m["effort"]["f"]["power_mean_positive"] == pytest.approx(100 * 0.5, rel=1e-3)
    assert m["percent_vs_passive"] == {}  # no passive run
    assert list(m["quantities"]) == list(evaluation.QUANTITY_ORDER)


def test_tables_have_every_road_quantity_and_model():
    roads = ["smooth", "bump"]
    results = {m: {r: _fake(m, s) for r in roads}
               for m, s in (("passive", 1.0), ("slow-active", 0.8), ("full-active", 0.6))}
    data = evaluation.evaluate(results)
    for q in evaluation.QUANTITY_ORDER:
        for stat in ("rms", "psd_max"):
            t = evaluation.table(data, q, stat)
            assert [r[0] for r in t.rows] == roads
            expected = ["road"] + [m for m in evaluation.MODEL_ORDER if m in results
                                   and not (q.startswith("cmd_") and m == "passive")]
            assert t.header == expected
            assert all(isinstance(c, float) for r in t.rows for c in r[1:])
            text = evaluation.format_table(t)
            assert text.count("\n") == len(roads) + 2
            assert evaluation.markdown_table(t).count("| smooth |") == 1
    pt = evaluation.percent_table(data, "heave_acc", "rms")
    assert pt.rows[0][1:] == pytest.approx([-20.0, -40.0])
    et = evaluation.effort_table(data, "force_rms")
    assert len(et.rows) == 2 * len(roads) and et.header[-1] == "full-active/slow-active"
    assert et.rows[0][-1] == pytest.approx(1.0)  # both have the same fake force
    with pytest.raises(SymsuspError, match="valid"):
        evaluation.table(data, "heave_acc", "mean")


def test_noise_seed_is_deterministic_and_differs_from_the_road_seed():
    assert evaluation.noise_seed(0) == evaluation.noise_seed(0)
    assert evaluation.noise_seed(0) != evaluation.noise_seed(1)
    assert all(evaluation.noise_seed(s) != s for s in range(20))


def test_closed_loop_gets_noise_and_passive_only_the_road():
    # a tiny stand-in closed loop: one state driven by the road and a travel-noise input
    loop = control.ss([[-10.0]], [[1.0, 1.0, 5.0]], [[1.0]], [[0.0, 0.0, 0.0]],
                      inputs=["h_f", "h_r", "noise_y_travel_f"], outputs=["travel_f"])
    quiet = evaluation.run_road(loop, "slow-active", "smooth", duration=2.0, noise=False)
    noisy = evaluation.run_road(loop, "slow-active", "smooth", duration=2.0, seed=0)
    again = evaluation.run_road(loop, "slow-active", "smooth", duration=2.0, seed=0)
    assert not np.allclose(quiet["travel_f"], noisy["travel_f"])
    assert np.array_equal(noisy["travel_f"], again["travel_f"])
    passive = evaluation.run_road(plant("passive"), "passive", "smooth", duration=2.0)
    assert "heave_acc" in passive
    with pytest.raises(SymsuspError, match="seed"):
        evaluation.run_road(loop, "slow-active", "smooth", duration=2.0, seed=-1)


def test_check_roads():
    assert evaluation.check_roads(None) == ["smooth", "rough", "bump"]
    assert len(evaluation.check_roads(["all"])) == 11
    assert evaluation.check_roads(["rough", "rough", "iso-C"]) == ["rough", "iso-C"]
    with pytest.raises(SymsuspError, match="valid: smooth, rough, bump"):
        evaluation.check_roads(["bumpy"])


def test_singular_values_match_python_control():
    G = control.ss([[-1.0, 2.0], [0.0, -3.0]], [[1.0, 0.0], [0.5, 1.0]],
                   [[1.0, 0.0], [1.0, 1.0]], [[0.0, 0.1], [0.0, 0.0]],
                   inputs=["h_f", "h_r"], outputs=["heave_acc", "tyre_f"])
    omega = np.array([0.1, 1.0, 10.0])
    sv = evaluation.singular_values(G, omega=omega)
    resp = control.frequency_response(G, omega)
    for out in ["tyre_f", "heave_acc"]:
        row = G.output_labels.index(out)
        ref = [np.linalg.svd(resp.frdata[row:row + 1, :, k], compute_uv=False)[0]
               for k in range(3)]
        assert sv["sigma"][out] == pytest.approx(ref, rel=1e-10)
    with pytest.raises(SymsuspError, match="no output"):
        evaluation.singular_values(G, outputs=["travel_f"])


def test_command_spectrum_fraction_above_the_lpf_cutoff():
    params = VehicleParams()
    t = np.arange(2**15) * DT
    slow = np.sin(2 * np.pi * 0.3 * t)
    fast = np.sin(2 * np.pi * 5.0 * t)
    res = SimulationResult(t, {"cmd_f": slow, "cmd_r": fast})
    spec = evaluation.command_spectrum_vs_lpf(res, params)
    assert spec["cutoff_hz"]["f"] == pytest.approx(5.8 / (2 * np.pi))
    # Hann leakage puts < 1 % of a 0.3 Hz tone's power beyond 0.92 Hz (6 bins away)
    assert spec["fraction_above_cutoff"]["f"] < 0.01
    assert spec["fraction_above_cutoff"]["r"] > 0.99
    lpf5 = abs(evaluation.lpf_response([2 * np.pi * 5.0], params)[0]) ** 2
    # the tone's power is spread over ~4 Hann bins around 5 Hz where |LPF|^2 varies ~3 %
    assert spec["fraction_passed"]["r"] == pytest.approx(lpf5, rel=0.05)
    assert abs(evaluation.lpf_response([0.0], params)[0]) == pytest.approx(1.0)


def test_quantities_in_thesis_order_with_units():
    qs = evaluation.quantities("full-active")
    assert [q.name for q in qs] == list(evaluation.QUANTITY_ORDER)
    assert qs[0].axis_label == "heave acceleration [m/s²]"
    assert qs[-1].unit == "N" and evaluation.quantities("slow-active")[-1].unit == "m"
    assert qs[0].psd_unit == "(m/s²)²/Hz" and qs[2].psd_unit == "m²/Hz"
