"""Where symsusp's shipped files are: the built-in ``generated/`` and the stored designs.

Both are package data, read through :mod:`importlib.resources`, so an installed wheel and a
source checkout behave alike.  In the source tree they are the top-level ``generated/``
folder, which ``pyproject.toml`` maps into the package as ``symsusp.generated``, and
``symsusp/data/``.  The documentation pages (``docs/``) are not shipped: building the docs
is work on a source checkout.

Nothing here writes.  :func:`source_checkout` tells whether the package runs from a source
checkout, the only place the commands that rewrite shipped files (``symsusp appendix
--write-docs``, ``symsusp synthesize --tune --save``) may write to.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

__all__ = ["generated_dir", "designs_file", "source_checkout"]


def _path(package: str) -> Path:
    # the package data are plain files in a wheel (zip-safe is off), so this is a real path
    root = importlib.resources.files(package)
    return Path(str(root))


def generated_dir() -> Path:
    """The built-in ``generated/`` folder (models exported by ``symsusp generate``)."""
    return _path("symsusp.generated")


def designs_file() -> Path:
    """The stored default designs, ``symsusp/data/designs.json``."""
    return _path("symsusp") / "data" / "designs.json"


def source_checkout() -> Path | None:
    """The project root if symsusp runs from a source checkout (editable install), else None.

    A checkout is recognized by ``pyproject.toml`` naming the project ``symsusp`` beside
    the package folder.
    """
    root = Path(__file__).resolve().parent.parent
    pyproject = root / "pyproject.toml"
    if pyproject.is_file() and 'name = "symsusp"' in pyproject.read_text(encoding="utf-8"):
        return root
    return None
