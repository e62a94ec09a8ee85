"""Comparison engine: the thesis' printed models and equations against the derivation.

1. **Coordinates.**  The derived model (:mod:`derivations.models`) is brought into
   the thesis' own state coordinates by an explicit linear change of
   coordinates ``x_thesis = T x_derived`` (:func:`transformation`): the thesis'
   states are reordered, the pitch takes the sign the print uses, the
   slow-active spring seat ``z_act = z_body_point - u'`` (2.17) replaces the
   low-pass output ``u' = s``, the full-active travel ``z_bf - z_wf`` replaces
   ``z_wf``.  Outputs whose sign depends on the pitch convention (pitch
   acceleration and rate) are negated with it.
2. **Pitch convention.**  Each printed model is compared in both conventions
   (``+1``: nose down, (2.11); ``-1``: nose up, (2.18)); the one with fewer
   differences is the one the print uses (:func:`convention`).
3. **Entries.**  Every entry is compared symbolically (``cancel`` of the
   difference) and numerically at the parameters; each difference gets a class
   (:data:`KINDS`).
4. **Consequences.**  Eigenvalues, stability, DC gains and frequency responses
   of the printed model (after only the minimal repairs) against the derived one
   (:func:`consequences`).

Examples
--------
>>> from symsusp import errata
>>> errata.convention("full-active")
1
>>> sorted({d.kind for d in errata.discrepancies("full-active")})
[]
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass

import numpy as np
import sympy as sp

from symsusp.errors import SymsuspError
from symsusp.models.params import VehicleParams

from . import appendix, lagrange, registry
from .appendix import STATES, P, V
from .lagrange import MATRIX_BLOCKS


def _derived(model: str) -> lagrange.Derived:
    """The derivation of the half-car variant ``model``."""
    return lagrange.derive(registry.declaration(model))


def _output_names(model: str, group: str) -> list[str]:
    return [o.name for o in _derived(model).outputs(group)]

#: Classes of a difference between print and derivation.
KINDS: dict[str, str] = {
    "sign": "sign: printed = -derived",
    "sign+subscript": "sign and one wrong subscript/parameter in the same entry",
    "subscript": "wrong subscript/parameter (or, in an equation, wrong variable)",
    "missing-term": "a term (or the whole entry) is missing",
    "extra-term": "a term (or the whole entry) is extra",
    "factor": "a factor is missing or extra in a term",
    "position": "entry printed in the wrong column",
    "other": "differs otherwise",
}

PITCH: dict[int, str] = {
    1: "nose down, (2.11): z_{b_f} = z_b - l_f θ, z_{b_r} = z_b + l_r θ",
    -1: "nose up, (2.18): z_{b_f} = z_b + l_f θ, z_{b_r} = z_b - l_r θ",
}

#: Parameter symbols -> the thesis' LaTeX, for rendering derived expressions.
THESIS_SYMBOL_NAMES: dict[sp.Symbol, str] = {
    P["M_b"]: "M_b", P["J_y"]: "J_y", P["l_f"]: "l_f", P["l_r"]: "l_r",
    P["m_wf"]: "m_{w_f}", P["m_wr"]: "m_{w_r}", P["k_bf"]: "k_{b_f}", P["k_br"]: "k_{b_r}",
    P["c_bf"]: "c_{b_f}", P["c_br"]: "c_{b_r}", P["k_wf"]: "k_{w_f}", P["k_wr"]: "k_{w_r}",
    P["omega_lpf_f"]: "w_{0,act_f}", P["omega_lpf_r"]: "w_{0,act_r}",
    P["zeta_lpf_f"]: r"\zeta_f", P["zeta_lpf_r"]: r"\zeta_r",
}
THESIS_SYMBOL_NAMES.update({V[k]: latex for k, latex in appendix.THESIS_VARIABLES.items()})

_PITCH_OUTPUTS = {"pitch_acc", "y_pitch_acc", "y_pitch_rate"}


def _check_model(model: str) -> str:
    if model not in appendix.MODELS:
        raise SymsuspError(f"unknown printed model {model!r}; valid: {', '.join(appendix.MODELS)}")
    return model


def _check_pitch(pitch: int) -> int:
    if pitch not in PITCH:
        raise SymsuspError(f"pitch sign {pitch!r} is not allowed; use +1 (nose down) or -1")
    return pitch


def latex(expr: sp.Expr) -> str:
    """LaTeX of ``expr`` in the thesis' symbols (``k_{b_f}``, ``w_{0,act_f}``, ...)."""
    return sp.latex(expr, symbol_names=THESIS_SYMBOL_NAMES)


