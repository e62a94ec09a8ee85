"""Vehicle parameters: one typed, validated object with the thesis defaults.

Defaults are Table 2.1 of the thesis (vehicle and slow-active actuator),
eq. (2.26) (full-active actuator bandwidth 60 rad/s) and Table 3.1
(uncertainty ranges and sensor-noise levels).

A parameter file is TOML with three required sections, each complete (no missing and
no unknown field), and one optional one; ``symsusp params`` prints the default file::

    [vehicle]
    M_b = 997.0
    ...
    [uncertainty]          # deviation below / above the nominal value
    M_b = { minus = 85.0, plus = 150.0 }
    ...
    [noise]                # RMS of the white sensor noise per measurement
    y_heave_acc = 0.024
    ...
    [unmodelled]           # optional: gain of the unmodelled-dynamics weight (3.9)
    gain = 1.0

``[unmodelled]`` may be left out (gain 1: eq. 3.9 as printed, which is 1 at DC, i.e. 100 %
actuator uncertainty at low frequency); a gain of 0.5 halves that weight at every
frequency.

Examples
--------
>>> from symsusp.model.params import VehicleParams
>>> p = VehicleParams()
>>> p.M_b, p.l_f + p.l_r
(997.0, 2.944)
>>> p.replace(M_b=1100.0).M_b
1100.0
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from ..errors import SymsuspError
from . import names

_POSITIVE = {"M_b", "J_y", "m_wf", "m_wr", "k_bf", "k_br", "k_wf", "k_wr",
             "omega_lpf_f", "omega_lpf_r", "zeta_lpf_f", "zeta_lpf_r",
             "omega_fa_f", "omega_fa_r"}
_NON_NEGATIVE = {"c_bf", "c_br", "g"}
_ANY_SIGN = {"l_f", "l_r"}  # constrained together: l_f + l_r > 0

#: Table 2.1 (plus eq. 2.26 for the full-active lag and standard gravity).
DEFAULT_VEHICLE: Mapping[str, float] = MappingProxyType({
    "M_b": 997.0, "J_y": 3800.0, "m_wf": 40.0, "m_wr": 40.0,
    "l_f": 1.2963, "l_r": 1.6477,
    "k_bf": 111000.0, "k_br": 67000.0, "c_bf": 3500.0, "c_br": 2800.0,
    "k_wf": 234000.0, "k_wr": 234000.0,
    "omega_lpf_f": 5.8, "omega_lpf_r": 5.8, "zeta_lpf_f": 0.9, "zeta_lpf_r": 0.9,
    "omega_fa_f": 60.0, "omega_fa_r": 60.0, "g": 9.81,
})

#: Table 3.1: deviation (minus, plus) around the nominal value.  The thesis
#: gives one tyre-stiffness range; it is applied to each tyre separately.
DEFAULT_UNCERTAINTY: Mapping[str, tuple[float, float]] = MappingProxyType({
    "M_b": (85.0, 150.0),
    "k_wf": (0.3e5, 0.3e5),
    "k_wr": (0.3e5, 0.3e5),
    "c_bf": (550.0, 250.0),
    "c_br": (550.0, 250.0),
})

#: Table 3.1 sensor noise RMS.  The thesis gives no level for the pitch-rate
#: sensor (it is in eq. 2.25b but not in Table 3.1); 0.01 rad/s is our choice,
#: of the order of an automotive MEMS gyro's noise over this bandwidth.
DEFAULT_NOISE: Mapping[str, float] = MappingProxyType({
    "y_heave_acc": 0.024, "y_pitch_acc": 0.024,
    "y_wheel_acc_f": 0.178, "y_wheel_acc_r": 0.178,
    "y_travel_f": 0.002, "y_travel_r": 0.002,
    "y_pitch_rate": 0.01,
})


def _number(section: str, key: str, value) -> float:
    where = f"{section}.{key}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SymsuspError(f"parameter {where} = {value!r} is not a number; a finite real is required")
    value = float(value)
    if not math.isfinite(value):
        raise SymsuspError(f"parameter {where} = {value!r} is not finite; a finite real is required")
    return value


def _check_vehicle(values: Mapping[str, float]) -> None:
    for key, value in values.items():
        if key in _POSITIVE and not value > 0:
            raise SymsuspError(f"parameter vehicle.{key} = {value!r} is not allowed; it must be > 0")
        if key in _NON_NEGATIVE and not value >= 0:
            raise SymsuspError(f"parameter vehicle.{key} = {value!r} is not allowed; it must be >= 0")
    if not values["l_f"] + values["l_r"] > 0:
        raise SymsuspError(
            f"parameters vehicle.l_f = {values['l_f']!r} and vehicle.l_r = {values['l_r']!r} "
            "are not allowed; the wheelbase l_f + l_r must be > 0"
        )


@dataclass(frozen=True)
class VehicleParams:
    """Validated half-car parameters, uncertainty ranges and sensor-noise levels.

    Every field of :data:`symsusp.model.names.PARAMETERS` is an attribute (SI units,
    see :data:`symsusp.model.names.UNITS`).  ``uncertainty`` maps an uncertain
    parameter to its ``(minus, plus)`` deviation; ``noise`` maps a measured
    output to its noise RMS.
    """

    M_b: float = DEFAULT_VEHICLE["M_b"]
    J_y: float = DEFAULT_VEHICLE["J_y"]
    m_wf: float = DEFAULT_VEHICLE["m_wf"]
    m_wr: float = DEFAULT_VEHICLE["m_wr"]
    l_f: float = DEFAULT_VEHICLE["l_f"]
    l_r: float = DEFAULT_VEHICLE["l_r"]
    k_bf: float = DEFAULT_VEHICLE["k_bf"]
    k_br: float = DEFAULT_VEHICLE["k_br"]
    c_bf: float = DEFAULT_VEHICLE["c_bf"]
    c_br: float = DEFAULT_VEHICLE["c_br"]
    k_wf: float = DEFAULT_VEHICLE["k_wf"]
    k_wr: float = DEFAULT_VEHICLE["k_wr"]
    omega_lpf_f: float = DEFAULT_VEHICLE["omega_lpf_f"]
    omega_lpf_r: float = DEFAULT_VEHICLE["omega_lpf_r"]
    zeta_lpf_f: float = DEFAULT_VEHICLE["zeta_lpf_f"]
    zeta_lpf_r: float = DEFAULT_VEHICLE["zeta_lpf_r"]
    omega_fa_f: float = DEFAULT_VEHICLE["omega_fa_f"]
    omega_fa_r: float = DEFAULT_VEHICLE["omega_fa_r"]
    g: float = DEFAULT_VEHICLE["g"]
    uncertainty: Mapping[str, tuple[float, float]] = field(
        default_factory=lambda: dict(DEFAULT_UNCERTAINTY))
    noise: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_NOISE))
    unmodelled_gain: float = 1.0
    """Gain of the unmodelled-dynamics weight (3.9) at the actuator inputs (thesis: 1)."""

    def __post_init__(self):
        vehicle = {k: _number("vehicle", k, getattr(self, k)) for k in names.PARAMETERS}
        _check_vehicle(vehicle)
        for k, v in vehicle.items():
            object.__setattr__(self, k, v)
        object.__setattr__(self, "uncertainty", MappingProxyType(
            _check_uncertainty(dict(self.uncertainty), vehicle)))
        object.__setattr__(self, "noise", MappingProxyType(_check_noise(dict(self.noise))))
        gain = _number("unmodelled", "gain", self.unmodelled_gain)
        if not gain > 0:
            raise SymsuspError(f"field unmodelled.gain = {gain!r} is not allowed; it must be > 0 "
                               "(leave the unmodelled blocks out with the parametric analysis)")
        object.__setattr__(self, "unmodelled_gain", gain)

    def vector(self) -> list[float]:
        """Values in the order of :data:`symsusp.model.names.PARAMETERS` (the CasADi ``p``)."""
        return [getattr(self, k) for k in names.PARAMETERS]

    def as_dict(self) -> dict[str, float]:
        """Vehicle parameters as a plain ``{name: value}`` dict."""
        return {k: getattr(self, k) for k in names.PARAMETERS}

    def replace(self, **changes) -> "VehicleParams":
        """A copy with some vehicle parameters changed (validated again)."""
        unknown = sorted(set(changes) - set(names.PARAMETERS)
                         - {"uncertainty", "noise", "unmodelled_gain"})
        if unknown:
            raise SymsuspError(
                f"unknown parameter(s) {', '.join(unknown)}; valid: {', '.join(names.PARAMETERS)}")
        return dataclasses.replace(self, **changes)

    def perturbed(self, delta: Mapping[str, float]) -> "VehicleParams":
        """Parameters at normalized uncertainty ``delta`` (see :func:`normalized_value`).

        ``delta[name] = 0`` is the nominal, ``-1`` gives ``nominal - minus`` and ``+1``
        gives ``nominal + plus`` (the asymmetric ranges of Table 3.1).
        """
        changes = {}
        for key, d in delta.items():
            if key not in self.uncertainty:
                raise SymsuspError(
                    f"parameter {key!r} has no uncertainty range; uncertain parameters: "
                    f"{', '.join(self.uncertainty)}")
            minus, plus = self.uncertainty[key]
            changes[key] = normalized_value(getattr(self, key), minus, plus, d)
        return self.replace(**changes)

    def to_toml(self) -> str:
        """This parameter set as a complete TOML parameter file."""
        lines = ["# symsusp parameter file (SI units)", "[vehicle]"]
        lines += [f"{k} = {getattr(self, k)!r}  # {names.UNITS[k]}" for k in names.PARAMETERS]
        lines += ["", "[uncertainty]  # deviation below (minus) and above (plus) the nominal"]
        lines += [f"{k} = {{ minus = {m!r}, plus = {p!r} }}" for k, (m, p) in self.uncertainty.items()]
        lines += ["", "[noise]  # RMS of white sensor noise on each measured output"]
        lines += [f"{k} = {v!r}" for k, v in self.noise.items()]
        lines += ["", "[unmodelled]  # gain of the unmodelled-dynamics weight (3.9); thesis: 1",
                  f"gain = {self.unmodelled_gain!r}"]
        return "\n".join(lines) + "\n"


def normalization(nominal: float, minus: float, plus: float) -> tuple[float, float, float]:
    """Coefficients ``(a, b, c)`` of the map ``p(delta) = (a + b delta) / (1 + c delta)``.

    This bilinear (linear-fractional) map sends ``delta = 0`` to the nominal value and
    ``delta = -1, +1`` to ``nominal - minus`` and ``nominal + plus``; for a symmetric range
    (``minus == plus``) it is the usual affine ``nominal + plus * delta``.  Being an LFT
    of ``delta``, it keeps the uncertain plant an exact LFT (one ``delta`` per parameter),
    and scaling the ``delta`` box about 0 always keeps the nominal inside -- the reason
    it is preferred to an affine map about the mid-point of an asymmetric range.
    (MATLAB's ``ureal`` normalizes non-symmetric ranges the same way.)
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
        raise SymsuspError(
            f"normalized uncertainty delta = {delta!r} is outside the range where the "
            f"parameter map is defined (|delta| < {1 / abs(c):.4g})")
    return (a + b * delta) / denominator


def _check_uncertainty(raw: dict, vehicle: Mapping[str, float]) -> dict:
    out = {}
    for key, value in raw.items():
        if key not in names.PARAMETERS:
            raise SymsuspError(
                f"unknown field uncertainty.{key}; allowed: parameter names "
                f"({', '.join(names.PARAMETERS)})")
        if isinstance(value, Mapping):
            extra = sorted(set(value) - {"minus", "plus"})
            missing = sorted({"minus", "plus"} - set(value))
            if extra or missing:
                raise SymsuspError(
                    f"field uncertainty.{key} = {dict(value)!r} must have exactly the keys "
                    "'minus' and 'plus'")
            minus, plus = value["minus"], value["plus"]
        else:
            try:
                minus, plus = value
            except (TypeError, ValueError):
                raise SymsuspError(
                    f"field uncertainty.{key} = {value!r} must be {{ minus = ..., plus = ... }}"
                ) from None
        minus = _number("uncertainty", f"{key}.minus", minus)
        plus = _number("uncertainty", f"{key}.plus", plus)
        if minus < 0 or plus < 0:
            raise SymsuspError(
                f"field uncertainty.{key} = (minus={minus!r}, plus={plus!r}) is not allowed; "
                "deviations must be >= 0")
        if (minus == 0) != (plus == 0):
            raise SymsuspError(
                f"field uncertainty.{key} = (minus={minus!r}, plus={plus!r}) is a one-sided range, "
                "which is not allowed: the normalization puts the nominal at delta = 0 strictly "
                "inside the range; give both deviations > 0 (or both 0 for a certain parameter)")
        if key in _POSITIVE and not vehicle[key] - minus > 0:
            raise SymsuspError(
                f"field uncertainty.{key}.minus = {minus!r} is not allowed; it must be < the "
                f"nominal {vehicle[key]!r} so that {key} stays > 0")
        if key in _NON_NEGATIVE and not vehicle[key] - minus >= 0:
            raise SymsuspError(
                f"field uncertainty.{key}.minus = {minus!r} is not allowed; it must be <= the "
                f"nominal {vehicle[key]!r} so that {key} stays >= 0")
        out[key] = (minus, plus)
    return out


def _check_noise(raw: dict) -> dict:
    out = {}
    for key in names.MEASURED:
        if key not in raw:
            raise SymsuspError(f"missing field noise.{key}; every measured output needs a noise RMS")
    for key, value in raw.items():
        if key not in names.MEASURED:
            raise SymsuspError(
                f"unknown field noise.{key}; allowed: {', '.join(names.MEASURED)}")
        value = _number("noise", key, value)
        if not value > 0:
            raise SymsuspError(
                f"field noise.{key} = {value!r} is not allowed; it must be > 0 (the H-infinity "
                "problem needs noise on every measurement)")
        out[key] = value
    return {k: out[k] for k in names.MEASURED}


def from_mapping(data: Mapping) -> VehicleParams:
    """Build validated parameters from a parsed parameter file (see module docs)."""
    sections = ("vehicle", "uncertainty", "noise")
    optional = ("unmodelled",)
    for key in data:
        if key not in sections + optional:
            raise SymsuspError(f"unknown section [{key}]; allowed sections: "
                               f"{', '.join(sections + optional)}")
    for key in sections:
        if key not in data:
            raise SymsuspError(f"missing section [{key}]; `symsusp params` prints a complete file")
        if not isinstance(data[key], Mapping):
            raise SymsuspError(f"[{key}] must be a table, got {data[key]!r}")
    vehicle = data["vehicle"]
    for key in vehicle:
        if key not in names.PARAMETERS:
            raise SymsuspError(
                f"unknown field vehicle.{key}; allowed: {', '.join(names.PARAMETERS)}")
    for key in names.PARAMETERS:
        if key not in vehicle:
            raise SymsuspError(
                f"missing field vehicle.{key} ({names.UNITS[key]}); every vehicle parameter "
                "must be given")
    values = {k: _number("vehicle", k, vehicle[k]) for k in names.PARAMETERS}
    unmodelled = data.get("unmodelled", {"gain": 1.0})
    if not isinstance(unmodelled, Mapping):
        raise SymsuspError(f"[unmodelled] must be a table, got {unmodelled!r}")
    for key in unmodelled:
        if key != "gain":
            raise SymsuspError(f"unknown field unmodelled.{key}; allowed: gain")
    if "gain" not in unmodelled:
        raise SymsuspError("missing field unmodelled.gain (the [unmodelled] section needs it)")
    return VehicleParams(**values, uncertainty=dict(data["uncertainty"]), noise=dict(data["noise"]),
                         unmodelled_gain=unmodelled["gain"])


def load(path: str | Path | None) -> VehicleParams:
    """Load a TOML parameter file; ``None`` gives the thesis defaults."""
    if path is None:
        return VehicleParams()
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SymsuspError(f"cannot read parameter file {str(path)!r}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SymsuspError(f"parameter file {str(path)!r} is not valid TOML: {exc}") from None
    try:
        return from_mapping(data)
    except SymsuspError as exc:
        raise SymsuspError(f"{path}: {exc}") from None
