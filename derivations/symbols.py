"""Sympy symbols of the half car, named and ordered exactly as in :mod:`symsusp.model.names`.

Nothing here is simplified or reordered: ``PARAMS`` follows ``names.PARAMETERS``, the
state symbols follow ``names.states(model)``.
"""

from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

from symsusp.model import names

#: Time, the one ``dynamicsymbols`` differentiates with respect to.
t = dynamicsymbols._t

#: Model parameters, in the order of ``names.PARAMETERS``; all positive except l_f, l_r
#: (any sign, with l_f + l_r > 0), damping and g (non-negative).
_POSITIVE = {"M_b", "J_y", "m_wf", "m_wr", "k_bf", "k_br", "k_wf", "k_wr", "omega_lpf_f",
             "omega_lpf_r", "zeta_lpf_f", "zeta_lpf_r", "omega_fa_f", "omega_fa_r"}
PARAMS: tuple[sp.Symbol, ...] = tuple(
    sp.Symbol(n, positive=True) if n in _POSITIVE else sp.Symbol(n, real=True)
    for n in names.PARAMETERS
)
P = dict(zip(names.PARAMETERS, PARAMS))


def signal(name: str) -> sp.Symbol:
    """The real sympy symbol of a state, input or output called ``name``."""
    return sp.Symbol(name, real=True)


def signals(names_: tuple[str, ...]) -> tuple[sp.Symbol, ...]:
    """Symbols for a tuple of signal names, in the same order."""
    return tuple(signal(n) for n in names_)
