"""``symsusp plant MODEL [--matrix M] [--params FILE] [--json]``: the numeric linear plant.

Prints the blocks of the model's linear plant at the parameters (default: the family's
defaults) with the names of their rows and columns -- what ``symsusp.model(name).plant(params)``
returns, without writing any Python.  ``--json`` prints every block and the signal names.
"""

from __future__ import annotations

import json

import numpy as np

from ..models.model import MATRIX_BLOCKS
from ..models.model import model as load_model
from .options import add_generated, add_model_option, add_params, params_for


def configure(p, context) -> None:
    add_model_option(p, context, positional=True)
    p.add_argument("--matrix", default=None, choices=tuple(MATRIX_BLOCKS), metavar="M",
                   help=f"only this block, one of: {', '.join(MATRIX_BLOCKS)} (default: all "
                        "non-empty blocks)")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    add_params(p)
    add_generated(p)
    p.set_defaults(func=run)


def _block_text(name: str, matrix: np.ndarray, rows, cols) -> list[str]:
    lines = [f"{name}: {matrix.shape[0]} x {matrix.shape[1]}"]
    if matrix.size == 0:
        return lines
    width = max(10, *(len(c) for c in cols))
    head = max(len(r) for r in rows)
    lines.append(" " * (head + 2) + "".join(f"{c:>{width + 1}}" for c in cols))
    for r, values in zip(rows, matrix):
        lines.append(f"  {r:<{head}}" + "".join(f"{v:>{width + 1}.4g}" for v in values))
    return lines


def run(args) -> int:
    model = load_model(args.model, args.generated)
    params = params_for(args, model)
    blocks = model.matrices(params)
    chosen = [args.matrix] if args.matrix else [b for b in MATRIX_BLOCKS if blocks[b].size]
    labels = {b: [list(model.group(g)) for g in MATRIX_BLOCKS[b]] for b in chosen}
    if args.json:
        doc = {"model": model.name, "family": model.family, "parameters": params.as_dict(),
               "blocks": {b: {"rows": labels[b][0], "columns": labels[b][1],
                              "values": blocks[b].tolist()} for b in chosen}}
        print(json.dumps(doc, indent=2, sort_keys=True))
        return 0
    print(f"{model.name}: linear plant at the {'given' if args.params else 'default'} "
          f"parameters ({len(model.states)} states, inputs "
          f"{', '.join(model.inputs)})")
    for b in chosen:
        print("\n".join(_block_text(b, blocks[b], *labels[b])))
    return 0