# ---------------------------------------------------------------------------
# Coordinates
# ---------------------------------------------------------------------------


def thesis_states_in_derived(model: str, pitch: int) -> dict[str, sp.Expr]:
    """Each thesis state as a (linear) expression in the derived model's states.

    ``pitch`` is the sign of the thesis' θ relative to the derived θ (nose down):
    ``+1`` keeps it, ``-1`` flips it.  ``z_act`` is the spring seat (2.17),
    ``z_act = z_bf - u'`` with the physical (sign-free) body point ``z_bf``.
    """
    _check_model(model)
    _check_pitch(pitch)
    d = {s.name: s for s in _derived(appendix.MODELS[model]).x}
    z_bf = d["z_b"] - P["l_f"] * d["theta"]  # linearized (2.11), derived nose-down θ
    z_br = d["z_b"] + P["l_r"] * d["theta"]
    dz_bf = d["dz_b"] - P["l_f"] * d["dtheta"]
    dz_br = d["dz_b"] + P["l_r"] * d["dtheta"]
    values = {
        "theta": pitch * d["theta"], "dtheta": pitch * d["dtheta"],
        "z_b": d["z_b"], "dz_b": d["dz_b"], "z_wf": d["z_wf"], "dz_wf": d["dz_wf"],
        "z_wr": d["z_wr"], "dz_wr": d["dz_wr"],
        "tr_f": z_bf - d["z_wf"], "tr_r": z_br - d["z_wr"],
    }
    if model == "slow-active":
        values.update({"z_actf": z_bf - d["s_f"], "dz_actf": dz_bf - d["ds_f"],
                       "z_actr": z_br - d["s_r"], "dz_actr": dz_br - d["ds_r"]})
    return {k: values[k] for k in STATES[model]}


@functools.lru_cache(maxsize=None)
def transformation(model: str, pitch: int) -> sp.Matrix:
    """``T`` with ``x_thesis = T x_derived`` (states in the order of (6.2) / (6.8))."""
    exprs = sp.Matrix(list(thesis_states_in_derived(model, pitch).values()))
    return exprs.jacobian(sp.Matrix(_derived(appendix.MODELS[model]).x))


def output_signs(model: str, pitch: int) -> tuple[sp.Matrix, sp.Matrix]:
    """Diagonal sign matrices (performance, measured): the pitch outputs follow ``pitch``."""
    derived = appendix.MODELS[_check_model(model)]
    signs = [sp.diag(*[pitch if n in _PITCH_OUTPUTS else 1 for n in _output_names(derived, g)])
             for g in ("performance", "measured")]
    return signs[0], signs[1]


@functools.lru_cache(maxsize=None)
def derived_in_thesis_coordinates(model: str, pitch: int) -> dict[str, sp.Matrix]:
    """The derived linear model as ``A ... D22`` in the thesis' coordinates (cancelled)."""
    jac = lagrange.jacobians(_derived(appendix.MODELS[model]))
    T = transformation(model, pitch)
    Ti = T.inv()
    S1, S2 = output_signs(model, pitch)
    out = {"A": T * jac["A"] * Ti, "B1": T * jac["B1"], "B2": T * jac["B2"],
           "C1": S1 * jac["C1"] * Ti, "D11": S1 * jac["D11"], "D12": S1 * jac["D12"],
           "C2": S2 * jac["C2"] * Ti, "D21": S2 * jac["D21"], "D22": S2 * jac["D22"]}
    return {k: v.applyfunc(sp.cancel) for k, v in out.items()}


# ---------------------------------------------------------------------------
# Entry comparison
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Discrepancy:
    """One printed entry (or equation coefficient) that disagrees with the derivation.

    ``row``/``col`` are 1-based in the thesis' numbering (``row`` is ``None`` for an
    equation; then ``col`` is ``None`` and ``col_label`` names the variable).
    """

    source: str
    row: int | None
    col: int | None
    row_label: str
    col_label: str
    printed: str
    derived: str
    kind: str
    note: str
    printed_value: float
    derived_value: float

    @property
    def location(self) -> str:
        if self.row is not None:
            return f"r{self.row}c{self.col}"
        return self.col_label

    def key(self) -> tuple[str, str, str]:
        """``(source, location, kind)``: what the pinned list in the tests holds."""
        return (self.source, self.location, self.kind)


