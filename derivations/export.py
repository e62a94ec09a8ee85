"""``symsusp generate``: symbolic models -> CasADi functions and numeric matrices in ``generated/``.

This is the only module of the package (with ``symsusp show``) that imports sympy and
``derivations/``.  Everything it writes is byte-deterministic (ordered iteration, no
timestamps) and written atomically; ``generated/manifest.json`` records the hash of every
artefact, the hash of the derivation sources that made it, the hash of the symbolic
expressions and the tool versions, so that :func:`check` can say what is stale.

Layout::

    generated/manifest.json
    generated/<model>/{dynamics,outputs,linear,statics,uncertain}.casadi
    generated/<model>/matrices/<block>.npy      # default parameters, numpy.load() reads them
    generated/<model>/symbolic.md               # the symbolic Jacobians, human-readable
    generated/<model>/uncertain.md              # the LFT pull-out, human-readable
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import numpy as np

from symsusp import files
from symsusp.errors import SymsuspError
from symsusp.log import logger
from symsusp.model import names
from symsusp.model.params import VehicleParams
from symsusp.model.plants import ELEMENT_FORCES, LINEAR_BLOCKS, STATIC_FORCES
from symsusp.resources import generated_dir

PROJECT_ROOT = Path(__file__).resolve().parent.parent
#: Sources whose content determines the artefacts (hashed into the manifest).
SOURCE_FILES = ("derivations/__init__.py", "derivations/actuators.py", "derivations/halfcar.py",
                "derivations/models.py", "derivations/symbols.py", "derivations/uncertainty.py",
                "derivations/export.py", "symsusp/model/names.py", "symsusp/model/params.py",
                "symsusp/model/plants.py", "derivations/appendix.py", "derivations/errata.py",
                "derivations/appendix_export.py")
#: The package marker of generated/ (it ships as the package data ``symsusp.generated``).
PACKAGE_MARKER = ('"""Artefacts written by ``symsusp generate`` from ``derivations/``; do not '
                  'edit (see manifest.json)."""\n')
MANIFEST = "manifest.json"
FORMAT_VERSION = 1


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sources_hash(root: Path = PROJECT_ROOT) -> dict[str, str]:
    """SHA-256 of each derivation source file, and of all of them together (key ``'*'``)."""
    out = {}
    for rel in SOURCE_FILES:
        path = root / rel
        if not path.exists():
            raise SymsuspError(f"derivation source {rel} is missing")
        out[rel] = _sha256(path.read_bytes())
    out["*"] = _sha256("".join(f"{k}:{v}\n" for k, v in out.items()).encode())
    return out


def tool_versions() -> dict[str, str]:
    import casadi
    import sympy

    return {"casadi": casadi.__version__, "numpy": np.__version__, "sympy": sympy.__version__}


def _casadi_printer_modules():
    import casadi

    return [{"ImmutableDenseMatrix": casadi.blockcat, "MutableDenseMatrix": casadi.blockcat,
             "Abs": casadi.fabs}, casadi]


def _to_casadi(exprs, symbols, sx_args):
    """Evaluate sympy ``exprs`` (a Matrix) on CasADi SX arguments via lambdify."""
    import casadi
    import sympy as sp

    if exprs.shape[0] == 0:
        return casadi.SX(0, 1)
    fn = sp.lambdify(symbols, list(exprs), modules=_casadi_printer_modules(), cse=True)
    values = fn(*sx_args)
    return casadi.vertcat(*[casadi.SX(v) if not isinstance(v, casadi.SX) else v for v in values])


def casadi_functions(model: str) -> dict:
    """The four CasADi functions of ``model`` (see :mod:`symsusp.model.plants`)."""
    import casadi

    from derivations import models

    sym = models.build(model)
    flat = sym.x + sym.w + sym.u + sym.e + sym.p
    x = casadi.SX.sym("x", len(sym.x))
    w = casadi.SX.sym("w", len(sym.w))
    u = casadi.SX.sym("u", len(sym.u))
    e = casadi.SX.sym("e", len(sym.e))
    p = casadi.SX.sym("p", len(sym.p))
    sx = [x[i] for i in range(x.shape[0])] + [w[i] for i in range(w.shape[0])] + \
         [u[i] for i in range(u.shape[0])] + [e[i] for i in range(e.shape[0])] + \
         [p[i] for i in range(p.shape[0])]
    xdot = _to_casadi(sym.f, flat, sx)
    z, y, m = (_to_casadi(block, flat, sx) for block in (sym.z, sym.y, sym.m))
    args, arg_names = [x, w, u, e, p], ["x", "w", "u", "e", "p"]
    dynamics = casadi.Function("dynamics", args, [xdot], arg_names, ["xdot"])
    outputs = casadi.Function("outputs", args, [z, y, m], arg_names, ["z", "y", "m"])
    blocks = []
    rows = {"states": xdot, "performance": z, "measured": y, "monitor": m}
    cols = {"states": x, "disturbances": w, "controls": u}
    for block in LINEAR_BLOCKS:
        row_group, col_group = names.MATRIX_BLOCKS[block]
        jac = casadi.jacobian(rows[row_group], cols[col_group])
        blocks.append(casadi.substitute(jac, casadi.vertcat(x, w, u, e),
                                        casadi.SX.zeros(casadi.vertcat(x, w, u, e).shape)))
    linear = casadi.Function("linear", [p], blocks, ["p"], list(LINEAR_BLOCKS))
    preloads = _to_casadi(sym.statics, sym.p, [p[i] for i in range(p.shape[0])])
    statics = casadi.Function("statics", [p], [preloads], ["p"], ["preloads"])
    return {"dynamics": dynamics, "outputs": outputs, "linear": linear, "statics": statics,
            "uncertain": uncertain_function(model)}


