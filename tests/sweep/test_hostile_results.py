"""Sweeps and their results under bad input: results files that are not a sweep's, a
scheduler address that is not one, a Latin hypercube beyond the cap, and exported designs
whose targets cannot be written.  Each is one clear line before any work; nothing is
written."""

from __future__ import annotations

import copy

import pytest

from symsusp.cli import main
from symsusp.errors import SymsuspError
from symsusp.sweep import runner
from symsusp.sweep import spec as spec_mod

from .conftest import TINY


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    return err.strip().splitlines()[-1]


@pytest.fixture
def bad_results(tmp_path, serial_run):
    """Results files a user may point at by mistake, each as a sweep folder's points.parquet."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    real = (serial_run[1] / runner.RESULTS_FILE).read_bytes()
    made = {}
    for name, data in {"empty": b"", "random": bytes(range(256)) * 40,
                       "truncated": real[: len(real) // 2]}.items():
        made[name] = tmp_path / name / runner.RESULTS_FILE
        made[name].parent.mkdir()
        made[name].write_bytes(data)
    made["foreign"] = tmp_path / "foreign" / runner.RESULTS_FILE
    made["foreign"].parent.mkdir()
    pq.write_table(pa.table({"a": [1, 2], "b": ["x", "y"]}), made["foreign"])
    return made


@pytest.mark.parametrize("case, words", [
    ("empty", "is not a readable Parquet file"), ("random", "is not a readable Parquet file"),
    ("truncated", "is not a readable Parquet file"),
    ("foreign", "is not the results of a symsusp sweep: it has no column index, point_id, "
                "model, status (columns: a, b)")])
@pytest.mark.parametrize("command", ["pareto", "thesis"])
def test_a_results_file_that_is_not_a_sweeps_is_one_line(bad_results, capsys, case, words,
                                                         command):
    path = bad_results[case]
    folder = path.parent
    argv = (["pareto", str(folder), "--objectives", "comfort,power", "--no-plots"]
            if command == "pareto" else ["thesis", "--pareto", str(folder)])
    assert main(["-q", *argv]) == 2
    line = _one_line(capsys)
    assert f"'{path}' {words}" in line, line
    assert line.endswith("give the results folder or points.parquet of `symsusp sweep`")
    assert [p.name for p in folder.iterdir()] == [runner.RESULTS_FILE]
    with pytest.raises(SymsuspError, match="symsusp sweep"):
        runner.read_rows(path)


@pytest.mark.parametrize("address, why", [
    ("notanaddress", "it has no port number"), ("tcp://host:port", "the port 'port' is not"),
    ("tcp://:8786", "'' is not a host name"), ("tcp://host:70000", "not a number 1-65535"),
    ("http://host:8786", "has the scheme 'http', which is not allowed"),
])
def test_a_scheduler_address_is_checked_before_connecting(tmp_path, capsys, address, why):
    spec = tmp_path / "spec.toml"
    spec.write_text('name = "t"\nmodels = ["quarter-car-active"]\n')
    assert main(["-q", "sweep", str(spec), "--scheduler", address,
                 "--out", str(tmp_path / "out")]) == 2
    line = _one_line(capsys)
    assert f"--scheduler {address!r} " in line and why in line, line
    assert "give [SCHEME://]HOST:PORT, e.g. tcp://127.0.0.1:8786" in line
    assert not (tmp_path / "out").exists()


def test_valid_scheduler_addresses_pass_the_check():
    for address in ("tcp://127.0.0.1:8786", "10.0.0.5:8786", "tls://[::1]:8786",
                    "inproc://10.0.0.5/123/abc", "ucx://node7:13337"):
        assert runner.check_scheduler(address) == address


def test_a_latin_hypercube_beyond_the_cap_is_refused():
    data = copy.deepcopy(TINY)
    data["sampling"] = {"method": "lhs", "samples": 10_000_000}
    with pytest.raises(SymsuspError, match=r"sampling\.samples = 10000000.*at most 100000 "
                                           r"samples per model"):
        spec_mod.from_mapping(data)
    data["sampling"]["samples"] = spec_mod.MAX_POINTS  # the cap itself is allowed
    assert spec_mod.from_mapping(data).samples == spec_mod.MAX_POINTS


@pytest.mark.parametrize("where", ["params file is a folder", "declaration is a folder",
                                   "read-only"])
def test_export_point_checks_both_files_before_writing(serial_run, tmp_path, capsys, where,
                                                       request):
    _, out, _, rows, _ = serial_run
    point = next(r for r in rows if r["kind"] == "sample" and r["status"] != "failed")
    target = tmp_path / "x.toml"
    if where == "read-only":
        target = request.getfixturevalue("read_only_folder") / "x.toml"
        words = f"output folder {target.parent} cannot be written"
    elif where == "params file is a folder":
        (tmp_path / "x.params.toml").mkdir()
        words = f"exported parameter file {tmp_path / 'x.params.toml'} is an existing folder"
    else:
        target = tmp_path / "d.toml"
        target.mkdir()
        words = f"--save '{target}' is a folder"
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["-q", "pareto", str(out), "--objectives", "comfort,power", "--no-plots",
                 "--export-point", point["point_id"], "--save", str(target)]) == 2
    line = _one_line(capsys)
    assert words in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_the_default_points_row_has_its_own_values_in_the_varied_columns():
    from symsusp.sweep import spec as spec_mod

    spec = spec_mod.from_mapping({"models": ["quarter-car-active"], "roads": ["smooth"],
                                  "parameters": {"m_s": {"min": 450.0, "max": 650.0}},
                                  "weights": {"effort": {"log10": [-4.0, -2.0]}},
                                  "sampling": {"method": "grid", "levels": 2}})
    default = spec.point(0)
    assert default.kind == "default" and default.params == {}
    assert default.coordinates == {"p.m_s": 558.0, "w.effort": default.weights["effort"]}