#: A generic parameter point (distinct, non-special values) for a quick numeric
#: pre-test; a difference that is not small there is certainly nonzero, one that
#: is small is decided exactly by ``cancel``.
_GENERIC_POINT = {s: sp.Float(1.1 + 0.37 * i) for i, s in enumerate(P.values())}


def _is_zero(expr: sp.Expr) -> bool:
    value = expr.xreplace(_GENERIC_POINT)
    if value.is_number and abs(complex(value)) > 1e-6:
        return False
    return sp.cancel(sp.together(expr)) == 0


def _is_monomial(expr: sp.Expr) -> bool:
    expr = sp.cancel(expr)
    num, den = sp.fraction(expr)
    return all(len(sp.Add.make_args(sp.expand(x))) == 1 for x in (num, den))


def _terms(expr: sp.Expr) -> list[sp.Expr]:
    return [t for t in sp.Add.make_args(sp.expand(expr)) if t != 0]


def classify(printed: sp.Expr, derived: sp.Expr) -> str | None:
    """Class of the difference (a key of :data:`KINDS`), ``None`` if they agree.

    Examples
    --------
    >>> from derivations.appendix import P
    >>> classify(-P["k_bf"], P["k_bf"]), classify(P["k_bf"], P["k_br"])
    ('sign', 'subscript')
    """
    if _is_zero(printed - derived):
        return None
    if printed == 0:
        return "missing-term"
    if derived == 0:
        return "extra-term"
    if _is_zero(printed + derived):
        return "sign"
    if _one_substitution(-printed, derived):
        return "sign+subscript"
    if _one_substitution(printed, derived):
        return "subscript"
    if _is_monomial(printed / derived):
        return "factor"
    return _termwise(printed, derived)


def _one_substitution(printed: sp.Expr, derived: sp.Expr) -> bool:
    """Does replacing one parameter symbol of ``printed`` by another make it ``derived``?"""
    params = sorted(P.values(), key=sp.default_sort_key)
    for s in sorted(printed.free_symbols & set(params), key=sp.default_sort_key):
        for r in params:
            if r != s and _is_zero(printed.xreplace({s: r}) - derived):
                return True
    return False


def _termwise(printed: sp.Expr, derived: sp.Expr) -> str:
    p_terms, d_terms = _terms(printed), _terms(derived)
    extra = [t for t in p_terms if not any(_is_zero(t - u) for u in d_terms)]
    missing = [t for t in d_terms if not any(_is_zero(t - u) for u in p_terms)]
    if not extra and missing:
        return "missing-term"
    if extra and not missing:
        return "extra-term"
    if len(extra) == len(missing):
        if all(any(_is_zero(e + m) for m in missing) for e in extra):
            return "sign"
        if all(any(_is_monomial(e / m) for m in missing) for e in extra):
            return "factor"
    return "other"


_NOTES: dict[tuple[str, str, str], str] = {
    ("6.1 A", "r6c2", "sign+subscript"): "sign of (2.14) (nose-down pitch) kept in a matrix "
                                         "that is otherwise nose up; the divisor m_{w_r} is a "
                                         "second typo (harmless at m_{w_f} = m_{w_r})",
    ("6.1 C2", "r3c2", "sign"): "copy of 6.1 A row 6: the nose-down sign of (2.14) in a nose-up "
                                "matrix",
    ("6.1 A", "r10c11", "subscript"): "rear spring on the rear seat: k_{b_r} a_2 as in (2.20), "
                                      "printed k_{b_f}",
    ("(2.12)", "z_br", "subscript"): "z_{b_r} printed for z_{w_r}: the rear spring acts on the "
                                     "wheel displacement",
    ("(2.20)", "dtheta", "factor"): "ζ missing in -2 l_f ζ w_{0,act_f} (compare the "
                                    "\\dot{z}_b coefficient, which has it)",
    ("(2.21)", "dtheta", "factor"): "ζ missing in 2 l_r ζ w_{0,act_r}",
}


def _auto_note(kind: str, printed: sp.Expr, derived: sp.Expr) -> str:
    if kind == "sign":
        return "printed = -derived"
    if kind == "sign+subscript":
        return "printed = -derived with one symbol's subscript changed"
    if kind == "factor":
        return f"printed / derived = {latex(sp.factor(sp.cancel(printed / derived)))}"
    if kind in ("missing-term", "extra-term", "other"):
        return f"printed - derived = {latex(sp.factor(sp.cancel(printed - derived)))}"
    return ""


