"""The report's summary and HTML on small inputs (the end-to-end report is checked in
``test_reproduce.py`` and, in a browser, ``test_report_html.py``)."""

from __future__ import annotations

import base64
from pathlib import Path

import pytest

from symsusp.errors import SymsuspError
from symsusp.study import report

# a 1x1 PNG
PIXEL = base64.b64decode("iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGA"
                         "hKmMIQAAAABJRU5ErkJggg==")


def _quantities(scale: float) -> dict:
    return {q: {"rms": scale * v} for q, v in (("heave_acc", 1.0), ("tyre_f", 2.0),
                                                 ("tyre_r", 3.0), ("travel_f", 4.0),
                                                 ("travel_r", 5.0))}


def _results(percent: dict) -> dict:
    """The fragments :func:`report.summary` reads: passive and one active model, one road."""
    def metrics(p):
        return {road: {"quantities": _quantities(1.0 + p["heave_acc"] / 100),
                       "percent_vs_passive": {q: {"rms": v} for q, v in p.items()},
                       "effort": {"f": {"power_mean_positive": 1.5},
                                  "r": {"power_mean_positive": 2.5}}}
                for road in ("smooth", "rough")}
    zero = dict.fromkeys(percent, 0.0)
    return {
        "passive": {"metrics": metrics(zero),
                    "roads": {"smooth": {"speed_m_s": 30.0}, "rough": {"speed_m_s": 7.5}},
                    "durations_s": {"smooth": 10.0, "rough": 10.0, "bump": 5.0}},
        "closed-loop": {"metrics": {"full-active": metrics(percent)}},
        "robustness": {"loops": {
            "full-active": {"cases": {"parametric": {"margin": 1.77},
                                      "parametric + unmodelled": {"margin": 0.698}}},
            "passive": {"cases": {"parametric": {"margin": 2.0}}}}},
    }


def test_summary_copies_numbers_and_applies_the_stated_rule():
    percent = {"heave_acc": -1.5, "tyre_f": -30.0, "tyre_r": 9.6, "travel_f": 0.9,
               "travel_r": -0.99}
    results = _results(percent)
    s = report.summary(results)
    row = s["roads"]["smooth"]["systems"]["full-active"]
    assert row["comfort"]["verdict"] == "better"  # -1.5 %: lower by more than 1 %
    assert [c["verdict"] for c in row["road_holding"]["axles"]] == ["better", "worse"]
    assert row["road_holding"]["verdict"] == "mixed"
    assert row["travel"]["verdict"] == "same"  # +0.9 % and -0.99 %: within 1 %
    assert row["effort"]["verdict"] == "cost"
    assert [c["value"] for c in row["effort"]["axles"]] == [1.5, 2.5]
    for cell in row["road_holding"]["axles"] + row["comfort"]["axles"]:
        assert report.resolve(results, cell["source"]) == cell["value"]
        assert report.resolve(results, cell["percent_source"]) == cell["percent"]
    assert list(s["robustness"]) == ["passive", "full-active"]  # report order, not input order
    assert s["robustness"]["full-active"]["parametric"]["verdict"] == "robust"
    assert s["robustness"]["full-active"]["parametric + unmodelled"]["verdict"] == "not robust"
    assert "parametric + unmodelled" not in s["robustness"]["passive"]
    assert "verdict" not in s["roads"]["smooth"]["systems"]["passive"]["comfort"]
    assert "lower by more than 1 %" in s["rule"]


def test_summary_section_shows_verdicts_first_and_the_rule():
    results = _results({"heave_acc": -35.64, "tyre_f": -32.7, "tyre_r": 9.59, "travel_f": -43.0,
                        "travel_r": -6.5})
    text = "\n".join(report._summary_section(report.summary(results),
                                             {"seed": 4, "quick": True}))
    # the summary's values are exact stationary statistics: no record length, no seed
    assert "**Smooth road** (V = 30 m/s; exact stationary values, no record)" in text
    assert "100 % actuator uncertainty already at low frequency" in text
    assert "| full-active | **better**: 0.644 (−35.6 %) | **mixed**: 1.29 (−32.7 %) / " \
           "1.93 (+9.6 %) |" in text
    assert "| passive | **robust**: 2 | — (no actuator) |" in text
    assert "| full-active | **robust**: 1.77 | **not robust**: 0.698 |" in text
    assert "How to read the verdicts" in text and "rough estimates" in text


def test_resolve_json_pointers():
    doc = {"a": {"b/c": [10, {"~d": 3}]}}
    assert report.resolve(doc, report._pointer("a", "b/c", 1, "~d")) == 3
    assert report._pointer("a", "b/c") == "/a/b~1c"


def test_html_embeds_every_png_and_refuses_outside_links(tmp_path: Path):
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "x.png").write_bytes(PIXEL)
    md = "# T\n\n## 1. One\n\n[back](#1-one)\n\n![cap](figures/x.png)\n"
    html = report.html(md, tmp_path)
    assert 'src="data:image/png;base64,' in html and "figures/x.png" not in html
    assert 'id="1-one"' in html
    with pytest.raises(SymsuspError, match="would link outside itself: figures/x.svg"):
        report.html(md + "\n[SVG](figures/x.svg)\n", tmp_path)


def test_contents_links_match_the_heading_ids():
    lines = ["## Summary", "", "## 3. Weights and H∞ synthesis", "## 8. Robustness (μ-analysis)"]
    contents = report._contents(lines)[0]
    html = report.html("\n".join([contents, ""] + lines), Path("."))
    for target in ("summary", "3-weights-and-h-synthesis", "8-robustness-μ-analysis"):
        assert f'href="#{target}"' in html and f'id="{target}"' in html


def test_html_keeps_underscored_names(tmp_path):
    """Names with underscores are not emphasis (markdown2 would make them italics)."""
    page = report.html("power_mean_positive_f and h_r -> travel_f, z_s'' and *this*", tmp_path)
    assert "power_mean_positive_f" in page and "h_r -> travel_f" in page
    assert "<em>this</em>" in page and "<em>r" not in page


def test_a_unit_per_model_where_the_columns_differ():
    from symsusp.study import tables

    assert tables._per_model_units({"slow-active": "m", "full-active": "N"}) == \
        "m: slow-active; N: full-active"
    assert tables._per_model_units({"a": "m", "b": "m"}) == "m"


def test_the_mu_figures_title_says_not_robust_where_a_panel_peaks_above_one():
    from symsusp.study import plots

    result = {"model": "full-active", "parametric": {"margin": 1.77, "peak_upper": 0.565},
              "parametric_unmodelled": {"margin": 0.698, "peak_upper": 1.43}}
    title = plots.mu_title(result)
    assert "NOT robustly stable over the whole box: peak μ 1.43 > 1" in title
    result["parametric_unmodelled"] = {"margin": 1.2, "peak_upper": 0.83}
    assert "robustly stable over the whole box in every panel" in plots.mu_title(result)
