"""An interrupted ``symsusp reproduce``: Ctrl-C (SIGINT, to the process or to its whole
process group as a terminal sends it) or ``kill`` (SIGTERM) while the workers draw figures.
The run must stop within seconds with 130 / 143, leave no temporary ``.DIR.tmp-*`` folder,
no worker process, and no file written after it exited."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: Seconds the run may take to exit after the signal.  Killing the workers and removing the
#: temporary folder takes about a second on the loaded two-core reference machine; 10 s
#: leaves room for load and stays well below the time running tasks would take to finish.
EXIT_WITHIN = 10.0


def _processes_of(out: Path) -> list[int]:
    """PIDs whose command line names ``out`` (the run and its forked workers)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if os.fsencode(str(out)) in cmdline:
            found.append(int(entry.name))
    return found


@pytest.mark.slow
@pytest.mark.parametrize("signum, group, status", [
    (signal.SIGINT, False, 130), (signal.SIGINT, True, 130), (signal.SIGTERM, False, 143)],
    ids=["SIGINT", "SIGINT to the group", "SIGTERM"])
def test_an_interrupted_reproduce_stops_at_once_and_leaves_nothing(tmp_path, signum, group,
                                                                   status):
    out = tmp_path / "rq1"
    run = subprocess.Popen([sys.executable, "-m", "symsusp", "-q", "reproduce", "--quick",
                            "--out", str(out)], cwd=tmp_path, stderr=subprocess.PIPE,
                           text=True, start_new_session=True)
    try:
        # wait until the run builds its folder and the workers draw into it
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and run.poll() is None:
            temp = list(tmp_path.glob(".rq1.tmp-*"))
            if temp and any(temp[0].rglob("*.png")):
                break
            time.sleep(0.5)
        assert run.poll() is None, run.stderr.read()
        assert list(tmp_path.glob(".rq1.tmp-*")), "the run never started writing"
        sent = time.monotonic()
        if group:
            os.killpg(run.pid, signum)
        else:
            run.send_signal(signum)
        err = run.communicate(timeout=60)[1]
        took = time.monotonic() - sent
        ended = time.time()
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
            run.wait()
    assert run.returncode == status, err
    assert took < EXIT_WITHIN, f"exit took {took:.1f} s"
    assert err.strip().splitlines()[-1] == "symsusp: interrupted"
    time.sleep(3.0)  # a worker still alive would write its figure within this
    assert _processes_of(out) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == [], "left behind"
    late = [p for p in tmp_path.rglob("*") if p.stat().st_mtime > ended]
    assert late == []