def _value(expr: sp.Expr, values: dict) -> float:
    v = complex(sp.N(expr.subs(values)))
    return float(v.real)


def _param_values(params: VehicleParams | None) -> dict[sp.Symbol, float]:
    params = VehicleParams() if params is None else params
    return {P[n]: getattr(params, n) for n in P}


def _pair_positions(items: list[dict], kind: str) -> list[dict]:
    """Merge an extra entry and a missing one with the same value into one ``kind`` item."""
    extra = [i for i in items if i["kind"] == "extra-term"]
    missing = [i for i in items if i["kind"] == "missing-term" and i["printed_expr"] == 0]
    used = set()
    for e in extra:
        for m in missing:
            if id(m) in used or e["group"] != m["group"]:
                continue
            if _is_zero(e["printed_expr"] - m["derived_expr"]):
                used.add(id(m))
                e["kind"] = kind
                e["note"] = (f"printed at {e['col_label_plain']}; the derivation has it at "
                             f"{m['col_label_plain']}")
                e["derived_expr"] = m["derived_expr"]
                break
    return [i for i in items if id(i) not in used]


def _compare_rows(source: str, printed_rows, derived_rows, row_labels, col_labels,
                  values, kind_pair: str, row_numbers=True) -> list[Discrepancy]:
    """Compare row by row; for an equation (``row_numbers=False``) ``col_labels`` are the
    variable keys of :data:`derivations.appendix.THESIS_VARIABLES`."""
    items = []
    for i, (prow, drow) in enumerate(zip(printed_rows, derived_rows, strict=True)):
        for j, (p, d) in enumerate(zip(prow, drow, strict=True)):
            kind = classify(p, d)
            if kind is None:
                continue
            plain = (f"column {j + 1} (${col_labels[j]}$)" if row_numbers
                     else f"${appendix.THESIS_VARIABLES[col_labels[j]]}$")
            items.append({"group": i, "row": i + 1 if row_numbers else None,
                          "col": j + 1 if row_numbers else None, "row_label": row_labels[i],
                          "col_label": col_labels[j], "col_label_plain": plain,
                          "printed_expr": p, "derived_expr": d, "kind": kind, "note": None})
    items = _pair_positions(items, kind_pair)
    out = []
    for it in items:
        p, d = it["printed_expr"], it["derived_expr"]
        disc = Discrepancy(source, it["row"], it["col"], it["row_label"], it["col_label"],
                           "", latex(sp.simplify(d)), it["kind"], "", _value(p, values),
                           _value(d, values))
        note = _NOTES.get(disc.key()) or it["note"] or _auto_note(it["kind"], p, d)
        out.append(Discrepancy(**{**asdict(disc), "note": note}))
    return out


def _row_labels(model: str, block: str) -> list[str]:
    group = MATRIX_BLOCKS[block][0]
    if group == "states":
        return [rf"\frac{{d}}{{dt}} {s}" for s in appendix.state_latex(model)]
    return list(appendix.PERFORMANCE_LATEX if group == "performance" else appendix.MEASURED_LATEX)


def _col_labels(model: str, block: str) -> list[str]:
    group = MATRIX_BLOCKS[block][1]
    if group == "states":
        return list(appendix.state_latex(model))
    return list(appendix.DISTURBANCES if group == "disturbances" else appendix.CONTROLS)


@functools.lru_cache(maxsize=None)
def _discrepancies(model: str, pitch: int) -> tuple[Discrepancy, ...]:
    derived = derived_in_thesis_coordinates(model, pitch)
    values = _param_values(None)
    out = []
    for block in appendix.BLOCKS:
        printed = appendix.matrix(model, block)
        latex_rows = appendix.repaired_rows(model, block)
        source = f"{appendix.SECTIONS[model][0]} {block}"
        found = _compare_rows(source, printed.tolist(), derived[block].tolist(),
                              _row_labels(model, block), _col_labels(model, block), values,
                              "position")
        for d in found:
            out.append(Discrepancy(**{**asdict(d), "printed": latex_rows[d.row - 1][d.col - 1]}))
    return tuple(out)


