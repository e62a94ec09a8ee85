"""``symsusp reproduce``: the whole study in one command.

Stages, in order (:data:`STAGES`): check that ``generated/`` is fresh, the appendix
cross-check, the passive baseline, both H-infinity designs, the closed-loop simulations on
all roads, the mu-analysis, the report.  Each stage returns a JSON-serializable fragment of
``results.json`` and the figures it drew; its fragment is written to
``<out>/stages/<stage>.json`` as soon as it finishes, so a failed stage leaves what finished
before it intact.  ``results.json`` and the report are written last.  Everything is written
atomically; nothing that depends on the clock goes into ``results.json`` (wall times go to
``timings.json``), so two runs with the same seed give identical ``results.json``.
"""

from __future__ import annotations

import base64
import time
from dataclasses import dataclass, field
from pathlib import Path

from .. import files
from ..errors import SymsuspError
from ..log import stage
from ..models.params import VehicleParams

STAGES = ("generated", "appendix", "passive", "designs", "closed-loop", "robustness", "report")
SIGNIFICANT_DIGITS = 10


@dataclass
class Run:
    """State of one reproduction run."""

    out: Path
    params: VehicleParams
    seed: int
    quick: bool
    results: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)  # (key, relative path without suffix, caption)
    timings: dict = field(default_factory=dict)
    cache: dict = field(default_factory=dict)  # objects shared between stages (not saved)

    @property
    def duration(self) -> float:
        return 10.0 if self.quick else 60.0

    def register(self, key: str, png_path, caption: str) -> None:
        """Record a figure written (PNG + SVG) under ``out/figures`` for the report."""
        rel = Path(png_path).resolve().relative_to(self.out.resolve()).with_suffix("")
        self.figures.append((key, rel.as_posix(), caption))


def rounded(obj, digits: int = SIGNIFICANT_DIGITS):
    """Floats rounded to ``digits`` significant digits, recursively; keys kept in order."""
    import numpy as np

    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        return value if value == 0 or not np.isfinite(value) else float(f"{value:.{digits}g}")
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, dict):
        return {str(k): rounded(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [rounded(v, digits) for v in obj]
    if isinstance(obj, np.ndarray):
        return rounded(obj.tolist(), digits)
    return obj


def provenance(run: Run) -> dict:
    """Parameters, seeds, tool versions and generated/ hashes: what a result depends on."""
    import json
    import platform

    import casadi
    import control
    import numpy
    import scipy
    import slycot
    import sympy

    from .. import resources

    manifest = json.loads((resources.generated_dir() / "manifest.json").read_text())
    return {
        "seed": run.seed,
        "quick": run.quick,
        "duration_s": run.duration,
        "parameters": run.params.as_dict(),
        "uncertainty": {k: list(v) for k, v in run.params.uncertainty.items()},
        "noise": dict(run.params.noise),
        "unmodelled_gain": run.params.unmodelled_gain,
        "tools": {"python": platform.python_version(), "numpy": numpy.__version__,
                  "scipy": scipy.__version__, "sympy": sympy.__version__,
                  "casadi": casadi.__version__, "control": control.__version__,
                  "slycot": slycot.__version__},
        "generated": {"derivation_sources_sha256": manifest["derivation_sources_sha256"]["*"],
                      "artefacts": {k: v["sha256"] for k, v in manifest["artefacts"].items()}},
    }


def _stage_functions():
    from . import stages as s

    return {"generated": s.generated, "appendix": s.appendix, "passive": s.passive,
            "designs": s.designs, "closed-loop": s.closed_loop, "robustness": s.robustness,
            "report": s.report}


def run(out: str | Path, *, params: VehicleParams, seed: int = 0, quick: bool = False) -> Run:
    """Run every stage; raises :class:`SymsuspError` naming the stage that failed."""
    state = Run(out=Path(out), params=params, seed=seed, quick=quick)
    functions = _stage_functions()
    for index, name in enumerate(STAGES, 1):
        label = f"stage {index}/{len(STAGES)}: {name}"
        start = time.perf_counter()
        try:
            with stage(label):
                fragment = functions[name](state)
        except SymsuspError as exc:
            raise SymsuspError(f"reproduce stopped: stage '{name}' failed: {exc}. The stages "
                               f"before it are in {state.out}/stages/") from None
        except Exception as exc:  # a bug, but the user still needs to know where
            raise SymsuspError(f"reproduce stopped: stage '{name}' failed with "
                               f"{type(exc).__name__}: {exc}. The stages before it are in "
                               f"{state.out}/stages/") from exc
        state.timings[name] = time.perf_counter() - start
        if fragment is not None:
            state.results[name] = rounded(fragment)
            files.write_json(state.out / "stages" / f"{name}.json", state.results[name])
    return state


def finish(state: Run) -> None:
    """Write results.json (with provenance) and timings.json."""
    doc = {"provenance": rounded(provenance(state)), **state.results,
           "figures": {key: {"png": f"{rel}.png", "svg": f"{rel}.svg", "caption": caption}
                       for key, rel, caption in state.figures}}
    files.write_json(state.out / "results.json", doc)
    total = sum(state.timings.values())
    files.write_json(state.out / "timings.json", {
        "total_s": total, "stages_s": state.timings,
        "share": {k: v / total for k, v in state.timings.items()} if total else {}})


def embed_png(path: Path) -> str:
    """A PNG as a data URI, for the self-contained HTML report."""
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")
