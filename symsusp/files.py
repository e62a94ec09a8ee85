"""Files written completely or not at all, and the one JSON policy of the project.

* :func:`write_bytes` / :func:`write_text` / :func:`write_json` write through a temporary
  sibling and an atomic rename, so a reader never sees half a file.
* :func:`jsonable` is the JSON policy, used for every JSON symsusp writes: numpy scalars
  and arrays become Python numbers and lists, tuples become lists, keys become strings,
  floats are optionally rounded to ``digits`` significant digits (so a file does not
  change with last-bit noise) and the non-finite floats ``inf``, ``-inf`` and ``nan``,
  which JSON cannot hold, become the strings ``"inf"``, ``"-inf"`` and ``"nan"``.
* :func:`write_figure` saves a matplotlib figure as PNG and SVG deterministically.

Examples
--------
>>> import math
>>> from symsusp.files import jsonable
>>> jsonable({"a": (1.23456789, math.inf)}, digits=3)
{'a': [1.23, 'inf']}
"""

from __future__ import annotations

import io
import json
import math
import os
import secrets
from pathlib import Path
from typing import Any

__all__ = ["write_bytes", "write_text", "write_json", "dumps_json", "jsonable", "write_figure",
           "NON_FINITE"]

#: How the JSON policy writes the non-finite floats.
NON_FINITE = {math.inf: "inf", -math.inf: "-inf"}


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary sibling and an atomic rename.

    The temporary file is created with mode ``0o666``, which the operating system reduces
    by the process umask, as for any new file; nothing global is changed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise
    return path


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def jsonable(obj: Any, digits: int | None = None) -> Any:
    """``obj`` converted by the JSON policy of the module docstring."""
    import numpy as np

    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        if not math.isfinite(value):
            return NON_FINITE.get(value, "nan")
        if digits is None or value == 0:
            return value
        return float(f"{value:.{digits}g}")
    if isinstance(obj, dict):
        return {str(k): jsonable(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, digits) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), digits)
    return obj


def dumps_json(obj: Any, digits: int | None = None) -> str:
    """Deterministic JSON of ``jsonable(obj, digits)``: sorted keys, two-space indent, newline."""
    return json.dumps(jsonable(obj, digits), indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_json(path: str | os.PathLike, obj: Any, digits: int | None = None) -> Path:
    """Write ``obj`` as deterministic JSON (:func:`dumps_json`) to ``path`` atomically."""
    return write_text(path, dumps_json(obj, digits))


def write_figure(fig, path_without_suffix: str | os.PathLike, formats=("png", "svg"),
                 dpi: int = 110) -> list[Path]:
    """Save a matplotlib figure in each format, atomically and deterministically.

    No date in the metadata and a fixed SVG hash salt (set only for this call), so the
    same figure gives the same bytes.
    """
    import matplotlib

    written = []
    base = Path(path_without_suffix)
    for fmt in formats:
        buffer = io.BytesIO()
        metadata = {"Date": None} if fmt in ("svg", "pdf") else {"Software": None}
        with matplotlib.rc_context({"svg.hashsalt": "symsusp"}):
            fig.savefig(buffer, format=fmt, metadata=metadata, dpi=dpi)
        written.append(write_bytes(base.with_suffix("." + fmt), buffer.getvalue()))
    return written