@functools.lru_cache(maxsize=None)
def differing_entries(model: str, pitch: int) -> int:
    """How many entries of the printed ``model`` differ from the derivation in ``pitch``."""
    derived = derived_in_thesis_coordinates(_check_model(model), _check_pitch(pitch))
    return sum(not _is_zero(p - d) for block in appendix.BLOCKS
               for p, d in zip(appendix.matrix(model, block), derived[block], strict=True))


@functools.lru_cache(maxsize=None)
def convention(model: str) -> int:
    """The pitch sign the printed ``model`` uses: the one with fewer differing entries."""
    counts = {s: differing_entries(model, s) for s in (1, -1)}
    return min(counts, key=lambda s: (counts[s], -s))


def discrepancies(model: str, pitch: int | None = None) -> list[Discrepancy]:
    """Every entry of the printed (repaired) ``model`` that differs from the derivation.

    ``pitch`` defaults to :func:`convention`; values are at the thesis defaults.
    """
    pitch = convention(model) if pitch is None else _check_pitch(pitch)
    return list(_discrepancies(_check_model(model), pitch))


# ---------------------------------------------------------------------------
# Chapter 2 equations
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class EquationCheck:
    """Verdict on one chapter-2 equation.

    ``vs_derivation`` lists the differing coefficients in the pitch convention
    ``pitch`` that fits it best; ``vs_appendix`` the coefficients that differ from
    the (repaired) appendix row literally, and ``vs_appendix_flipped`` after the
    equation's θ is given the opposite sign.
    """

    label: str
    model: str
    state: str
    pitch: int
    vs_derivation: tuple[Discrepancy, ...]
    vs_appendix: tuple[str, ...]
    vs_appendix_flipped: tuple[str, ...]

    @property
    def agrees_with_derivation(self) -> bool:
        return not self.vs_derivation

    @property
    def agrees_with_appendix(self) -> bool:
        return not self.vs_appendix


def _variables(model: str) -> list[str]:
    return list(STATES[model]) + list(appendix.DISTURBANCES) + list(appendix.CONTROLS)


def _coefficients(expr: sp.Expr, keys: list[str]) -> list[sp.Expr]:
    return [sp.diff(expr, V[k]) for k in keys]


def _equation_keys(eq: appendix.Equation) -> list[str]:
    keys = _variables(eq.model)
    extra = sorted((k for k, s in V.items() if s in eq.rhs.free_symbols and k not in keys))
    return keys + extra


def _derived_row(model: str, pitch: int, state: str, keys: list[str]) -> list[sp.Expr]:
    derived = derived_in_thesis_coordinates(model, pitch)
    i = STATES[model].index(state)
    row = list(derived["A"].row(i)) + list(derived["B1"].row(i)) + list(derived["B2"].row(i))
    return row + [sp.Integer(0)] * (len(keys) - len(row))


def _appendix_row(model: str, state: str, keys: list[str]) -> list[sp.Expr]:
    i = STATES[model].index(state)
    row = []
    for block in ("A", "B1", "B2"):
        row += list(appendix.matrix(model, block).row(i))
    return row + [sp.Integer(0)] * (len(keys) - len(row))


def _flip_pitch(eq: appendix.Equation) -> sp.Expr:
    rhs = eq.rhs.subs({V["theta"]: -V["theta"], V["dtheta"]: -V["dtheta"]}, simultaneous=True)
    return -rhs if eq.state == "dtheta" else rhs


@functools.lru_cache(maxsize=None)
def check_equation(label: str) -> EquationCheck:
    """Compare the printed (repaired) equation ``label`` with the derivation and the appendix."""
    eq = appendix.equation(label)
    keys = _equation_keys(eq)
    coeffs = _coefficients(eq.rhs, keys)
    residual = sp.expand(eq.rhs - sum(c * V[k] for c, k in zip(coeffs, keys, strict=True)))
    if residual != 0:
        raise SymsuspError(f"{label} is not linear in the thesis variables: {residual}")
    values = _param_values(None)

    def n_differing(pitch):
        row = _derived_row(eq.model, pitch, eq.state, keys)
        return sum(not _is_zero(c - d) for c, d in zip(coeffs, row, strict=True))

    best = None
    for pitch in sorted((1, -1), key=lambda s: (n_differing(s), -s))[:1]:
        found = _compare_rows(label, [coeffs], [_derived_row(eq.model, pitch, eq.state, keys)],
                              [appendix.THESIS_VARIABLES["dd" + eq.state[1:]]],
                              keys, values, "subscript", row_numbers=False)
        if best is None or len(found) < len(best[1]):
            best = (pitch, found)
    pitch, found = best
    shown = appendix.equation(label, expand=False)
    shown_coeffs = dict(zip(keys, _coefficients(shown.rhs.subs(
        appendix._EQUATION_REPLACEMENTS.get(label, {})), keys), strict=True))
    found = tuple(Discrepancy(**{**asdict(d), "printed": latex(sp.factor(shown_coeffs[d.col_label]))
                                 if shown_coeffs[d.col_label] != 0 else "0"}) for d in found)
    app = _appendix_row(eq.model, eq.state, keys)

    def differing(expr):
        return tuple(k for k, c, a in zip(keys, _coefficients(expr, keys), app, strict=True)
                     if not _is_zero(c - a))

    return EquationCheck(label, eq.model, eq.state, pitch, found, differing(eq.rhs),
                         differing(_flip_pitch(eq)))


