"""LTI weights declared as data: what a design declaration writes for a weight.

A :class:`Weight` is read from a TOML value (:func:`Weight.declared`) and built into a named
SISO :class:`control.StateSpace` (:meth:`Weight.system`).  The forms, each a TOML table
(a bare number is a static gain):

``0.07`` or ``{ gain = 0.07 }``
    a static gain.
``{ num = [0.8, 40.0], den = [1.0, 500.0] }``
    a transfer function, coefficients in descending powers of ``s`` (or of ``z`` with
    ``dt``), times ``gain`` (default 1).
``{ zeros = [-50.0], poles = [-500.0], gain = 0.8 }``
    zeros, poles [rad/s] and the gain ``k`` of ``k prod(s - z) / prod(s - p)`` (MATLAB's
    ``zpk``); complex roots as ``[re, im]`` pairs, each with its conjugate.
``{ makeweight = [0.40, 15.0, 3.0] }``
    MATLAB's first-order ``makeweight(dcgain, wc, hfgain)``: DC gain ``dcgain``,
    high-frequency gain ``hfgain`` and ``|W(j wc)| = 1`` (``dcgain < 1 < hfgain`` or the
    reverse); ``{ makeweight = [dc, [freq, mag], hf] }`` puts the magnitude ``mag`` at
    ``freq`` instead.  The weight is ``(hf s + w0 dc) / (s + w0)``.
``{ A = [[...]], B = [[...]], C = [[...]], D = [[...]] }``
    a state-space realization (one input, one output), times ``gain``.
``{ shape = "iso2631-second", gain = 1.0 }``
    a named weight of :mod:`symsusp.design.weights`: :data:`SHAPES`.

Modifiers: ``gain`` multiplies every form; ``invert = true`` takes the inverse (MATLAB's
``beta / HandlingTarget``: the declared target shape inverted), which must be biproper and
minimum phase; ``dt = T`` makes the weight discrete (coefficients in ``z``, sample time
``T`` [s]).  Everything is checked when the weight is read, and errors name the field.

Examples
--------
>>> from symsusp.design.lti import Weight
>>> W = Weight.declared({"makeweight": [0.4, 15.0, 3.0]}, "weight")
>>> G = W.system("u", "d_u")
>>> round(float(abs(G(0.0))), 6), round(float(abs(G(15.0j))), 6), round(float(abs(G(1e9j))), 4)
(0.4, 1.0, 3.0)
>>> Weight.declared({"num": [1.0, 80.0], "den": [1.0, 8.0], "invert": True}, "w").poles()
array([-80.])
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import DesignError

__all__ = ["Weight", "SHAPES", "makeweight"]

#: Named weights (``shape = ...``) and what they are.
SHAPES = {
    "iso2631-second": "the thesis' second-order ISO 2631 fit (3.12) of a comfort weight",
    "iso2631-fifth": "the fifth-order ISO 2631 fit (3.1)",
    "thesis-tyre": "the thesis' tyre-compression weight (3.13)",
    "thesis-effort": "the thesis' actuator-effort weight (3.14), zeros at 30 Hz, poles at 200 Hz",
    "thesis-unmodelled": "the thesis' unmodelled-dynamics weight, the repaired eq. (3.9)",
    "road-smooth": "the smooth road's shaping filter (unit-intensity noise -> height)",
    "road-rough": "the rough road's shaping filter (unit-intensity noise -> height)",
}
_FORMS = ("num", "zeros", "makeweight", "A", "shape")
_KEYS = {"num", "den", "zeros", "poles", "makeweight", "A", "B", "C", "D", "shape", "gain",
         "invert", "dt"}


def _fail(where: str, value, allowed: str):
    raise DesignError(f"{where} = {value!r} is not allowed; {allowed}")


def _real(where: str, value, *, positive: bool = False, nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or (positive and not value > 0) \
            or (nonnegative and value < 0):
        what = " > 0" if positive else " >= 0" if nonnegative else ""
        _fail(where, value, f"give a finite number{what}")
    return float(value)


def _vector(where: str, value, *, nonempty: bool = True) -> tuple[float, ...]:
    if not isinstance(value, list) or (nonempty and not value):
        _fail(where, value, "give a list of numbers" + (" (at least one)" if nonempty else ""))
    return tuple(_real(f"{where}[{i}]", v) for i, v in enumerate(value))


def _roots(where: str, value) -> tuple[complex, ...]:
    """Real roots as numbers, complex ones as ``[re, im]`` pairs with their conjugates."""
    if not isinstance(value, list):
        _fail(where, value, "give a list of roots (numbers, or [re, im] pairs)")
    out = []
    for i, r in enumerate(value):
        if isinstance(r, list):
            if len(r) != 2:
                _fail(f"{where}[{i}]", r, "give a complex root as [re, im]")
            out.append(complex(_real(f"{where}[{i}][0]", r[0]), _real(f"{where}[{i}][1]", r[1])))
        else:
            out.append(complex(_real(f"{where}[{i}]", r), 0.0))
    poly = np.poly(out) if out else np.ones(1)
    if np.max(np.abs(np.imag(poly)), initial=0.0) > 1e-9 * np.max(np.abs(poly)):
        _fail(where, value, "give every complex root together with its conjugate")
    return tuple(out)


def _matrix(where: str, value, shape: tuple[int | None, int | None]) -> np.ndarray:
    if not isinstance(value, list) or not all(isinstance(r, list) for r in value):
        _fail(where, value, "give a matrix as a list of rows")
    rows = [[_real(f"{where}[{i}][{j}]", v) for j, v in enumerate(r)] for i, r in enumerate(value)]
    widths = {len(r) for r in rows}
    if len(widths) > 1:
        _fail(where, value, "give rows of equal length")
    m = np.array(rows, dtype=float).reshape(len(rows), widths.pop() if widths else 0)
    for k, n in enumerate(shape):
        if n is not None and m.shape[k] != n:
            _fail(where, value, f"give a {shape[0] if shape[0] is not None else 'n'} x "
                                f"{shape[1] if shape[1] is not None else 'n'} matrix "
                                f"(it is {m.shape[0]} x {m.shape[1]})")
    return m


def makeweight(dcgain: float, crossover, hfgain: float) -> tuple[tuple[float, ...],
                                                                  tuple[float, ...]]:
    """Numerator and denominator of MATLAB's first-order ``makeweight``.

    ``crossover`` is ``wc`` (``|W(j wc)| = 1``) or ``(freq, mag)`` (``|W(j freq)| = mag``);
    ``mag`` must lie strictly between ``dcgain`` and ``hfgain``.

    Examples
    --------
    MATLAB's ``makeweight(100, 10, 0.1)`` is ``(0.1 s + 9.95) / (s + 0.0995)`` (to the
    three digits it prints):

    >>> num, den = makeweight(100.0, 10.0, 0.1)
    >>> [round(v, 4) for v in num], [round(v, 4) for v in den]
    ([0.1, 9.9504], [1.0, 0.0995])
    """
    where = "makeweight"
    dc = _real(f"{where}[0] (dcgain)", dcgain, positive=True)
    hf = _real(f"{where}[2] (hfgain)", hfgain, positive=True)
    if isinstance(crossover, (list, tuple)):
        if len(crossover) != 2:
            _fail(f"{where}[1]", crossover, "give wc, or [freq, mag]")
        freq = _real(f"{where}[1][0] (freq)", crossover[0], positive=True)
        mag = _real(f"{where}[1][1] (mag)", crossover[1], positive=True)
    else:
        freq, mag = _real(f"{where}[1] (wc)", crossover, positive=True), 1.0
    if not (min(dc, hf) < mag < max(dc, hf)):
        _fail(where, [dcgain, crossover, hfgain],
              f"the magnitude {mag:g} at {freq:g} rad/s must lie strictly between the DC gain "
              f"{dc:g} and the high-frequency gain {hf:g}")
    w0 = freq * math.sqrt((mag**2 - hf**2) / (dc**2 - mag**2))
    return (hf, w0 * dc), (1.0, w0)


@dataclass(frozen=True)
class Weight:
    """A declared SISO weight: a transfer function ``num/den`` or a realization.

    Build one with :meth:`declared`; :attr:`declaration` is the TOML value it was read from
    (normalized), so a weight written back (:meth:`symsusp.design.problem.DesignProblem.to_toml`)
    reads the same.
    """

    num: tuple[float, ...] = ()
    den: tuple[float, ...] = ()
    ss: tuple[tuple[tuple[float, ...], ...], ...] | None = None
    shape: str = ""
    gain: float = 1.0
    dt: float = 0.0
    declaration: object = field(default=None, compare=False)

    @classmethod
    def declared(cls, value, where: str) -> Weight:
        """The weight of a TOML value (see the module docs); errors name ``where``."""
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return cls(num=(1.0,), den=(1.0,), gain=_real(where, value, nonnegative=True),
                       declaration=float(value))
        if not isinstance(value, Mapping):
            _fail(where, value, "give a number (a static gain) or a table with one of "
                                + ", ".join(_FORMS) + " (see symsusp.design.lti)")
        unknown = sorted(set(value) - _KEYS)
        if unknown:
            _fail(f"{where}.{unknown[0]}", value[unknown[0]],
                  f"a weight's fields are {', '.join(sorted(_KEYS))}")
        forms = [f for f in _FORMS if f in value]
        if len(forms) > 1:
            _fail(where, dict(value), f"give one form, not {' and '.join(forms)}")
        gain = _real(f"{where}.gain", value.get("gain", 1.0), nonnegative=True)
        dt = _real(f"{where}.dt", value.get("dt", 0.0), nonnegative=True)
        invert = value.get("invert", False)
        if not isinstance(invert, bool):
            _fail(f"{where}.invert", invert, "give true or false")
        form = forms[0] if forms else "gain"
        _no_extra(where, value, form)
        if form == "shape":
            if dt or invert:
                _fail(where, dict(value), "a named shape takes only gain (no dt, no invert)")
            shape = value["shape"]
            if shape not in SHAPES:
                _fail(f"{where}.shape", shape, f"use one of {', '.join(SHAPES)}")
            return cls(shape=shape, gain=gain, declaration=dict(value))
        if form == "A":
            if invert:
                _fail(f"{where}.invert", invert, "a state-space weight cannot be inverted here; "
                                                 "give it as num/den or zeros/poles")
            weight = cls(ss=_state_space(where, value), gain=gain, dt=dt,
                         declaration=dict(value))
            weight._check_stable(where)
            return weight
        num, den = _coefficients(where, value, form)
        if invert:
            num, den = _inverse(where, value, num, den)
            gain = 1.0 / gain if gain else _fail(f"{where}.gain", 0.0, "an inverted weight "
                                                                       "needs a gain > 0")
        weight = cls(num=num, den=den, gain=gain, dt=dt, declaration=dict(value))
        weight._check_stable(where)
        return weight

    # ------------------------------------------------------------------ numbers
    def system(self, inp: str, out: str):
        """The weight as a named SISO :class:`control.StateSpace` (``inp`` -> ``out``)."""
        import control  # imported where used: reading a declaration stays light

        from . import weights

        if self.shape:
            return _shape(self.shape, self.gain, inp, out)
        if self.ss is not None:
            A, B, C, D = (np.array(m, dtype=float).reshape(_ss_shape(self.ss, k))
                          for k, m in enumerate(self.ss))
            n = A.shape[0]
            return control.ss(A, self.gain * B, C, self.gain * D, dt=self.dt, inputs=[inp],
                              outputs=[out], states=[f"{out}.x{i}" for i in range(n)] or None,
                              name=f"W_{out}")
        sys = weights._siso(self.num, self.den, self.gain, inp, out)
        if self.dt:
            return control.ss(sys.A, sys.B, sys.C, sys.D, dt=self.dt, inputs=[inp],
                              outputs=[out], states=sys.state_labels if sys.nstates else None,
                              name=sys.name)
        return sys

    def poles(self) -> np.ndarray:
        """The weight's poles (rad/s, or in z with ``dt``): the roots of the denominator, or
        the eigenvalues of the realization (a named shape's, of its system)."""
        if self.shape:
            return np.linalg.eigvals(np.atleast_2d(self.system("u", "y").A))
        if self.ss is not None:
            return np.linalg.eigvals(np.array(self.ss[0], dtype=float).reshape(
                _ss_shape(self.ss, 0))) if self.ss[0] else np.zeros(0)
        den = np.trim_zeros(np.array(self.den, dtype=float), "f")
        return np.roots(den) if den.size > 1 else np.zeros(0)

    def _check_stable(self, where: str) -> None:
        p = self.poles()
        unstable = p[np.abs(p) >= 1.0] if self.dt else p[p.real >= 0.0]
        if unstable.size:
            _fail(where, self.declaration,
                  f"a weight must be stable; it has poles at {', '.join(f'{v:.4g}' for v in unstable)}"
                  + (" (|z| >= 1)" if self.dt else " (Re s >= 0)"))


def _no_extra(where: str, value: Mapping, form: str) -> None:
    allowed = {"gain", "invert", "dt"} | {"num": {"num", "den"}, "zeros": {"zeros", "poles"},
                                          "makeweight": {"makeweight"}, "A": set("ABCD"),
                                          "shape": {"shape"}, "gain": set()}[form]
    extra = sorted(set(value) - allowed)
    if extra:
        _fail(f"{where}.{extra[0]}", value[extra[0]],
              f"the {form} form takes {', '.join(sorted(allowed))}")


def _coefficients(where: str, value: Mapping, form: str):
    if form == "gain":
        return (1.0,), (1.0,)
    if form == "num":
        if "den" not in value:
            _fail(where, dict(value), "give den with num")
        num = _vector(f"{where}.num", value["num"])
        den = _vector(f"{where}.den", value["den"])
        if den[0] == 0.0:
            _fail(f"{where}.den", value["den"], "the leading coefficient must not be 0")
        if len(np.trim_zeros(np.array(num), "f")) > len(den):
            _fail(where, dict(value), "the weight must be proper (num of at most den's degree)")
        return num, den
    if form == "zeros":
        zeros = _roots(f"{where}.zeros", value["zeros"])
        poles = _roots(f"{where}.poles", value.get("poles", []))
        if len(zeros) > len(poles):
            _fail(where, dict(value), "the weight must be proper (no more zeros than poles)")
        return (tuple(float(v) for v in np.real(np.poly(zeros))) if zeros else (1.0,),
                tuple(float(v) for v in np.real(np.poly(poles))) if poles else (1.0,))
    if value.get("dt"):
        _fail(f"{where}.dt", value["dt"], "makeweight is continuous-time here; give a discrete "
                                          "weight as num/den or zeros/poles in z")
    mw = value["makeweight"]
    if not isinstance(mw, list) or len(mw) != 3:
        _fail(f"{where}.makeweight", mw, "give [dcgain, wc, hfgain] or [dcgain, [freq, mag], "
                                         "hfgain]")
    try:
        return makeweight(*mw)
    except DesignError as exc:
        raise DesignError(f"{where}.{exc}") from None


def _inverse(where: str, value: Mapping, num, den):
    n = np.trim_zeros(np.array(num, dtype=float), "f")
    if n.size != len(den):
        _fail(f"{where}.invert", True, "only a biproper weight (as many zeros as poles) can be "
                                       "inverted: its inverse must be proper")
    zeros = np.roots(n) if n.size > 1 else np.array([])
    if np.any(zeros.real >= 0) if not value.get("dt") else np.any(np.abs(zeros) >= 1):
        _fail(f"{where}.invert", True, "only a minimum-phase weight can be inverted: its "
                                       "inverse must be stable")
    return tuple(float(v) for v in den), tuple(float(v) for v in n)


def _ss_shape(ss, k: int) -> tuple[int, int]:
    n = len(ss[0])
    return [(n, n), (n, 1), (1, n), (1, 1)][k]


def _state_space(where: str, value: Mapping):
    missing = [k for k in "ABCD" if k not in value]
    if missing:
        _fail(where, dict(value), f"a state-space weight needs A, B, C and D ({', '.join(missing)} "
                                  "missing)")
    A = _matrix(f"{where}.A", value["A"], (None, None))
    n = A.shape[0]
    if A.shape[1] != n:
        _fail(f"{where}.A", value["A"], "give a square matrix")
    B = _matrix(f"{where}.B", value["B"], (n, 1))
    C = _matrix(f"{where}.C", value["C"], (1, n))
    D = _matrix(f"{where}.D", value["D"], (1, 1))
    return tuple(tuple(tuple(float(v) for v in row) for row in m) for m in (A, B, C, D))


def _shape(shape: str, gain: float, inp: str, out: str):
    import control

    from ..sim import roads
    from . import weights

    if shape.startswith("road-"):
        f = roads.shaping_filter(shape[5:])
        return control.ss(f.A, gain * f.B, f.C, gain * f.D, inputs=[inp], outputs=[out],
                          states=[f"{out}.h"], name=f"W_{out}")
    build = {"iso2631-second": weights.iso2631_second, "iso2631-fifth": weights.iso2631_fifth,
             "thesis-tyre": weights.tyre, "thesis-effort": weights.effort,
             "thesis-unmodelled": weights.unmodelled}[shape]
    return build(gain, inp, outputs=[out])