def uncertain_function(model: str):
    """CasADi ``uncertain(p, ranges) -> (A, B, C, D)``: the LFT of :mod:`derivations.uncertainty`.

    ``ranges`` is ``(minus, plus)`` of each parameter of ``derivations.uncertainty.UNCERTAIN``,
    flattened in that order; the augmented plant has inputs ``(pi, w, u)`` and outputs
    ``(zeta, z, y, m)`` (see :mod:`symsusp.model.uncertainty`).  A zero-width range
    (``minus + plus = 0``) gives an inert block (``kappa = c = 0``) instead of ``0/0``.
    """
    import casadi
    import sympy as sp

    from derivations import uncertainty
    from derivations.symbols import PARAMS

    lft = uncertainty.build(model)
    p = casadi.SX.sym("p", len(PARAMS))
    ranges = casadi.SX.sym("ranges", 2 * len(lft.blocks))
    p_sx = [p[i] for i in range(p.shape[0])]
    coefficient_sx = []
    for k, block in enumerate(lft.blocks):
        minus, plus = ranges[2 * k], ranges[2 * k + 1]
        rng = uncertainty.RANGES[block.name]
        values = _to_casadi(sp.Matrix([block.kappa, block.c]), rng, [minus, plus])
        width = minus + plus
        coefficient_sx += [casadi.if_else(width > 0, values[0], 0),
                           casadi.if_else(width > 0, values[1], 0)]
    symbols = PARAMS + tuple(s for b in lft.blocks for s in b.symbols)
    out = []
    for matrix in (lft.A, lft.B, lft.C, lft.D):
        flat = _to_casadi(sp.Matrix(list(matrix.T)), symbols, p_sx + coefficient_sx)
        out.append(casadi.reshape(flat, matrix.rows, matrix.cols))  # column-major, as .T
    return casadi.Function("uncertain", [p, ranges], out, ["p", "ranges"], ["A", "B", "C", "D"])


def _npy_bytes(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, np.ascontiguousarray(array, dtype=np.float64), allow_pickle=False)
    return buffer.getvalue()


def expressions_hash(model: str) -> str:
    """SHA-256 of the ``srepr`` of the model's symbolic expressions (order-stable)."""
    import sympy as sp

    from derivations import models, uncertainty

    sym = models.build(model)
    exprs = [sym.f, sym.z, sym.y, sym.m, sym.statics] + uncertainty.expressions(model)
    text = "\n".join(sp.srepr(block) for block in exprs)
    return _sha256(text.encode())


def uncertain_markdown(model: str) -> str:
    """Human-readable rendering of the LFT pull-out of ``model`` (one row per block)."""
    from derivations import uncertainty

    lft = uncertainty.build(model)
    xi = (list(names.states(model)) + list(names.disturbances(model))
          + list(names.controls(model)) + ["dd" + c for c in names.COORDINATES])
    rows = ["mass row " + c for c in names.COORDINATES] + \
        [f"d/dt {n}" for n in names.states(model)] + list(names.outputs(model))
    lines = [f"# `{model}`: uncertain plant as an LFT", "",
             "Generated by `symsusp generate` from `derivations/uncertainty.py`; do not edit.",
             "", "Implicit linear form `J(p) xi`, `xi = (x, w, u, q'')`. Each uncertain parameter",
             "enters as `dJ/dp = u v^T` (rank one): perturbation output `zeta = v^T xi - c pi`,",
             "input `pi = delta zeta`, entering the rows `u` with gain `kappa`;",
             "`p(delta) = p0 + kappa delta / (1 + c delta)`.", "",
             "| block | size | v^T xi (what the parameter multiplies) | rows u | kappa | c |",
             "|---|---|---|---|---|---|"]
    for b in lft.blocks:
        v = " + ".join(f"({b.cols[j]})*{xi[j]}" for j in range(len(xi)) if b.cols[j] != 0)
        u = ", ".join(f"{rows[i]}: {b.rows[i]}" for i in range(len(rows)) if b.rows[i] != 0)
        lines.append(f"| `{b.name}` | 1 | `{v}` | {u} | `{b.kappa}` | `{b.c}` |")
    return "\n".join(lines) + "\n"


