"""The sweep runner: Parquet results, resume, rerun, and a worker killed mid-sweep."""

import os
import signal

import pytest

from symsusp.errors import OutputError
from symsusp.sweep import point, runner
from symsusp.sweep.spec import from_mapping

from .conftest import TINY

_EVALUATE = point.evaluate


def _results(rows):
    """Rows without what may differ between two runs of the same point (timings)."""
    return {r["point_id"]: {k: v for k, v in r.items() if not k.startswith("t_")}
            for r in rows}


def _count_evaluations(monkeypatch, stop_after=None):
    calls = []
    real = _EVALUATE

    def counted(spec, index):
        if stop_after is not None and len(calls) == stop_after:
            raise KeyboardInterrupt  # as if Ctrl-C arrived during this point
        calls.append(index)
        return real(spec, index)

    monkeypatch.setattr(point, "evaluate", counted)
    return calls


def test_serial_sweep_writes_one_row_per_point(serial_run):
    spec, out, summary, rows, info = serial_run
    assert summary["computed"] == summary["total"] == len(spec) == len(rows)
    assert [r["index"] for r in rows] == list(range(len(spec)))
    assert [r["point_id"] for r in rows] == [p.point_id for p in spec.points()]
    assert {r["status"] for r in rows} <= set(point.STATUSES)
    assert info["spec_sha256"] == spec.sha256() and info["spec"]["models"] == TINY["models"]
    for r in rows:
        assert r["seed"] == TINY["seed"] and len(r["params_sha256"]) == 16
        assert '"slycot"' in r["versions"]
        if r["status"] != "failed":
            for col in ("gamma", "gamma_lower", "comfort", "tyre", "travel", "power",
                        "comfort.smooth", "power.rough"):
                assert isinstance(r[col], float), col


def test_results_read_back_with_pandas(serial_run):
    pandas = pytest.importorskip("pandas")  # pandas is not a dependency; pyarrow is enough
    _, out, _, rows, _ = serial_run
    frame = pandas.read_parquet(out / runner.RESULTS_FILE)
    assert list(frame["point_id"]) == [r["point_id"] for r in rows]


def test_rerun_of_a_finished_sweep_recomputes_nothing(serial_run, monkeypatch):
    spec, out, _, rows, _ = serial_run
    calls = _count_evaluations(monkeypatch)
    summary = runner.run(spec, out, serial=True)
    assert calls == [] and summary["computed"] == 0 and summary["skipped"] == len(spec)
    assert runner.read_rows(out)[0] == rows  # the table is unchanged, timings included


def test_interrupted_sweep_resumes_where_it_stopped(serial_run, tmp_path, monkeypatch):
    spec, _, _, rows, _ = serial_run
    _count_evaluations(monkeypatch, stop_after=3)
    with pytest.raises(KeyboardInterrupt):
        runner.run(spec, tmp_path, serial=True)
    kept, _ = runner.read_rows(tmp_path)
    assert [r["index"] for r in kept] == [0, 1, 2]  # what was finished is on disk
    calls = _count_evaluations(monkeypatch)
    summary = runner.run(spec, tmp_path, serial=True)
    assert sorted(calls) == list(range(3, len(spec))) and summary["computed"] == len(spec) - 3
    assert _results(runner.read_rows(tmp_path)[0]) == _results(rows)


def test_results_of_another_spec_are_refused_before_any_work(serial_run, monkeypatch):
    _, out, _, _, _ = serial_run
    calls = _count_evaluations(monkeypatch)
    other = from_mapping({**TINY, "seed": 99})
    with pytest.raises(OutputError, match="results of another spec"):
        runner.run(other, out, serial=True)
    assert calls == []


@pytest.mark.slow
def test_worker_killed_mid_sweep_loses_and_duplicates_nothing(serial_run, tmp_path, client):
    """A LocalCluster of 2 worker processes; after the first result one busy worker is
    killed (SIGKILL): its task runs again elsewhere, and the table equals the serial one."""
    spec, _, _, rows, _ = serial_run
    killed = []

    def kill_a_busy_worker(n_done, row):
        if killed:
            return
        pids = client.run(os.getpid)
        busy = [addr for addr, keys in client.processing().items() if keys and addr in pids]
        victim = busy[0] if busy else next(iter(pids))
        os.kill(pids[victim], signal.SIGKILL)
        killed.append((victim, client.processing().get(victim)))

    summary = runner.run(spec, tmp_path, client=client, on_result=kill_a_busy_worker)
    assert killed and killed[0][1], "no worker was busy when the first result came"
    got, _ = runner.read_rows(tmp_path)
    assert summary["computed"] == len(spec) == len(got)
    assert sorted(r["point_id"] for r in got) == sorted(p.point_id for p in spec.points())
    assert not [r for r in got if r["reason"].startswith("task failed on the cluster")]
    # the same code on the same inputs with single-threaded BLAS: bit-identical results
    assert _results(got) == _results(rows)


def test_points_the_cluster_could_not_run_are_retried_by_a_rerun(serial_run, tmp_path,
                                                                 monkeypatch):
    spec, _, _, rows, _ = serial_run
    lost = {k: v for k, v in rows[2].items() if k in ("point_id", "index", "kind", "model")}
    lost |= {"status": "failed", "reason": f"{runner.CLUSTER_FAILURE}: KilledWorker: ..."}
    runner.write_rows(tmp_path / runner.RESULTS_FILE, rows[:2] + [lost] + rows[3:], spec)
    calls = _count_evaluations(monkeypatch)
    summary = runner.run(spec, tmp_path, serial=True)
    assert calls == [2] and summary["computed"] == 1
    assert _results(runner.read_rows(tmp_path)[0]) == _results(rows)
