"""The thesis' printed tables: transcription pinned against the printed text; side by side."""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

import pytest

from symsusp.errors import SymsuspError
from symsusp.study import thesis_tables as tt

RESULTS = Path(__file__).parent / "data" / "thesis-results.md"
#: sha256 of the copy of /work/shared/reference/thesis-results.md (the printed chapter).
RESULTS_SHA256 = "55286f40a9a51cda73e80fe07fcb97189e8c32d0018c91fbece7fb4cbb8e0159"


def parse_results(text: str) -> list[dict]:
    """An independent parser of the printed chapter: every numeric cell of Tables 4.1-4.27."""
    out, pending = [], []
    system, road, heads = None, None, None
    for line in text.splitlines():
        caption = re.match(r"^Table (4\.\d+):", line)
        if caption:
            for row in pending:
                row["table"] = caption.group(1)
            out.extend(pending)
            pending, system, road, heads = [], None, None, None
            continue
        parts = line.split("\t")
        if len(parts) < 2:
            continue
        label = parts[0].strip()
        if label == "" and parts[1].strip() in ("Slow-active", "Full-active"):
            system = parts[1].strip().lower()
        elif label == "" and parts[1].strip().endswith("condition"):
            road = parts[1].strip().split()[0]
        elif label == "" and parts[1].startswith("RMS Value"):
            heads = parts[1:3]
        elif label.endswith("road") or label == "bump":
            pending.append({"system": system or "passive", "road": label.split()[0],
                            "heads": heads, "texts": parts[1:3]})
        elif label.startswith("H_∞ with "):
            pending.append({"system": label[len("H_∞ with "):], "road": road, "heads": heads,
                            "texts": parts[1:3]})
    return out


@pytest.fixture(scope="module")
def printed():
    return parse_results(RESULTS.read_text(encoding="utf-8"))


def test_the_copy_is_the_printed_chapter():
    assert hashlib.sha256(RESULTS.read_bytes()).hexdigest() == RESULTS_SHA256


def test_every_printed_cell_is_transcribed_exactly(printed):
    # the printed chapter, cell by cell, in order, against the transcription
    from_text = [(r["table"], r["system"], r["road"], col, text.strip())
                 for r in printed for col, text in zip(("a", "b"), r["texts"], strict=True)]
    transcribed = [(c.table, c.system, c.road, "a" if c.stat in ("rms", "rms_change") else "b",
                    c.printed) for c in tt.cells()]
    assert sorted(from_text) == sorted(transcribed)
    assert len(from_text) == 180
    # and the printed column heads
    heads = {(r["table"], r["system"], i): h.strip() for r in printed
             for i, h in enumerate(r["heads"])}
    for c in tt.cells():
        i = 0 if c.stat in ("rms", "rms_change") else 1
        assert c.column == heads[(c.table, c.system, i)], c


def test_cells_per_table():
    counts = {t: len(tt.cells(t)) for t in tt.tables()}
    assert counts == {**{f"4.{i}": 6 for i in range(1, 7)},
                      **{f"4.{i}": 12 for i in range(7, 15)},
                      **{f"4.{i}": 4 for i in range(16, 28)}}


@pytest.mark.parametrize("table, system, quantity, road, stat, value", [
    ("4.1", "passive", "heave_acc", "bump", "psd_max", 5.65),
    ("4.2", "passive", "pitch_acc", "smooth", "psd_max", 3.0529e-4),
    ("4.5", "passive", "tyre_f", "smooth", "rms", 1.8141e-4),
    ("4.8", "slow-active", "pitch_acc", "rough", "psd_max", 5.59e-4),
    ("4.12", "full-active", "tyre_r", "rough", "rms", 4.04003e-4),
    ("4.14", "full-active", "cmd_r", "bump", "psd_max", 1.2934),
    ("4.20", "full-active", "pitch_acc", "rough", "rms_change", 80.0),
    ("4.22", "slow-active", "tyre_mean", "smooth", "psd_change", -5.81),
    ("4.27", "full-active", "cmd_mean", "bump", "psd_max", 1.24),
])
def test_spot_values(table, system, quantity, road, stat, value):
    [cell] = [c for c in tt.cells(table) if (c.system, c.quantity, c.road, c.stat)
              == (system, quantity, road, stat)]
    assert cell.value == value


def test_printed_units_kept_with_their_mistakes():
    units = {(c.table, c.system, c.stat): c.unit for c in tt.cells()}
    assert units[("4.12", "full-active", "rms")] == "m/s^2"
    assert units[("4.12", "slow-active", "rms")] == "m"
    assert units[("4.1", "passive", "psd_max")] == "dB/Hz"
    assert units[("4.13", "slow-active", "rms")] == ""


def test_parse_printed_rejects_what_is_not_a_number():
    with pytest.raises(SymsuspError, match="not a number"):
        tt.parse_printed("—")
    with pytest.raises(SymsuspError, match="not a transcribed table"):
        tt.cells("4.15")


def test_table_4_15_transcribed():
    text = RESULTS.read_text(encoding="utf-8")
    for row, rec in tt.TABLE_4_15.items():
        prefix = {"c_bf": "c_{b_f}", "c_br": "c_{b_r}", "k_wf": "k_{w_f}",
                  "k_wr": "k_{w_r}"}.get(row, row)
        line = f"{prefix}\t{rec['printed_mean']}\t{rec['printed']['slow-active']}\t" \
               f"{rec['printed']['full-active']}"
        assert line in text.splitlines(), line
        for system in ("slow-active", "full-active"):
            lo, hi = rec[system]
            nums = [float(x) for x in re.findall(r"[+-]?\d+(?:\.\d+)?(?:e\d+)?",
                                                 rec["printed"][system])]
            assert (lo, hi) == ((-nums[0], nums[0]) if "pm" in rec["printed"][system]
                                else (nums[0], nums[1]))
