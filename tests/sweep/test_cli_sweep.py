"""``symsusp sweep``: spec and --out checked before work, a serial run, a resumed rerun."""

import json

import pytest

from symsusp.cli import main
from symsusp.sweep import runner

SPEC = """
models = ["quarter-car-active"]
seed = 2
roads = ["smooth"]
defaults = false

[sampling]
method = "grid"

[weights]
effort = { values = [0.001, 0.01] }
"""


def test_sweep_command_runs_serially_and_resumes(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    out = tmp_path / "results"
    assert main(["-q", "sweep", str(spec), "--out", str(out), "--serial", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["computed"] == summary["total"] == 2
    rows, _ = runner.read_rows(out)
    assert [r["weight.effort"] for r in rows] == [0.001, 0.01]
    assert main(["-q", "sweep", str(spec), "--out", str(out), "--serial"]) == 0
    assert "2 points (2 already done, 0 computed" in capsys.readouterr().out


def test_bad_spec_and_bad_out_fail_before_work(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.replace('roads = ["smooth"]', 'roads = ["gravel"]'))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r"), "--serial"]) == 2
    err = capsys.readouterr().err
    assert "spec field roads = ['gravel'] is not allowed" in err and "Traceback" not in err
    spec.write_text(SPEC)
    (tmp_path / "file").write_text("x")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "file"), "--serial"]) == 2
    assert "is an existing file, not a folder" in capsys.readouterr().err


def test_missing_extra_is_named(monkeypatch, tmp_path, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if not installed
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "distributed is not installed" in err and "[sweep] extra" in err
    assert not (tmp_path / "r").exists()


def test_docstring_examples_of_the_sweep_modules_run():
    import doctest

    from symsusp.sweep import pareto, point, spec

    for module in (spec, point, pareto):
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert result.attempted and not result.failed, module.__name__


@pytest.mark.slow
def test_sweep_on_an_existing_scheduler_leaves_the_cluster_as_it_was(tmp_path, capsys,
                                                                    cluster, client):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    assert main(["-q", "sweep", str(spec), "--out", str(tmp_path / "serial"), "--serial"]) == 0
    client.wait_for_workers(2, timeout=60)  # a worker an earlier test killed is back
    before = sorted(client.scheduler_info()["workers"])
    assert main(["-q", "sweep", str(spec), "--out", str(tmp_path / "dask"),
                 "--scheduler", cluster.scheduler_address]) == 0
    assert sorted(client.scheduler_info()["workers"]) == before  # still running, unchanged
    capsys.readouterr()

    def results(folder):
        return [{k: v for k, v in r.items() if not k.startswith("t_")}
                for r in runner.read_rows(tmp_path / folder)[0]]

    assert results("dask") == results("serial")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "x"), "--scheduler",
                 "tcp://127.0.0.1:9"]) == 2
    assert "cannot connect" in capsys.readouterr().err
