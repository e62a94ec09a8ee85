"""``symsusp thesis [--json] [--out DIR]``: the thesis' printed results next to symsusp's.

Every printed cell of Tables 4.1-4.14 and 4.16-4.27 with symsusp's value of the same quantity
and the ratio, the hypotheses about the thesis' conventions scored against the printed
values, the bounds that rule printed numbers out, the claims judged and Table 4.15 read
(:mod:`symsusp.study.fidelity`).  ``--out DIR`` writes ``thesis.md`` and ``thesis.json``.
"""

from __future__ import annotations

import math
from pathlib import Path

from .. import files
from ..errors import SymsuspError


def configure(p, context) -> None:
    p.add_argument("--json", action="store_true",
                   help="print every record and score as JSON (with the count of cells)")
    p.add_argument("--out", type=Path, default=None,
                   help="folder to write thesis.md and thesis.json into")
    p.add_argument("--bump-window", type=float, default=None,
                   help="record window of the bump simulation [s] (default 10)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..study import fidelity

    window = fidelity.BUMP_WINDOW if args.bump_window is None else args.bump_window
    if not (math.isfinite(window) and window >= 0.5):
        raise SymsuspError(f"--bump-window = {window!r} is not allowed; it must be a number of "
                           "seconds >= 0.5")
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        raise SymsuspError(f"--out = {str(args.out)!r} exists and is not a folder; give a folder")
    result = fidelity.compare(bump_window=window)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        files.write_text(args.out / "thesis.md", fidelity.summary(result))
        files.write_json(args.out / "thesis.json", result, digits=6)
    if args.json:
        print(files.dumps_json(result, digits=6), end="")
        return 0
    print(f"{result['compared']} of {result['count']} printed cells compared "
          f"(bump window {window:g} s)")
    by_table: dict = {}
    for r in result["cells"]:
        if math.isfinite(r["ratio"]) and r["ratio"] > 0 and not r["stat"].endswith("_change"):
            by_table.setdefault(r["table"], []).append(r["ratio"])
    for table, ratios in by_table.items():
        print(f"  Table {table:5s} symsusp/thesis {min(ratios):9.3g} .. {max(ratios):9.3g}")
    for c in result.get("claims", []):
        print(f"  {c['verdict']:15s} {c['claim']} [{c['measure']}]")
    if args.out is not None:
        print(f"wrote {args.out / 'thesis.md'} and {args.out / 'thesis.json'}")
    return 0
