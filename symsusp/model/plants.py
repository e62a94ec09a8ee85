"""Numeric plants from the artefacts in ``generated/`` (no sympy needed).

Every model in ``generated/<model>/`` has serialized CasADi functions:

``dynamics(x, w, u, e, p) -> xdot``
    the nonlinear equations of motion (exact pitch kinematics, gravity,
    spring preloads); ``e`` are extra element forces used by the nonlinear
    simulation (see :data:`ELEMENT_FORCES`), zero in the linear model.
``outputs(x, w, u, e, p) -> (z, y, m)``
    performance, measured and monitor outputs.
``linear(p) -> (A, B1, B2, C1, D11, D12, C2, D21, D22, Cm, Dm1, Dm2)``
    the Jacobians of the two functions above at the static equilibrium
    ``x = 0, w = 0, u = 0, e = 0``.
``statics(p) -> preloads``
    static strut and tyre forces (see :data:`STATIC_FORCES`).

Examples
--------
>>> import symsusp
>>> P = symsusp.plant("passive")
>>> P.ninputs, P.noutputs, P.nstates
(2, 13, 8)
>>> P.input_labels
['h_f', 'h_r']
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from .. import resources
from ..errors import SymsuspError
from . import names
from .params import VehicleParams

#: Extra element forces ``e`` of the nonlinear model [N]: end-stop force acting
#: like the strut (positive pushes body up and wheel down) and a tyre-force
#: correction acting on the wheel (positive up).  The nonlinear simulation uses
#: them for end stops and tyre lift-off; the linear model has ``e = 0``.
ELEMENT_FORCES: tuple[str, ...] = ("F_stop_f", "F_stop_r", "F_tyre_f", "F_tyre_r")

#: Static preloads returned by ``statics(p)`` [N, positive in compression].
STATIC_FORCES: tuple[str, ...] = ("spring_f0", "spring_r0", "tyre_f0", "tyre_r0")

LINEAR_BLOCKS: tuple[str, ...] = (
    "A", "B1", "B2", "C1", "D11", "D12", "C2", "D21", "D22", "Cm", "Dm1", "Dm2")


def _model_dir(model: str) -> Path:
    names.check_model(model)
    path = resources.generated_dir() / model
    if not path.is_dir():
        raise SymsuspError(
            f"generated/{model} is missing; run `symsusp generate` to create it")
    return path


@functools.lru_cache(maxsize=None)
def casadi_function(model: str, name: str):
    """The serialized CasADi function ``name`` of ``model`` (cached).

    ``name`` is one of ``'dynamics'``, ``'outputs'``, ``'linear'``, ``'statics'``,
    ``'uncertain'`` (see :mod:`symsusp.model.uncertainty`).
    """
    import casadi

    valid = ("dynamics", "outputs", "linear", "statics", "uncertain")
    if name not in valid:
        raise SymsuspError(f"unknown function {name!r}; valid: {', '.join(valid)}")
    path = _model_dir(model) / f"{name}.casadi"
    if not path.exists():
        raise SymsuspError(f"{path} is missing; run `symsusp generate`")
    return casadi.Function.load(str(path))


def _params(params: VehicleParams | None) -> VehicleParams:
    return VehicleParams() if params is None else params


def matrices(model: str, params: VehicleParams | None = None) -> dict[str, np.ndarray]:
    """Numeric linear blocks ``A, B1, B2, C1, ... Dm2`` of ``model`` at ``params``.

    Evaluated from the CasADi ``linear`` function; shapes follow
    :data:`symsusp.model.names.MATRIX_BLOCKS` (a block may have zero rows/columns).
    """
    f = casadi_function(model, "linear")
    values = f(np.asarray(_params(params).vector()))
    values = values if isinstance(values, tuple) else (values,)
    out = {}
    for block, value in zip(LINEAR_BLOCKS, values):
        rows, cols = (len(names.group(model, g)) for g in names.MATRIX_BLOCKS[block])
        out[block] = np.asarray(value, dtype=float).reshape(rows, cols)
    return out


def default_matrices(model: str) -> dict[str, np.ndarray]:
    """The numeric blocks stored in ``generated/<model>/matrices/*.npy`` (default parameters)."""
    folder = _model_dir(model) / "matrices"
    return {block: np.load(folder / f"{block}.npy") for block in LINEAR_BLOCKS}


def plant(model: str, params: VehicleParams | None = None, *, monitor: bool = True):
    """Linear plant of ``model`` as a named :class:`control.StateSpace`.

    Inputs are ``w`` then ``u`` (:func:`symsusp.model.names.inputs`); outputs are
    ``z``, ``y`` and, if ``monitor``, the actuator force/speed monitors
    (:func:`symsusp.model.names.outputs`).  States carry the names of
    :func:`symsusp.model.names.states`.

    Parameters
    ----------
    model : str
        One of :data:`symsusp.model.names.MODELS`.
    params : VehicleParams, optional
        Parameters; the thesis defaults if omitted.
    monitor : bool
        Include the monitor outputs (actuator force and speed).
    """
    import control

    m = matrices(model, params)
    B = np.hstack([m["B1"], m["B2"]])
    rows = [("C1", "D11", "D12"), ("C2", "D21", "D22")]
    out_names = names.performance(model) + names.measured(model)
    if monitor:
        rows.append(("Cm", "Dm1", "Dm2"))
        out_names += names.monitor(model)
    C = np.vstack([m[c] for c, _, _ in rows])
    D = np.vstack([np.hstack([m[d1], m[d2]]) for _, d1, d2 in rows])
    return control.ss(m["A"], B, C, D, states=list(names.states(model)),
                      inputs=list(names.inputs(model)), outputs=list(out_names),
                      name=model)


def modes(model: str, params=None) -> list[dict]:
    """Natural frequencies [Hz] and damping ratios of the open-loop poles of ``model``."""
    A = matrices(model, params)["A"]
    eig = np.linalg.eigvals(A)
    out = []
    for lam in sorted(eig, key=lambda v: (abs(v), v.imag)):
        if lam.imag < 0:
            continue
        wn = abs(lam)
        out.append({"pole": [float(lam.real), float(lam.imag)],
                    "frequency_hz": float(wn / (2 * np.pi)),
                    "damping_ratio": float(-lam.real / wn) if wn > 0 else 1.0,
                    "oscillatory": bool(lam.imag > 0)})
    return out
