"""The built-in designs' weight search, from their declarations, on the sweep engine."""

import json

import pytest

import symsusp
from symsusp import resources
from symsusp.design import catalog
from symsusp.study import designs
from symsusp.sweep import tuning


def test_each_declaration_holds_the_gains_and_search_of_its_record():
    """designs.json keeps the search records; the declarations hold what they chose."""
    stored = json.loads(resources.designs_file().read_text())["designs"]
    declared = catalog.designs()
    assert sorted(declared) == sorted(stored)
    for name, record in stored.items():
        problem = declared[name]
        assert problem.model == record.get("model", name)
        assert list(problem.search.start_log10) == record["start_log10"]
        assert list(problem.search.steps) == record["steps"]
        assert designs.fixed_fields(problem) == record.get("fixed", {})
        for key in designs.SEARCHED:
            assert getattr(problem.spec, key) == record["weights"][key], (name, key)
    for name, (model, fixed) in designs.VARIANTS.items():
        assert (declared[name].model, designs.fixed_fields(declared[name])) == (model, fixed)


def test_a_stored_design_is_reproduced_from_its_declaration():
    """The stored full-active choice, re-evaluated as one trial of the declared search."""
    record = designs.load_designs()["full-active"]["record"]
    problem = tuning.search_problem("full-active")
    car = symsusp.model(problem.model)
    params = car.default_params()
    trial = designs.trial(problem, designs.params_state(params),
                          tuple(record["chosen"]["log10"]),
                          designs._reference_rms(designs.reference(car), params))
    # designs.json keeps 12 digits; the last few move with the BLAS build and threads
    # (seen: 1e-7 relative on the objective), far below the 1e-2 search tolerance
    for key in ("gamma", "objective", "violation"):
        assert trial[key] == pytest.approx(record["chosen"][key], rel=1e-6, abs=1e-12)
    for k, v in record["weights"].items():
        assert trial["weights"][k] == (pytest.approx(v, rel=1e-9) if isinstance(v, float) else v)


def test_a_model_without_a_declaration_is_searched_from_its_default_design():
    problem = tuning.search_problem("full-active-ideal")
    assert problem.model == "full-active-ideal"
    assert problem.spec == catalog.design("full-active").spec


@pytest.mark.slow
def test_search_on_a_local_cluster_equals_the_serial_search(client):
    serial = tuning.tune_named("quarter-car-active", serial=True, steps=(1.0,))
    distributed = tuning.tune_named("quarter-car-active", client=client, steps=(1.0,))
    # one ring of six candidates around the start and the start itself, run as tasks
    assert serial["evaluations"] == 7 and distributed == serial