def symbolic_markdown(model: str) -> str:
    """Human-readable rendering of the symbolic Jacobians of ``model`` (nonzero entries)."""
    from derivations import models

    sym = models.build(model)
    jac = models.jacobians(sym)
    lines = [f"# `{model}`: symbolic linear model", "",
             "Generated by `symsusp generate` from `derivations/`; do not edit.", "",
             "Jacobians of the nonlinear model at the static equilibrium (x = 0, w = 0, u = 0).",
             "Row and column names are those of `symsusp.model.names`.", "",
             "- states: " + ", ".join(f"`{n}`" for n in names.states(model)),
             "- disturbances w: " + ", ".join(f"`{n}`" for n in names.disturbances(model)),
             "- controls u: " + (", ".join(f"`{n}`" for n in names.controls(model)) or "none"),
             "- performance z: " + ", ".join(f"`{n}`" for n in names.performance(model)),
             "- measured y: " + ", ".join(f"`{n}`" for n in names.measured(model)),
             "- monitor: " + (", ".join(f"`{n}`" for n in names.monitor(model)) or "none"), ""]
    for block in LINEAR_BLOCKS:
        row_group, col_group = names.MATRIX_BLOCKS[block]
        rnames, cnames = names.group(model, row_group), names.group(model, col_group)
        matrix = jac[block]
        shape = f"{matrix.shape[0]} x {matrix.shape[1]}"
        lines += [f"## {block} ({row_group} x {col_group}, {shape})", ""]
        entries = [(i, j) for i in range(matrix.shape[0]) for j in range(matrix.shape[1])
                   if matrix[i, j] != 0]
        if not entries:
            lines += ["all zero", ""]
            continue
        lines += ["| row | column | entry |", "|---|---|---|"]
        lines += [f"| `{rnames[i]}` | `{cnames[j]}` | `{matrix[i, j]}` |" for i, j in entries]
        lines.append("")
    return "\n".join(lines)


def model_artefacts(model: str) -> tuple[dict[str, bytes], str]:
    """The artefacts of one model (``{relative path: bytes}``) and its expressions hash."""
    import os
    import tempfile

    defaults = VehicleParams().vector()
    out: dict[str, bytes] = {}
    functions = casadi_functions(model)
    with tempfile.TemporaryDirectory() as tmp:
        for fname in sorted(functions):
            path = os.path.join(tmp, fname + ".casadi")
            functions[fname].save(path)
            with open(path, "rb") as handle:
                out[f"{model}/{fname}.casadi"] = handle.read()
    values = functions["linear"](np.asarray(defaults))
    for block, value in zip(LINEAR_BLOCKS, values, strict=True):
        rows, cols = (len(names.group(model, g)) for g in names.MATRIX_BLOCKS[block])
        out[f"{model}/matrices/{block}.npy"] = _npy_bytes(
            np.asarray(value, dtype=float).reshape(rows, cols))
    out[f"{model}/symbolic.md"] = symbolic_markdown(model).encode()
    out[f"{model}/uncertain.md"] = uncertain_markdown(model).encode()
    return out, expressions_hash(model)