def check_equations() -> list[EquationCheck]:
    """:func:`check_equation` for every transcribed equation, in thesis order."""
    return [check_equation(label) for label in appendix.EQUATIONS_PRINTED]


def kinematics_discrepancies() -> list[Discrepancy]:
    """(2.18) against (2.17) with (2.11) substituted (the pitch sign of the actuator input)."""
    out = []
    values = _param_values(None)
    zb = {V["z_bf"]: appendix.parse_latex(appendix.KINEMATICS_PRINTED["(2.11a)"]),
          V["z_br"]: appendix.parse_latex(appendix.KINEMATICS_PRINTED["(2.11b)"])}
    for axle in "ab":
        expected = sp.expand(appendix.parse_latex(appendix.KINEMATICS_PRINTED[f"(2.17{axle})"])
                             .subs(zb))
        printed = sp.expand(appendix.parse_latex(appendix.KINEMATICS_PRINTED[f"(2.18{axle})"]))
        for key in ("theta", "z_b", "z_actf", "z_actr"):
            p, d = printed.coeff(V[key]), expected.coeff(V[key])
            kind = classify(p, d)
            if kind:
                out.append(Discrepancy(
                    f"(2.18{axle})", None, None, "u'", key, latex(p), latex(d), kind,
                    "(2.18) contradicts (2.17) with (2.11): it is the nose-up convention, "
                    "the one appendix 6.1 uses", _value(p, values), _value(d, values)))
    return out


# ---------------------------------------------------------------------------
# Consequences (numeric)
# ---------------------------------------------------------------------------


def _numeric(matrices: dict[str, sp.Matrix], values: dict) -> dict[str, np.ndarray]:
    return {k: np.array(m.subs(values).evalf(), dtype=float) for k, m in matrices.items()}


def numeric_printed(model: str, params: VehicleParams | None = None) -> dict[str, np.ndarray]:
    """The printed (repaired) matrices at ``params`` (thesis defaults if ``None``)."""
    values = _param_values(params)
    return _numeric({b: appendix.matrix(model, b) for b in appendix.BLOCKS}, values)


def numeric_derived(model: str, params: VehicleParams | None = None,
                    pitch: int | None = None) -> dict[str, np.ndarray]:
    """The derived matrices in the thesis' coordinates at ``params``."""
    pitch = convention(model) if pitch is None else pitch
    return _numeric(derived_in_thesis_coordinates(model, pitch), _param_values(params))


