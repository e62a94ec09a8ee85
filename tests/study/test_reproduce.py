"""``symsusp reproduce``: everything named in the report exists, runs are reproducible,
failures are clear and leave no half-written files."""

from __future__ import annotations

import json
import re

import pytest

from symsusp import cli
from symsusp.study import reproduce


@pytest.fixture(scope="module")
def two_quick_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("reproduce")
    outs = []
    for name in ("a", "b"):
        out = base / name
        assert cli.main(["reproduce", "--quick", "--seed", "3", "--out", str(out)]) == 0
        outs.append(out)
    return outs


@pytest.mark.slow
def test_every_table_and_figure_named_in_the_report_exists(two_quick_runs):
    out = two_quick_runs[0]
    report = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    results = json.loads((out / "results.json").read_text())
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert len(images) >= 15
    for rel in images:
        assert (out / rel).is_file(), rel
        assert (out / rel).with_suffix(".svg").is_file(), rel
    # the HTML is self-contained: every figure is embedded, no file reference remains
    assert html.count("data:image/png;base64,") == len(images)
    assert ".png\"" not in html
    for key, entry in results["figures"].items():
        assert (out / entry["png"]).is_file(), key
    for section in ("Models", "Roads", "Weights and H∞ synthesis", "Passive car", "H∞ results",
                    "Comparison against the passive car", "Actuator effort", "Robustness",
                    "Thesis errata", "Beyond the thesis"):
        assert section in report, section
    # results.json has every stage and the provenance
    for key in ("provenance", "generated", "appendix", "passive", "designs", "closed-loop",
                "robustness", "figures"):
        assert key in results, key
    prov = results["provenance"]
    assert prov["seed"] == 3 and prov["quick"] is True
    assert set(prov["tools"]) >= {"numpy", "scipy", "sympy", "casadi", "control", "slycot"}
    assert len(prov["generated"]["artefacts"]) > 50
    for model in ("slow-active", "full-active"):
        d = results["designs"][model]
        assert d["closed_loop_norm"] <= d["gamma_certified"]
        assert f"{d['gamma_certified']:.6g}" in report
    for name, v in results["closed-loop"]["beyond_thesis"].items():
        assert f"**{name}**" in report and f"{v['gamma_certified']:.6g}" in report
    # every stage's fragment was written as it finished
    for stage in reproduce.STAGES:
        if stage != "report":
            assert (out / "stages" / f"{stage}.json").is_file(), stage


@pytest.mark.slow
def test_two_runs_with_the_same_seed_give_identical_results(two_quick_runs):
    a, b = ((o / "results.json").read_bytes() for o in two_quick_runs)
    assert a == b


def test_invalid_parameter_file_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle]\nM_b = -1\n")
    out = tmp_path / "out"
    assert cli.main(["reproduce", "--quick", "--params", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "symsusp: error:" in err and "Traceback" not in err
    assert not out.exists()
