"""``symsusp simulate --model semi-active``: what it says it simulates, and Ctrl-C."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time

import pytest

from symsusp import cli


def test_the_bump_run_states_its_event_window_not_the_duration(capsys):
    assert cli.main(["simulate", "--model", "semi-active", "--road", "bump", "--law",
                     "skyhook", "--no-plots"]) == 0
    captured = capsys.readouterr()
    assert "the bump (its 5 s event window)" in captured.err
    assert not re.search(r"(?<![\d.])60 s", captured.err + captured.out)  # the default
    assert "the bump (its 5 s event window)" in captured.out


def test_the_json_says_which_record_and_integrator(capsys):
    assert cli.main(["simulate", "--model", "semi-active", "--road", "bump", "--road",
                     "smooth", "--duration", "2", "--law", "skyhook", "--no-plots",
                     "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["records_s"] == {"bump": 5.0, "smooth": 2.0}
    assert doc["integrator"] == "rodas4"


@pytest.mark.slow
def test_ctrl_c_prints_one_line_and_exits_130():
    """SIGINT while the laws run: one line on stderr after the progress, no solver dump."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "symsusp", "simulate", "--model", "semi-active", "--road",
         "smooth", "--duration", "60", "--no-plots"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        lines.append(line)
        if "clipped-optimal, smooth" in line or not line:
            break
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert err.strip().splitlines() == ["symsusp: interrupted"], err
    assert all(line.startswith("[symsusp]") for line in lines if line), lines