def derive_all(jobs: int | None = None) -> tuple[dict[str, bytes], dict[str, str]]:
    """Artefacts of every model (sorted by path) and the expressions hash of each model.

    The models are independent, so they are derived in ``jobs`` worker processes (default:
    up to 2, this project's reference machine; ``SYMSUSP_JOBS`` overrides, 1 means in this
    process).  Results are collected in :data:`names.MODELS` order, so the output does
    not depend on which worker finishes first.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    from . import appendix_export

    if jobs is None:
        jobs = _jobs_from_env()
    jobs = max(1, min(jobs, len(names.MODELS)))
    results = None
    if jobs > 1 and "fork" in multiprocessing.get_all_start_methods():
        # fork: the workers inherit the imported sympy/CasADi (no second import cost)
        try:
            with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("fork")) as pool:
                results = list(pool.map(model_artefacts, names.MODELS))
        except (OSError, BrokenProcessPool) as exc:  # e.g. no /dev/shm in a sandbox
            logger.info(f"worker processes unavailable ({exc}); deriving in "
                             "this process")
    if results is None:
        results = [model_artefacts(m) for m in names.MODELS]
    items: dict[str, bytes] = {}
    items["__init__.py"] = PACKAGE_MARKER.encode()
    for model_items, _ in results:
        items.update(model_items)
    items.update(appendix_export.artefacts())
    hashes = {m: h for m, (_, h) in zip(names.MODELS, results, strict=True)}
    return dict(sorted(items.items())), hashes


def _jobs_from_env() -> int:
    import os

    raw = os.environ.get("SYMSUSP_JOBS")
    if raw is None:
        return min(2, os.cpu_count() or 1)
    if not raw.isdigit() or int(raw) < 1:
        raise SymsuspError(f"SYMSUSP_JOBS = {raw!r} is not allowed; use a whole number >= 1")
    return int(raw)


def artefacts() -> dict[str, bytes]:
    """Every artefact of ``generated/`` except the manifest, as ``{relative path: bytes}``."""
    return derive_all()[0]


def manifest(items: dict[str, bytes], expressions: dict[str, str] | None = None) -> dict:
    sources = sources_hash()
    if expressions is None:
        expressions = {m: expressions_hash(m) for m in names.MODELS}
    return {
        "format": FORMAT_VERSION,
        "generator": "symsusp generate",
        "derivation_sources_sha256": sources,
        "tools": tool_versions(),
        "expressions_sha256": expressions,
        "element_forces": list(ELEMENT_FORCES),
        "static_forces": list(STATIC_FORCES),
        "artefacts": {rel: {"sha256": _sha256(data), "bytes": len(data),
                            "derivation_sources_sha256": sources["*"]}
                      for rel, data in items.items()},
    }


def generate(out_dir: Path | None = None) -> list[str]:
    """Regenerate ``out_dir`` from the derivations; returns the artefact paths written.

    All artefacts are computed in memory first; only then are they written, each
    atomically, the manifest last (so a failure leaves the previous manifest, which
    ``--check`` then reports as not matching).
    """
    items, expressions = derive_all()
    out_dir = generated_dir() if out_dir is None else Path(out_dir)
    for rel, data in items.items():
        target = out_dir / rel
        if not target.exists() or target.read_bytes() != data:
            files.write_bytes(target, data)
    known = set(items) | {MANIFEST}
    for path in sorted(out_dir.rglob("*")):
        if path.is_file() and path.relative_to(out_dir).as_posix() not in known:
            path.unlink()
    files.write_json(out_dir / MANIFEST, manifest(items, expressions))
    return sorted(items)


def check(out_dir: Path | None = None) -> list[str]:
    """Problems that make ``out_dir`` stale or modified (empty list: up to date).

    Compares every file on disk with what the derivations produce now, and the
    manifest with the current sources and tool versions; each problem names the file.
    """
    out_dir = generated_dir() if out_dir is None else Path(out_dir)
    problems = []
    manifest_path = out_dir / MANIFEST
    if not manifest_path.exists():
        return [f"{manifest_path} is missing; run `symsusp generate`"]
    recorded = json.loads(manifest_path.read_text())
    items, expressions = derive_all()
    current = manifest(items, expressions)
    # The tool versions are information: pyproject allows ranges, and a patch release that
    # leaves every artefact byte-identical must not make generated/ stale.
    old_sources = recorded.get("derivation_sources_sha256", {})
    for rel, digest in current["derivation_sources_sha256"].items():
        if rel != "*" and old_sources.get(rel) != digest:
            problems.append(f"stale: derivation source {rel} changed since the last "
                            "`symsusp generate`")
    for rel, data in items.items():
        path = out_dir / rel
        if not path.exists():
            problems.append(f"missing: generated/{rel}")
            continue
        on_disk = path.read_bytes()
        entry = recorded.get("artefacts", {}).get(rel)
        if entry is None:
            problems.append(f"not in manifest: generated/{rel}")
        elif _sha256(on_disk) != entry["sha256"]:
            problems.append(f"modified: generated/{rel} does not match its manifest hash")
        if on_disk != data:
            problems.append(f"stale: generated/{rel} differs from what the derivations produce now")
    for path in sorted(out_dir.rglob("*")):
        rel = path.relative_to(out_dir).as_posix()
        if path.is_file() and rel not in items and rel != MANIFEST:
            problems.append(f"unexpected file: generated/{rel}")
    if not problems and {k: v for k, v in recorded.items() if k != "tools"} != \
            {k: v for k, v in current.items() if k != "tools"}:
        problems.append("manifest: generated/manifest.json does not match the artefacts")
    return problems
