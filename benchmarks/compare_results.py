"""Compare two ``results.json`` of ``symsusp reproduce``, leaf by leaf.

Walks both documents recursively (``provenance`` and anything named ``timings`` are
skipped: they record the run, not its results) and, per leaf, reports the relative
difference ``|a - b| / max(|a|, |b|)`` of numbers (0 when equal, ``inf`` for a changed
non-number: a string, a bool, a missing key, a list of another length).  Leaves are named
by their JSON pointer (``/robustness/loops/passive/cases/parametric/margin``).

Prints the number of leaves compared, how many differ, the largest relative difference and
the leaves above ``--show`` (largest first).  ``--intended PATTERN`` (fnmatch on the
pointer, repeatable) names differences that are intended: they are listed apart and do not
count for the exit status, which is 1 if any other leaf differs by more than ``--tol``.

Run: ``python benchmarks/compare_results.py OLD/results.json NEW/results.json
[--tol 1e-9] [--show 0] [--intended '/robustness/*']``
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import math
import sys
from pathlib import Path

#: Keys skipped at every level: what the run was, not what it found.
SKIPPED = ("provenance", "timings")


def _number(x):
    """A float for a JSON number or the policy's ``"inf"``/``"-inf"``/``"nan"`` strings."""
    if isinstance(x, bool):
        return None
    if isinstance(x, (int, float)):
        return float(x)
    if isinstance(x, str) and x in ("inf", "-inf", "nan"):
        return float(x)
    return None


def relative(a: float, b: float) -> float:
    """``|a - b| / max(|a|, |b|)``; 0 for equal values (also equal infinities, both NaN).

    Examples
    --------
    >>> relative(1.0, 1.0), relative(0.0, 0.0), relative(1.0, 1.1) == 0.1 / 1.1
    (0.0, 0.0, True)
    >>> relative(float("inf"), 1.0)
    inf
    """
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.inf
    return abs(a - b) / max(abs(a), abs(b))


def leaves(old, new, path: str = ""):
    """Yield ``(pointer, relative difference, old, new)`` for every leaf of both documents."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in list(old) + [k for k in new if k not in old]:
            if key in SKIPPED:
                continue
            sub = f"{path}/{key}"
            if key not in old or key not in new:
                yield sub, math.inf, old.get(key, "<missing>"), new.get(key, "<missing>")
            else:
                yield from leaves(old[key], new[key], sub)
        return
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            yield path, math.inf, f"<{len(old)} items>", f"<{len(new)} items>"
            return
        for i, (a, b) in enumerate(zip(old, new)):
            yield from leaves(a, b, f"{path}/{i}")
        return
    a, b = _number(old), _number(new)
    if a is not None and b is not None:
        yield path, relative(a, b), old, new
    else:
        yield path, 0.0 if old == new else math.inf, old, new


def compare(old: dict, new: dict, intended=()) -> dict:
    """Summary of :func:`leaves`: counts, maximum, and the differing leaves (sorted)."""
    rows = list(leaves(old, new))
    differ = [r for r in rows if r[1] > 0]
    differ.sort(key=lambda r: -r[1])
    named = [r for r in differ if any(fnmatch.fnmatchcase(r[0], p) for p in intended)]
    other = [r for r in differ if r not in named]
    return {"leaves": len(rows), "differ": len(differ),
            "max": max((r[1] for r in rows), default=0.0),
            "max_unintended": max((r[1] for r in other), default=0.0),
            "intended": named, "unintended": other}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--tol", type=float, default=1e-9,
                    help="largest relative difference of an unintended leaf (exit 1 above)")
    ap.add_argument("--show", type=float, default=0.0,
                    help="list the leaves whose relative difference exceeds this")
    ap.add_argument("--intended", action="append", default=[],
                    help="fnmatch pattern of JSON pointers whose differences are intended")
    args = ap.parse_args(argv)
    old = json.loads(args.old.read_text())
    new = json.loads(args.new.read_text())
    s = compare(old, new, args.intended)
    print(f"{s['leaves']} leaves compared, {s['differ']} differ; max relative difference "
          f"{s['max']:.3g} (outside --intended: {s['max_unintended']:.3g})")
    for title, rows in (("intended", s["intended"]), ("unintended", s["unintended"])):
        shown = [r for r in rows if r[1] > args.show]
        if shown:
            print(f"{title} differences ({len(shown)} above {args.show:g}):")
            for pointer, rel, a, b in shown:
                print(f"  {rel:10.3g}  {pointer}: {str(a)[:40]} -> {str(b)[:40]}")
    return 1 if s["max_unintended"] > args.tol else 0


if __name__ == "__main__":
    sys.exit(main())
