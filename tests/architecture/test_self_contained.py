"""The project stands alone: nothing tracked names a file outside the repository, a path of
the development machine, or an issue of the tracker (a fact the code relies on is restated
where it is used)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: What a self-contained file does not say: the notes outside the repository, a path of the
#: development machine, an issue number.  Written in pieces so that this file, which is
#: scanned too, does not say them either.
_NOTES = "pit" + "falls"
_SHARED = "sha" + "red"
FORBIDDEN = re.compile(rf"{_NOTES}\.md|\.\./{_SHARED}|{_SHARED}/notes|{_SHARED}/reference|"
                       r"/wo" r"rk/|\bissu" r"es? #?\d+|#\d{2,}\b(?![0-9a-fA-F])",
                       re.IGNORECASE)


def _tracked() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: the tracked files cannot be listed")
    skip = ("generated/", "tests/study/data/")  # artefacts; the thesis' own text
    return [ROOT / f for f in out.splitlines()
            if not f.startswith(skip)
            and Path(f).suffix in {".py", ".md", ".toml", ".txt", ".c", ".h", ".cfg", ""}]


def test_no_file_refers_outside_the_repository_or_to_an_issue():
    found = []
    for path in _tracked():
        if not path.is_file():
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8", errors="replace")
                                 .splitlines(), 1):
            if FORBIDDEN.search(line):
                found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()[:100]}")
    assert found == []


def test_the_pattern_finds_what_it_forbids():
    issue = "issu" + "e"
    for text in (f"see {_NOTES}.md", f"{issue} 12's case", f"{issue.capitalize()} #4",
                 f"({issue} 13, item 3)", f"/wo{'rk'}/{_SHARED}/x", f"../{_SHARED}/notes"):
        assert FORBIDDEN.search(text), text
    for text in (f"the {issue} is the gain", "color #ffffff", "3.9", "x#1"):
        assert not FORBIDDEN.search(text), text
