"""The designs a generated folder knows: built-in declarations and a workspace's own.

* The built-in ``generated/`` knows the built-in declarations, ``symsusp/data/designs/*.toml``
  (the thesis' slow- and full-active designs, the variant beyond the thesis, the quarter and
  full car).
* A workspace's generated folder (:func:`symsusp.workspace.of_generated`) knows the
  declarations in the workspace's ``designs/`` folder.

A design's name is its file's stem (``NAME.params.toml`` beside it is a parameter file, not
a declaration).  The *default design* of a model is the declaration named
like the model; a model without one takes the thesis' weights with
:meth:`~symsusp.design.genplant.WeightSpec.thesis_like` gains (and says so in the log).

Examples
--------
>>> from symsusp.design import catalog
>>> sorted(catalog.designs())[:3]
['full-active', 'full-car-active', 'quarter-car-active']
>>> catalog.design("slow-active-lpf-effort").model
'slow-active'
"""

from __future__ import annotations

import functools
from pathlib import Path

from .. import resources, workspace
from ..errors import DesignError
from ..log import logger
from ..models import generated as generated_mod
from ..models.model import Model, as_model
from . import problem as problem_mod
from .problem import DesignProblem
from .weightspec import WeightSpec

__all__ = ["designs", "design", "default_problem", "designs_folder", "builtin_folder",
           "problem_of", "variant_names"]


#: Parameter files that travel with a design (``NAME.params.toml``) are not declarations.
PARAMS_SUFFIX = ".params.toml"


def builtin_folder() -> Path:
    """The built-in declarations, ``symsusp/data/designs/``."""
    return resources.designs_file().with_name("designs")


def _folder(generated) -> Path:
    return Path(generated_mod.folder(generated)).resolve()


def designs_folder(generated=None) -> Path | None:
    """The folder of the declarations a generated folder knows (None: none)."""
    folder = _folder(generated)
    if folder == _folder(None):
        return builtin_folder()
    ws = workspace.of_generated(folder)
    return None if ws is None else ws.designs


@functools.lru_cache(maxsize=128)
def _read(path: str, stamp: float, generated: str) -> DesignProblem:
    return problem_mod.load(path, generated=generated)


def designs(generated=None) -> dict[str, DesignProblem]:
    """Every declaration the generated folder knows, by name (sorted)."""
    folder = designs_folder(generated)
    if folder is None or not folder.is_dir():
        return {}
    gen = str(_folder(generated))
    out = {}
    for path in sorted(folder.glob("*.toml"), key=lambda p: p.stem):
        if path.name.endswith(PARAMS_SUFFIX):  # a parameter file beside its design
            continue
        out[path.stem] = _read(str(path), path.stat().st_mtime, gen)
    return out


def design(name: str, generated=None) -> DesignProblem:
    """The declaration ``name`` (a :class:`DesignError` names the known ones)."""
    known = designs(generated)
    if not isinstance(name, str) or name not in known:
        where = designs_folder(generated)
        raise DesignError(f"unknown design {name!r}; the designs of "
                          f"{where if where else 'this generated folder'} are: "
                          f"{', '.join(known) or '(none)'}")
    return known[name]


def variant_names(generated=None) -> tuple[str, ...]:
    """Declared designs not named like their model (the built-in designs beyond the thesis:
    ``slow-active-lpf-effort``)."""
    return tuple(n for n, p in designs(generated).items() if n != p.model)


def default_problem(model) -> DesignProblem:
    """The default design of ``model``: its declaration; else the role gains of the default
    design of a model of its family with the same command units (the half car's ideal
    full-active takes full-active's); else the thesis' weights."""
    model = as_model(model)
    known = designs(model.folder)
    if model.name in known:
        return known[model.name]
    units = {a.unit for a in model.actuators}
    for name, p in known.items():
        if name != p.model or not p.is_default:
            continue
        sibling = as_model(p.model, model.folder)
        if sibling.family == model.family and {a.unit for a in sibling.actuators} == units:
            return problem_mod.from_spec(model, p.spec)
    logger.info(f"{model.name}: no design declared under its name; using the thesis' weights "
                "with WeightSpec.thesis_like gains")
    return problem_mod.from_spec(model, WeightSpec.thesis_like(model))


def problem_of(model: Model, spec) -> DesignProblem:
    """``spec`` as a design problem of ``model``: a problem as it is, a WeightSpec as the
    thesis' parametrization, None as the default design."""
    if spec is None:
        return default_problem(model)
    if isinstance(spec, WeightSpec):
        return problem_mod.from_spec(model, spec)
    return spec.check_model(model.name)
