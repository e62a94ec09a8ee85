"""The sweep spec: checked before any work, points pure functions of (spec, index)."""

import copy

import numpy as np
import pytest

from symsusp.errors import SymsuspError
from symsusp.sweep.spec import from_mapping, load

from .conftest import TINY


def _with(**changes):
    data = copy.deepcopy(TINY)
    for key, value in changes.items():
        section, _, name = key.partition("__")
        if name:
            data.setdefault(section, {})[name] = value
        else:
            data[section] = value
    return data


@pytest.mark.parametrize("changes, words", [
    ({"colour": "red"}, ["colour", "'red'", "allowed fields"]),
    ({"models": ["passive"]}, ["models", "'passive'", "quarter-car-active"]),
    ({"models": "quarter-car-active"}, ["models", "non-empty list"]),
    ({"roads": ["bump"]}, ["roads", "'bump'", "smooth"]),
    ({"speeds": [-3.0]}, ["speeds[0]", "-3.0", "> 0"]),
    ({"objectives": ["looks"]}, ["objectives", "'looks'", "comfort"]),
    ({"seed": -1}, ["seed", "-1", "2**32"]),
    ({"sampling__method": "sobol"}, ["sampling.method", "'sobol'", "lhs, grid"]),
    ({"sampling__samples": 0}, ["sampling.samples", "0", ">= 1"]),
    ({"parameters__M_b": 1000.0}, ["parameters.M_b", "m_s", "k_t"]),
    ({"parameters__m_s": {"min": 600.0, "max": 500.0}}, ["parameters.m_s.max", "500.0",
                                                        ">= parameters.m_s.min"]),
    ({"parameters__m_s": {"min": -10.0, "max": 500.0}}, ["vehicle.m_s", "-10.0", "> 0"]),
    ({"parameters__m_s": {"mean": 500.0}}, ["parameters.m_s", "min", "log10", "values"]),
    ({"weights__effort": {"log10": [-2.0]}}, ["weights.effort.log10", "[low, high]"]),
    ({"weights__colour": 1.0}, ["weights.colour", "WeightSpec gains", "effort"]),
    ({"weights__travel": -1.0}, ["weights.travel", "-1.0", ">= 0"]),
    ({"constraints__speed": {"max": 1.0}}, ["constraints.speed", "comfort", "command"]),
    ({"constraints__mu_margin": {"min": 1.0}}, ["constraints.mu_margin", "objectives"]),
    ({"synthesis": {"gamma_tol": 2.0}}, ["synthesis.gamma_tol", "2.0", "0 < gamma_tol < 1"]),
])
def test_bad_specs_fail_with_one_line_naming_field_value_and_allowed(changes, words):
    with pytest.raises(SymsuspError) as info:
        from_mapping(_with(**changes))
    message = str(info.value)
    assert "\n" not in message
    for w in words:
        assert w in message, (w, message)


def test_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "spec.toml"
    bad.write_text("models = [\n")
    with pytest.raises(SymsuspError, match="spec.toml.*not valid TOML"):
        load(bad)
    bad.write_text('models = ["quarter-car-active"]\nroads = ["bump"]\n')
    with pytest.raises(SymsuspError, match=r"spec.toml: spec field roads"):
        load(bad)
    with pytest.raises(SymsuspError, match="cannot read sweep spec"):
        load(tmp_path / "missing.toml")


def test_latin_hypercube_puts_one_sample_in_each_stratum_and_is_seeded(tiny):
    n = tiny.samples
    samples = [p for p in tiny.points() if p.kind == "sample"]
    assert len(samples) == n and len(tiny) == n + 1  # + the default design
    m_s = np.array([p.params["m_s"] for p in samples])
    effort = np.array([np.log10(p.weights["effort"]) for p in samples])
    # each of the n equal strata of each range holds exactly one sample
    assert sorted(np.floor((m_s - 450.0) / 200.0 * n).astype(int)) == list(range(n))
    assert sorted(np.floor((effort + 4.0) / 2.0 * n).astype(int)) == list(range(n))
    again = from_mapping(TINY)
    assert [p.point_id for p in again.points()] == [p.point_id for p in tiny.points()]
    other = from_mapping(_with(seed=8))
    assert [p.point_id for p in other.points()][1:] != [p.point_id for p in tiny.points()][1:]
    # the default design does not depend on the seed
    assert other.point(0).point_id == tiny.point(0).point_id


def test_grid_is_the_product_of_levels_and_ids_follow_the_inputs():
    spec = from_mapping(_with(sampling={"method": "grid", "levels": 3},
                              parameters={"m_s": {"values": [500.0, 600.0]}}))
    samples = [p for p in spec.points() if p.kind == "sample"]
    assert len(samples) == 2 * 3 * 3
    assert len({p.point_id for p in samples}) == len(samples)
    assert sorted({round(np.log10(p.weights["effort"]), 9) for p in samples}) == [-4.0, -3.0,
                                                                                   -2.0]
    # the same design in another spec with the same evaluation settings has the same id
    alone = from_mapping(_with(sampling={"method": "grid", "levels": 3},
                               parameters={"m_s": {"values": [500.0]}}))
    assert {p.point_id for p in alone.points()} <= {p.point_id for p in spec.points()}
    # another evaluation setting (a road more) changes every id
    more = from_mapping(_with(sampling={"method": "grid", "levels": 3},
                              parameters={"m_s": {"values": [500.0]}},
                              roads=["smooth", "rough", "iso-C"]))
    assert not {p.point_id for p in more.points()} & {p.point_id for p in alone.points()}


def test_point_index_out_of_range(tiny):
    with pytest.raises(SymsuspError, match=r"point index 99 .* 6 points \(0..5\)"):
        tiny.point(99)


def test_the_documented_example_spec_loads():
    from pathlib import Path

    spec = load(Path(__file__).parents[2] / "docs" / "examples" / "sweep-quarter-car.toml")
    assert len(spec) == 1 + 40 and len(spec.cases) == 4
    assert spec.case_labels()[:2] == ["smooth@15", "smooth@25"]
