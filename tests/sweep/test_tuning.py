"""The default designs' tuning from the committed spec, on the sweep engine."""

import json

import pytest

import symsusp
from symsusp import resources
from symsusp.errors import SymsuspError
from symsusp.study import designs
from symsusp.sweep import tuning


def test_committed_spec_declares_how_every_stored_design_was_searched():
    stored = json.loads(resources.designs_file().read_text())["designs"]
    spec = tuning.load_spec()
    assert sorted(spec) == sorted(stored)
    for name, record in stored.items():
        entry = spec[name]
        assert entry["model"] == record.get("model", name)
        assert entry["start_log10"] == record["start_log10"]
        assert entry["steps"] == record["steps"]
        assert entry["fixed"] == record.get("fixed", {})
    for name, (model, fixed) in designs.VARIANTS.items():
        assert (spec[name]["model"], spec[name]["fixed"]) == (model, fixed)


def test_a_stored_design_is_reproduced_from_the_spec():
    """The stored full-active choice, re-evaluated as one trial of the committed search."""
    record = designs.load_designs()["full-active"]["record"]
    entry = tuning.entry_for("full-active")
    car = symsusp.model(entry["model"])
    params = car.default_params()
    trial = designs.trial(car.name, str(car.folder), designs.params_state(params),
                          entry["fixed"], tuple(record["chosen"]["log10"]),
                          designs._reference_rms(car, params))
    # designs.json keeps 12 digits; the last few move with the BLAS build and threads
    # (seen: 1e-7 relative on the objective), far below the 1e-2 search tolerance
    for key in ("gamma", "objective", "violation"):
        assert trial[key] == pytest.approx(record["chosen"][key], rel=1e-6, abs=1e-12)
    assert trial["weights"] == pytest.approx(record["weights"], rel=1e-9) or \
        all(trial["weights"][k] == pytest.approx(v, rel=1e-9) if isinstance(v, float)
            else trial["weights"][k] == v for k, v in record["weights"].items())


def test_bad_tuning_spec_fields(tmp_path):
    bad = tmp_path / "t.toml"
    bad.write_text('[designs.x]\nmodel = "full-active"\nstart = [1, 2, 3]\n')
    with pytest.raises(SymsuspError, match=r"designs.x.start is not allowed; fields: model"):
        tuning.load_spec(bad)
    bad.write_text('[designs.x]\nfixed = { effort_corner_hz = -1.0 }\n')
    with pytest.raises(SymsuspError, match=r"designs.x.fixed .* corner_hz"):
        tuning.load_spec(bad)


@pytest.mark.slow
def test_search_on_a_local_cluster_equals_the_serial_search(tmp_path, client):
    spec = tmp_path / "tuning.toml"
    spec.write_text('[designs.quarter-car-active]\nmodel = "quarter-car-active"\n'
                    'start_log10 = [-3.0, 2.0, 1.0]\nsteps = [1.0]\n')
    serial = tuning.tune_named("quarter-car-active", serial=True, path=spec)
    distributed = tuning.tune_named("quarter-car-active", client=client, path=spec)
    # one ring of six candidates around the start and the start itself, run as tasks
    assert serial["evaluations"] == 7 and distributed == serial
