"""The normalization of an uncertainty range: one source of truth for derivation and runtime.

An uncertain parameter with nominal ``p0`` and range ``[p0 - minus, p0 + plus]`` is written
``p(delta) = (a + b delta) / (1 + c delta)`` with ``delta`` in ``[-1, 1]``: the bilinear
(linear-fractional) map that sends ``delta = 0`` to the nominal and ``-1, +1`` to the range
ends.  Being an LFT of ``delta`` it keeps the uncertain plant an exact LFT (one ``delta`` per
parameter), and scaling the ``delta`` box about 0 always keeps the nominal inside -- the
reason it is preferred to an affine map about the mid-point of an asymmetric range
(MATLAB's ``ureal`` normalizes non-symmetric ranges the same way).  The derivation applies
:func:`normalization` to sympy symbols, the runtime to numbers.

Examples
--------
>>> from symsusp.ranges import normalized_value
>>> normalized_value(997.0, 85.0, 150.0, -1.0), normalized_value(997.0, 85.0, 150.0, 1.0)
(912.0, 1147.0)
"""

from __future__ import annotations

from .errors import ParameterError

__all__ = ["normalization", "normalized_value"]


def normalization(nominal, minus, plus):
    """Coefficients ``(a, b, c)`` of ``p(delta) = (a + b delta) / (1 + c delta)``.

    For a symmetric range (``minus == plus``) it is the usual affine ``nominal + plus delta``;
    a zero-width range gives ``(nominal, 0, 0)``.  Works on numbers and on sympy symbols.
    """
    if minus + plus == 0:
        return nominal, 0.0, 0.0
    c = (minus - plus) / (minus + plus)
    b = (nominal + plus) * (1 + c) - nominal
    return nominal, b, c


def normalized_value(nominal: float, minus: float, plus: float, delta: float) -> float:
    """Parameter value at normalized uncertainty ``delta`` (see :func:`normalization`)."""
    a, b, c = normalization(nominal, minus, plus)
    denominator = 1 + c * delta
    if denominator <= 0:
        raise ParameterError(
            f"normalized uncertainty delta = {delta!r} is outside the range where the "
            f"parameter map is defined (|delta| < {1 / abs(c):.4g})")
    return (a + b * delta) / denominator
