"""The registered models as test parameters, the expensive ones marked ``slow``.

The cost of the symbolic work (derivation, LFT, rational closure checks) grows steeply
with the number of states: the 7-DOF full car (14 states, 18 with its actuators) takes
about ten seconds per derivation where a half car (8 to 12 states) takes one or two.
Such models run in the slow part of the suite (CI runs both parts); the marking follows
the size, not a model's name.
"""

from __future__ import annotations

import pytest

import symsusp

#: Models with more states than this are marked slow in symbolic tests.
SLOW_STATES = 12


#: For the tests that simplify whole models (equilibrium for all parameters, energy, exact
#: block sizes): only models this small stay in the fast part (the quarter cars).
SMALL_STATES = 5


def by_cost(names=None, *, above: int = SLOW_STATES) -> list:
    """``names`` (default: every registered model) as parameters; those with more than
    ``above`` states marked slow."""
    names = symsusp.model_names() if names is None else names
    return [pytest.param(n, marks=pytest.mark.slow)
            if len(symsusp.model(n).states) > above else n for n in names]
