"""``symsusp sweep``: spec and --out checked before work, a serial run, a resumed rerun."""

import json

import pytest

from symsusp.cli import main
from symsusp.sweep import runner
from symsusp.sweep.spec import load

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


@pytest.mark.slow
def test_a_sweep_killed_outright_keeps_its_checkpoints_and_resumes(tmp_path):
    """SIGKILL (no cleanup at all) after two checkpointed points: they are kept, and the
    rerun computes only the others."""
    import os
    import signal
    import subprocess
    import sys
    import time

    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.replace("values = [0.001, 0.01]",
                                 "values = [0.0003, 0.001, 0.003, 0.01, 0.03, 0.1]"))
    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "symsusp.cli", "-q", "sweep", str(spec), "--out", str(out),
           "--serial", "--checkpoint", "0"]
    child = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))
    parts = out / ".points.parts"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(parts.glob("part-*.parquet"))) < 2:
        time.sleep(0.05)
    child.send_signal(signal.SIGKILL)
    child.wait()
    kept, _ = runner.read_rows(out)
    assert 2 <= len(kept) < 6 and not (out / runner.RESULTS_FILE).exists()
    summary = runner.run(load(spec), out, serial=True)
    assert summary["skipped"] == len(kept) and summary["computed"] == 6 - len(kept)
    assert not parts.exists() and len(runner.read_rows(out)[0]) == 6
