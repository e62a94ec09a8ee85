"""CI runs exactly the README's test command, and that command runs the slow tests too."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _readme_test_command() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("**Run the tests**", 1)[1]
    return re.search(r"```bash\n(.+?)\n```", section, re.S).group(1).strip()


def test_ci_runs_the_readme_command_verbatim():
    lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
             if ln.strip() and not ln.lstrip().startswith("#")]
    assert _readme_test_command() == lines[-1]


def test_the_command_runs_both_parts_of_the_suite():
    runs = re.findall(r"-m pytest[^&]*", _readme_test_command())
    assert len(runs) == 2 and "-m slow" in runs[1] and "-m slow" not in runs[0]
