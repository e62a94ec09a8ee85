"""``symsusp simulate`` and ``symsusp synthesize``: smoke tests on short runs."""

import json

import pytest

from symsusp import cli
from symsusp.study import designs as design
from symsusp.study import evaluation


@pytest.mark.slow
def test_simulate_passive_json_and_plots(tmp_path, capsys):
    out = tmp_path / "sim"
    code = cli.main(["simulate", "--model", "passive", "--road", "bump", "--duration", "3",
                     "--json", "--out", str(out)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)  # stdout is only JSON
    assert doc["roads"] == ["bump"] and doc["model"] == "passive" and doc["design"] is None
    q = doc["metrics"]["bump"]["quantities"]
    assert list(q) == [x.name for x in evaluation.quantities("passive")]
    # the bump is a transient: statistics over its event window, no PSD maximum
    assert set(q["tyre_f"]) == {"rms", "peak", "settling_time"}
    assert {"wk_rms", "vdv"} <= set(q["heave_acc"])
    assert doc["metrics"]["bump"]["event"]["window_s"] == evaluation.BUMP_WINDOW
    titles = [t["title"] for t in doc["tables"]]
    assert any(t.startswith("passive: bump (0.03 m, 0.25 s long, at 10 m/s; statistics over "
                            "0 to 5 s") for t in titles)
    for name in ("passive_timeseries_bump", "passive_psd_bump"):
        for ext in (".png", ".svg"):
            assert (out / (name + ext)).stat().st_size > 1000
    assert sorted(doc["figures"]) == sorted(str(p) for p in out.iterdir())


def test_simulate_active_text_has_effort_rows(tmp_path, capsys):
    code = cli.main(["simulate", "--model", "slow-active", "--road", "smooth", "--road",
                     "rough", "--duration", "4", "--no-plots", "--out", str(tmp_path)])
    assert code == 0
    text = capsys.readouterr().out
    assert "slow-active: actuator effort" in text
    assert "smooth (front)" in text and "rough (rear)" in text
    assert "spring force k_b·u' RMS [N]" in text
    for label in ("heave acceleration", "pitch acceleration", "front suspension travel",
                  "rear suspension travel", "front tyre compression", "rear tyre compression"):
        assert f"slow-active: {label}" in text
    assert not any(tmp_path.iterdir())  # --no-plots


@pytest.mark.parametrize("argv, words", [
    (["simulate", "--road", "bumpy"], "invalid choice: 'bumpy' (choose from 'smooth', 'rough'"),
    (["simulate", "--model", "bogus-car"], "invalid choice: 'bogus-car'"),
    (["simulate", "--duration", "-1"], "argument --duration: -1 is not allowed"),
    (["simulate", "--duration", "1e6"], "argument --duration: 1e6 is not allowed"),
    (["simulate", "--seed", "-3"], "argument --seed: -3 is not allowed"),
    (["synthesize", "--model", "passive"],
     "invalid choice: 'passive' (choose from 'slow-active', 'full-active', "
     "'full-active-ideal', 'quarter-car-active', 'full-car-active')"),
    (["synthesize", "--save", "x.json"], "--save stores a tuned record"),
])
def test_bad_arguments_are_clear_errors(argv, words, capsys, tmp_path):
    assert cli.main(argv + ["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


@pytest.mark.slow
def test_synthesize_json_tables_and_figures(tmp_path, capsys):
    out = tmp_path / "syn"
    code = cli.main(["synthesize", "--model", "full-active", "--duration", "3", "--json",
                     "--out", str(out)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    d = doc["design"]
    assert d["model"] == "full-active"
    assert d["gamma_lower"] <= d["gamma"] and d["closed_loop_norm"] <= d["gamma"] * (1 + 1e-9)
    assert d["controller_order"] > 0 and d["synthesis_time_s"] > 0
    assert set(doc["metrics"]) == {"passive", "slow-active", "full-active"}
    assert set(doc["metrics"]["full-active"]) == {"smooth", "rough", "bump"}
    pct = doc["metrics"]["slow-active"]["rough"]["percent_vs_passive"]
    assert set(pct) == {q.name for q in evaluation.quantities("passive")}
    titles = [t["title"] for t in doc["tables"]]
    for label in ("heave acceleration", "front actuator command", "rear actuator command"):
        assert any(t.startswith(f"{label}: RMS [") for t in titles)
        assert any(t.startswith(f"{label}: PSD max [") for t in titles)
    assert any("change vs passive" in t for t in titles)
    assert sum(t.startswith("actuator effort:") for t in titles) == len(evaluation.EFFORT_MEASURES)
    frac = doc["slow_active_command"]["fraction_above_cutoff"]["rough"]
    assert 0.0 <= frac["f"] <= 1.0
    for name in ("sigma", "command_spectrum_rough", "timeseries_bump", "psd_smooth"):
        assert (out / f"{name}.png").exists() and (out / f"{name}.svg").exists()


def _fake_record(problem, params=None, **search):
    weights = problem.spec.as_dict() | {"effort": 12.5, "tyre": 250.0, "travel": 40.0}
    return {"model": problem.model, "weights": weights, "evaluations": 1, "chosen": {},
            "trials": []}


def test_synthesize_tune_saves_the_tuned_declaration(monkeypatch, tmp_path):
    from symsusp.cli import synthesize as cli_synthesize
    from symsusp.design import catalog, problem

    monkeypatch.setattr(design, "tune", _fake_record)
    record = cli_synthesize.retune("slow-active", None, tmp_path)
    saved = problem.load(tmp_path / "slow-active.toml")
    built_in = catalog.design("slow-active")
    # the search's gains, everything else of the built-in declaration
    assert (saved.spec.effort, saved.spec.tyre, saved.spec.travel) == (12.5, 250.0, 40.0)
    assert saved.with_gains(effort=built_in.spec.effort, tyre=built_in.spec.tyre,
                            travel=built_in.spec.travel) == built_in
    assert json.loads((tmp_path / "slow-active.search.json").read_text()) == record


def test_tune_without_save_writes_nothing(monkeypatch, tmp_path):
    from symsusp import resources
    from symsusp.cli import synthesize as cli_synthesize
    from symsusp.design import catalog

    folder = catalog.builtin_folder()
    before = resources.designs_file().read_bytes(), {p.name: p.read_bytes()
                                                     for p in folder.iterdir()}
    monkeypatch.setattr(design, "tune", _fake_record)
    assert cli_synthesize.retune("slow-active", None, None)["weights"]["effort"] == 12.5
    assert (resources.designs_file().read_bytes(),
            {p.name: p.read_bytes() for p in folder.iterdir()}) == before
