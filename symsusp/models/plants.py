"""Numeric plants of a model, by model object or name (see :class:`symsusp.models.Model`).

Every model in ``generated/<model>/`` has serialized CasADi functions:

``dynamics(x, w, u, e, p) -> xdot``
    the nonlinear equations of motion (exact kinematics, gravity, spring preloads); ``e``
    are the element forces of the nonlinear simulation (end stops, tyre lift-off), zero in
    the linear model.
``outputs(x, w, u, e, p) -> (z, y, m)``
    performance, measured and monitor outputs.
``linear(p) -> (A, B1, B2, C1, D11, D12, C2, D21, D22, Cm, Dm1, Dm2)``
    the Jacobians of the two functions above at the static equilibrium.
``statics(p) -> preloads``, ``geometry(p)``, ``elements(x, w, p)``, ``uncertain(p, ranges)``
    static preloads; track delays and parameter constraints; what the element forces need;
    the uncertain plant as an LFT.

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

import numpy as np

from .model import MATRIX_BLOCKS, as_model

__all__ = ["plant", "matrices", "default_matrices", "casadi_function", "modes", "LINEAR_BLOCKS"]

LINEAR_BLOCKS: tuple[str, ...] = tuple(MATRIX_BLOCKS)


def casadi_function(model, name: str):
    """The serialized CasADi function ``name`` of ``model`` (a :class:`Model` or a name)."""
    return as_model(model).function(name)


def matrices(model, params=None) -> dict[str, np.ndarray]:
    """Numeric linear blocks ``A, B1, B2, C1, ... Dm2`` of ``model`` at ``params``."""
    return as_model(model).matrices(params)


def default_matrices(model) -> dict[str, np.ndarray]:
    """The blocks stored in ``generated/<model>/matrices/*.npy`` (default parameters)."""
    return as_model(model).default_matrices()


def plant(model, params=None, *, monitor: bool = True):
    """Linear plant of ``model`` as a named :class:`control.StateSpace` (:meth:`Model.plant`)."""
    return as_model(model).plant(params, monitor=monitor)


def modes(model, params=None) -> list[dict]:
    """Natural frequencies [Hz] and damping ratios of the open-loop poles of ``model``."""
    return as_model(model).modes(params)
