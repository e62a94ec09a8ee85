"""``symsusp show MODEL [--matrix A] [--entry ROW,COL] [--latex]``: a symbolic Jacobian."""

from __future__ import annotations

from ..errors import SymsuspError
from ..model import names
from ..model.params import load as load_params
from .options import add_params


def configure(p) -> None:
    p.add_argument("model", choices=names.MODELS, metavar="MODEL",
                   help=f"one of: {', '.join(names.MODELS)}")
    p.add_argument("--matrix", default="A", choices=tuple(names.MATRIX_BLOCKS), metavar="M",
                   help=f"one of: {', '.join(names.MATRIX_BLOCKS)} (default A)")
    p.add_argument("--entry", metavar="ROW,COL", default=None,
                   help="one entry: row and column by name or 0-based index, e.g. dz_b,z_wf")
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of text")
    add_params(p)
    p.set_defaults(func=run)


def _resolve(label: str, token: str, candidates: tuple[str, ...]) -> int:
    token = token.strip()
    if token in candidates:
        return candidates.index(token)
    try:
        index = int(token)
    except ValueError:
        raise SymsuspError(f"unknown {label} {token!r}; valid: {', '.join(candidates)} "
                           f"or an index 0..{len(candidates) - 1}") from None
    if not 0 <= index < len(candidates):
        raise SymsuspError(f"{label} index {index} is out of range 0..{len(candidates) - 1}")
    return index


def run(args) -> int:
    import sympy as sp

    from derivations import models

    from ..model.plants import matrices

    model = names.check_model(args.model)
    block = names.check_matrix(args.matrix)
    params = load_params(args.params)
    symbolic = models.jacobians(models.build(model))[block]
    numeric = matrices(model, params)[block]
    rows, cols = (names.group(model, g) for g in names.MATRIX_BLOCKS[block])
    render = sp.latex if args.latex else str
    if args.entry is not None:
        parts = args.entry.split(",")
        if len(parts) != 2:
            raise SymsuspError(f"--entry {args.entry!r} must be ROW,COLUMN")
        i = _resolve("row", parts[0], rows)
        j = _resolve("column", parts[1], cols)
        print(f"{model} {block}[{rows[i]}, {cols[j]}] = {render(symbolic[i, j])}")
        print(f"  value at the parameters: {numeric[i, j]:.10g}")
        return 0
    if args.latex:
        print(sp.latex(symbolic))
        return 0
    print(f"{model} {block}: {len(rows)} x {len(cols)} (rows {', '.join(rows)}; "
          f"columns {', '.join(cols)})")
    for i, r in enumerate(rows):
        for j, c in enumerate(cols):
            if symbolic[i, j] != 0:
                print(f"  [{r}, {c}] = {symbolic[i, j]}    (= {numeric[i, j]:.6g})")
    return 0