def _match_eigenvalues(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from scipy.optimize import linear_sum_assignment

    cost = np.abs(a[:, None] - b[None, :])
    i, j = linear_sum_assignment(cost)
    order = np.argsort([(abs(b[k]), b[k].imag) for k in j], axis=0)[:, 0]
    return a[i][order], b[j][order]


def _frequency_response(m: dict[str, np.ndarray], omegas: np.ndarray) -> np.ndarray:
    """|G(jω)| of the performance outputs from [w, u]: shape (len(ω), n_z, 4)."""
    A, C, D = m["A"], m["C1"], np.hstack([m["D11"], m["D12"]])
    B = np.hstack([m["B1"], m["B2"]])
    n = A.shape[0]
    return np.array([np.abs(C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D) for w in omegas])


def _mode(lam: complex) -> str:
    wn = abs(lam)
    return f"{wn / (2 * np.pi):.3g} Hz, ζ = {-lam.real / wn:.3g}" if wn > 0 else "at 0"


def consequences(model: str, params: VehicleParams | None = None) -> dict:
    """Coordinate-free comparison of the printed ``model`` with the derived one.

    Returns a dict with eigenvalues (matched pairs), stability, DC gains from
    ``[h_f, h_r, u_f, u_r]`` to the performance outputs, the largest
    peak-normalized difference of ``|G(jω)|`` over 0.1-100 Hz per channel, and
    a one-sentence ``verdict``.
    """
    _check_model(model)
    mp, md = numeric_printed(model, params), numeric_derived(model, params)
    ep, ed = _match_eigenvalues(np.linalg.eigvals(mp["A"]), np.linalg.eigvals(md["A"]))
    rel_eig = np.abs(ep - ed) / np.abs(ed)
    worst_eig = int(np.argmax(rel_eig))
    inputs = list(appendix.DISTURBANCES + appendix.CONTROLS)
    outputs = _output_names(appendix.MODELS[model], "performance")

    def dc(m):
        B = np.hstack([m["B1"], m["B2"]])
        return -m["C1"] @ np.linalg.solve(m["A"], B) + np.hstack([m["D11"], m["D12"]])

    dcp, dcd = dc(mp), dc(md)
    # A DC gain that is zero in exact arithmetic (accelerations; travel from the road, since
    # the two-axle body is statically determinate) comes out at ~1e-13 in floating point:
    # below 1e-9 of the largest gain (or of 1) it counts as zero.
    zero = 1e-9 * max(1.0, float(np.max(np.abs(dcd))))
    with np.errstate(divide="ignore", invalid="ignore"):
        dc_rel = np.where(np.abs(dcd) > zero, np.abs(dcp - dcd) / np.abs(dcd),
                          np.where(np.abs(dcp) > zero, np.inf, 0.0))
    omegas = 2 * np.pi * np.logspace(-1, 2, 301)
    gp, gd = _frequency_response(mp, omegas), _frequency_response(md, omegas)
    peak = gd.max(axis=0)
    diff = np.abs(gp - gd).max(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        fr_rel = np.where(peak > 0, diff / np.where(peak > 0, peak, 1),
                          np.where(diff > 0, np.inf, 0.0))

    def worst(rel, cols):
        sub = rel[:, cols]
        i, j = np.unravel_index(int(np.argmax(sub)), sub.shape)
        return {"value": float(sub[i, j]), "output": outputs[i], "input": inputs[cols[j]],
                "printed": None, "derived": None}

    dc_worst = worst(dc_rel, [0, 1, 2, 3])
    at = (outputs.index(dc_worst["output"]), inputs.index(dc_worst["input"]))
    dc_worst["printed"], dc_worst["derived"] = float(dcp[at]), float(dcd[at])
    if abs(dc_worst["derived"]) <= zero:
        dc_worst["derived"] = 0.0
    result = {
        "model": model, "derived_model": appendix.MODELS[model],
        "pitch_convention": convention(model),
        "eigenvalues": [{"printed": [float(a.real), float(a.imag)],
                         "derived": [float(b.real), float(b.imag)],
                         "relative_difference": float(r)}
                        for a, b, r in zip(ep, ed, rel_eig, strict=True)],
        "max_eigenvalue_difference": float(rel_eig[worst_eig]),
        "worst_mode": {"printed": _mode(ep[worst_eig]), "derived": _mode(ed[worst_eig])},
        "stable_printed": bool(np.max(ep.real) < 0), "stable_derived": bool(np.max(ed.real) < 0),
        "dc_gain_max_relative_difference": dc_worst,
        "dc_gain": {"printed": dcp.tolist(), "derived": dcd.tolist(), "inputs": inputs,
                    "outputs": outputs},
        "frequency_response": {
            "band_hz": [0.1, 100.0], "points": len(omegas),
            "road": worst(fr_rel, [0, 1]), "actuator": worst(fr_rel, [2, 3]),
            "channels": {f"{inputs[j]}->{outputs[i]}": float(fr_rel[i, j])
                         for i in range(len(outputs)) for j in range(4)},
        },
    }
    result["verdict"] = _verdict(result)
    return result


#: Below this relative difference two numbers computed in double precision from
#: the same system are "the same" (eigenvalues of a 12x12 with entries up to 1e4
#: carry ~1e-12 relative rounding; 1e-8 leaves four orders of margin).
SAME_TOLERANCE = 1e-8


def _pct(x: float) -> str:
    return "∞" if not np.isfinite(x) else f"{100 * x:.3g} %"


def _verdict(r: dict) -> str:
    fr = r["frequency_response"]
    worst_all = max(fr["channels"].values())
    label = f"The printed {r['model']} model of appendix {appendix.SECTIONS[r['model']][0]}"
    if max(r["max_eigenvalue_difference"], r["dc_gain_max_relative_difference"]["value"],
           worst_all) < SAME_TOLERANCE:
        return (f"{label} (after the minimal repairs) is dynamically the same system as the "
                f"derived {r['derived_model']} model: eigenvalues, DC gains and frequency "
                f"responses agree to within {SAME_TOLERANCE:g} relative.")
    stable = "is stable" if r["stable_printed"] else "is UNSTABLE"
    dc = r["dc_gain_max_relative_difference"]
    if dc["derived"] == 0:
        dc_text = (f"the DC gain {dc['input']} -> {dc['output']} is {dc['printed']:.3g} where the "
                   "derivation has 0")
    else:
        dc_text = f"DC gains differ by up to {_pct(dc['value'])} ({dc['input']} -> {dc['output']})"
    return (f"{label} (after the minimal repairs) {stable} but is not the same system: its "
            f"eigenvalues move by up to {_pct(r['max_eigenvalue_difference'])} (derived mode "
            f"{r['worst_mode']['derived']} becomes {r['worst_mode']['printed']}), {dc_text}, "
            f"and |G(jω)| over "
            f"0.1-100 Hz differs by up to {_pct(fr['road']['value'])} of its peak from the road "
            f"({fr['road']['input']} -> {fr['road']['output']}) and "
            f"{_pct(fr['actuator']['value'])} from the actuator ({fr['actuator']['input']} -> "
            f"{fr['actuator']['output']}).")


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------


def report(params: VehicleParams | None = None) -> dict:
    """Everything ``symsusp appendix`` prints: repairs, discrepancies, equations, consequences.

    Symbolic results do not depend on ``params``; the printed/derived values and
    the consequences are evaluated at ``params`` (thesis defaults if ``None``).
    """
    values = _param_values(params)
    entries = []
    for model in appendix.MODELS:
        for d in discrepancies(model):
            entries.append(d)
    checks = check_equations()
    for c in checks:
        entries.extend(c.vs_derivation)
    entries.extend(kinematics_discrepancies())
    if params is not None:
        entries = [_revalue(d, values) for d in entries]
    counts: dict[str, int] = {}
    for d in entries:
        counts[d.kind] = counts.get(d.kind, 0) + 1
    return {
        "repairs": [asdict(e) for e in appendix.repairs()],
        "conventions": {m: {"pitch": convention(m), "meaning": PITCH[convention(m)],
                            "differences": {str(s): differing_entries(m, s) for s in (1, -1)}}
                        for m in appendix.MODELS},
        "discrepancies": [asdict(d) | {"key": list(d.key())} for d in entries],
        "counts": dict(sorted(counts.items())),
        "equations": [{"label": c.label, "model": c.model, "state": c.state, "pitch": c.pitch,
                       "agrees_with_derivation": c.agrees_with_derivation,
                       "differs_from_derivation": [d.col_label for d in c.vs_derivation],
                       "agrees_with_appendix": c.agrees_with_appendix,
                       "differs_from_appendix": list(c.vs_appendix),
                       "differs_from_appendix_pitch_flipped": list(c.vs_appendix_flipped)}
                      for c in checks],
        "consequences": _finite({m: consequences(m, params) for m in appendix.MODELS}),
    }


def _finite(obj):
    """JSON-safe copy: a non-finite float (a gain that is 0 in the derivation) becomes None."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def _revalue(d: Discrepancy, values: dict) -> Discrepancy:
    # re-evaluate at other parameters: re-parse is not needed, the keys identify the entry
    model = next(m for m in appendix.MODELS if d.source.startswith(appendix.SECTIONS[m][0]))\
        if d.row is not None else None
    if model is None:
        return d
    block = d.source.split()[1]
    p = appendix.matrix(model, block)[d.row - 1, d.col - 1]
    q = derived_in_thesis_coordinates(model, convention(model))[block][d.row - 1, d.col - 1]
    return Discrepancy(**{**asdict(d), "printed_value": _value(p, values),
                          "derived_value": _value(q, values)})
