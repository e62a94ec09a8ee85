"""Road profiles under the front and rear tyre, reproducible from a seed.

Roads
-----
``smooth``, ``rough``
    Thesis eq. (2.34) with Table 2.2: a first-order filter of white noise,
    ``(1/(nu V)) dh/dt + h = psi w``.
``bump``
    Thesis eq. (2.35): ``h = 0.015 (1 - cos(8 pi (t - t0)))`` for one period
    (0.25 s, 0.03 m high), flat before and after.
``iso-A`` ... ``iso-H``
    ISO 8608 classes (beyond the thesis), see :func:`iso8608_class_psd`.

The rear tyre sees the front profile delayed by ``t_d = (l_f + l_r)/V``
(eq. 2.36); fractional-sample delays are exact (no rounding, see below).

Noise scaling (how we read the thesis' ``psi``)
-----------------------------------------------
``psi = psi0 sqrt(0.001/t_s)`` is the Simulink *Band-Limited White Noise*
convention: unit-variance discrete noise ``w_k``, held constant over each
sample ``t_s``, times ``sqrt(P/t_s)`` with noise power ``P = 0.001``.  A
sequence held over ``t_s`` with variance ``q/t_s`` approximates continuous
white noise of two-sided intensity ``q`` (its PSD is ``q sinc^2(f t_s)``),
so the road is the filter driven by white noise of intensity
``q = 0.001 psi0^2`` [m^2 s], independent of ``t_s``.  With
``a = nu V`` [rad/s] the continuous road PSD is

* two-sided, per rad/s convention of ``S(omega)``:
  ``S_h(omega) = q a^2 / (omega^2 + a^2)``,  variance ``q a / 2``;
* one-sided, per Hz: ``G_h(f) = 2 q a^2 / ((2 pi f)^2 + a^2)`` [m^2/Hz].

Smooth: ``a = 6 rad/s``, ``q = 2.5e-6 m^2 s``, RMS 2.74 mm.  Rough: ``a = 6
rad/s``, ``q = 1.5625e-5 m^2 s``, RMS 6.85 mm.

Discretization (ZOH of the held noise, chosen on purpose)
--------------------------------------------------------
The noise is held piecewise constant (as the thesis' Simulink block does), and
the filter is integrated *exactly* over each sample:
``h(t_k + tau) = e^{-a tau} h_k + (1 - e^{-a tau}) v_k / a`` for
``0 <= tau <= t_s``.  So the profile is a known continuous function of time,
and the rear profile ``h_f(t - t_d)`` is evaluated exactly at any fractional
delay.  (An exact stochastic discretization would match the sampled
variance exactly but leaves the profile between samples undefined.)  The
sampled variance differs from ``q a / 2`` by the factor
``tanh(a t_s/2)/(a t_s/2)`` (``1 - 2e-5`` at ``t_s = 2.5 ms``); the PSD by
``sinc^2(f t_s)`` (< 1 % below 20 Hz at ``t_s = 2.5 ms``).

The profile starts at ``h = 0`` (the car starts at rest on level road) and the
road before the start is flat: ``h_r = 0`` for ``t < t_d``.

Shaping filter
--------------
:func:`shaping_filter` returns ``dh/dt = -a h + b xi`` as a
:class:`control.StateSpace` driven by *unit-intensity* white noise ``xi``
(two-sided PSD 1); the thesis road has ``b = a sqrt(q)``.

Examples
--------
>>> from symsusp.sim.roads import make_road
>>> road = make_road("bump", duration=2.0)
>>> road.w.shape, round(float(road.h_f.max()), 4)
((801, 2), 0.03)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SymsuspError
from ..model import names
from ..model.params import VehicleParams
from . import SAMPLE_TIME

#: Simulink noise power in the thesis' psi = psi0 sqrt(0.001/t_s).
NOISE_POWER = 0.001

#: Table 2.2: cut-off nu [rad/m], speed V_x [m/s], gain psi0 [m].
THESIS_RANDOM_ROADS: dict[str, dict[str, float]] = {
    "smooth": {"nu": 0.2, "speed": 30.0, "psi0": 0.05},
    "rough": {"nu": 0.8, "speed": 7.5, "psi0": 0.125},
}

#: Bump (eq. 2.35): half height [m], angular frequency [rad/s], duration [s].
BUMP_HALF_HEIGHT = 0.015
BUMP_OMEGA = 8.0 * math.pi
BUMP_DURATION = 0.25
#: The thesis gives no speed for the bump; 10 m/s is our choice (the rear
#: delay 0.29 s is longer than the bump, so the axles see it one after the other).
BUMP_SPEED = 10.0

#: ISO 8608: reference spatial frequency [cycles/m] and classes A..H.
ISO_N0 = 0.1
ISO_CLASSES = "ABCDEFGH"
#: Low cut-off of the ISO road filter [cycles/m] (wavelength 100 m).  It keeps
#: the filter proper and stable (pole at 2 pi n_c V instead of 0); the PSD is
#: low by the factor n^2/(n^2 + n_c^2): < 1 % for n >= 0.1, 4 % at ISO's 0.05.
ISO_CUTOFF = 0.01
#: Default speed of the ISO roads [m/s] (72 km/h), our choice.
ISO_SPEED = 20.0

ROAD_NAMES: tuple[str, ...] = ("smooth", "rough", "bump") + tuple(
    f"iso-{c}" for c in ISO_CLASSES)


@dataclass(frozen=True)
class Road:
    """A road profile sampled on a uniform grid.

    Attributes
    ----------
    t : ndarray (N,)
        Sample times [s], ``t[k] = k dt``.
    h_f, h_r : ndarray (N,)
        Road height under the front and rear tyre [m].
    name : str
        Road name (one of :data:`ROAD_NAMES`).
    speed : float
        Vehicle speed [m/s].
    dt : float
        Sampling time [s].
    delay : float
        Rear delay ``(l_f + l_r)/speed`` [s].
    """

    t: np.ndarray
    h_f: np.ndarray
    h_r: np.ndarray
    name: str
    speed: float
    dt: float
    delay: float = 0.0

    @property
    def w(self) -> np.ndarray:
        """(N, 2) disturbance array, columns in the order of :data:`names.DISTURBANCES`."""
        columns = {"h_f": self.h_f, "h_r": self.h_r}
        return np.column_stack([columns[n] for n in names.DISTURBANCES])

    def inputs(self) -> dict[str, np.ndarray]:
        """The profiles as ``{'h_f': ..., 'h_r': ...}`` for :func:`symsusp.sim.linear.simulate`."""
        return {"h_f": self.h_f, "h_r": self.h_r}


@dataclass(frozen=True)
class FirstOrderRoad:
    """``dh/dt = -a h + b xi`` with ``xi`` white noise of unit two-sided intensity.

    ``a`` [rad/s] is the filter pole, ``b`` [m/sqrt(s)] the gain.
    """

    a: float
    b: float

    @property
    def variance(self) -> float:
        """Stationary variance of ``h`` [m^2]: ``b^2 / (2 a)``."""
        return self.b**2 / (2.0 * self.a)

    def psd(self, f) -> np.ndarray:
        """One-sided PSD of ``h`` per Hz at frequency ``f`` [Hz]: ``2 b^2/(omega^2 + a^2)``."""
        omega = 2.0 * np.pi * np.asarray(f, dtype=float)
        return 2.0 * self.b**2 / (omega**2 + self.a**2)


def _check_positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise SymsuspError(f"{name} = {value!r} is not a number; a positive real is required")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise SymsuspError(f"{name} = {value!r} is not allowed; it must be a finite number > 0")
    return value


def _check_name(name: str) -> str:
    if name not in ROAD_NAMES:
        raise SymsuspError(f"unknown road {name!r}; valid roads are: {', '.join(ROAD_NAMES)}")
    return name


def default_speed(name: str) -> float:
    """The speed [m/s] a road is driven at unless another is given."""
    _check_name(name)
    if name in THESIS_RANDOM_ROADS:
        return THESIS_RANDOM_ROADS[name]["speed"]
    return BUMP_SPEED if name == "bump" else ISO_SPEED


def iso8608_class_psd(road_class: str, n) -> np.ndarray:
    """ISO 8608 displacement PSD ``G_d(n) = G_d(n0) (n/n0)^-2`` [m^3] (geometric class mean).

    ``G_d(n0) = 16 * 4**k * 1e-6 m^3`` for class A (k = 0) ... H (k = 7), ``n0 = 0.1``
    cycles/m; ``n`` in cycles/m.
    """
    if road_class not in ISO_CLASSES:
        raise SymsuspError(
            f"unknown ISO 8608 class {road_class!r}; valid: {', '.join(ISO_CLASSES)}")
    gd0 = 16e-6 * 4.0 ** ISO_CLASSES.index(road_class)
    return gd0 * (np.asarray(n, dtype=float) / ISO_N0) ** -2


def road_filter(name: str, speed: float | None = None) -> FirstOrderRoad:
    """The first-order shaping filter of a random road (not defined for ``bump``).

    Thesis roads: ``a = nu V``, ``b = a sqrt(0.001 psi0^2)``.  ISO roads:
    ``a = 2 pi n_c V`` and ``b = pi n0 sqrt(2 G_d(n0) V)``, which gives the one-sided
    temporal PSD ``G_d(n0) n0^2 V / f^2`` = ``G_d(n)/V`` at ``f = n V`` above the cut-off.
    """
    _check_name(name)
    if name == "bump":
        raise SymsuspError("road 'bump' is deterministic; it has no shaping filter "
                           "(random roads: smooth, rough, iso-A ... iso-H)")
    speed = default_speed(name) if speed is None else _check_positive("speed", speed)
    if name in THESIS_RANDOM_ROADS:
        row = THESIS_RANDOM_ROADS[name]
        a = row["nu"] * speed
        return FirstOrderRoad(a=a, b=a * math.sqrt(NOISE_POWER) * row["psi0"])
    gd0 = float(iso8608_class_psd(name[-1], ISO_N0))
    return FirstOrderRoad(a=2.0 * math.pi * ISO_CUTOFF * speed,
                          b=math.pi * ISO_N0 * math.sqrt(2.0 * gd0 * speed))


def shaping_filter(name: str, speed: float | None = None):
    """Road shaping filter as a :class:`control.StateSpace` (input ``xi`` -> output ``h``).

    The input is white noise of **unit** two-sided intensity (``E[xi(t) xi(s)] =
    delta(t - s)``); the gain is in ``B``.  Use it for Lyapunov statistics and
    H-infinity disturbance shaping.

    Examples
    --------
    >>> G = shaping_filter("smooth")
    >>> float(G.A[0, 0]), G.input_labels, G.output_labels
    (-6.0, ['xi'], ['h'])
    """
    import control

    f = road_filter(name, speed)
    return control.ss([[-f.a]], [[f.b]], [[1.0]], [[0.0]], inputs=["xi"], outputs=["h"],
                      states=["h"], name=f"road_{name}")


def _held_noise_profile(f: FirstOrderRoad, n_samples: int, dt: float, rng):
    """Front samples ``h_k`` and the held drive ``v_k`` (dh/dt = -a h + v_k on a sample)."""
    from scipy.signal import lfilter

    v = f.b / math.sqrt(dt) * rng.standard_normal(n_samples)
    phi = math.exp(-f.a * dt)
    # h_{k+1} = phi h_k + (1 - phi)/a v_k, h_0 = 0
    h = np.zeros(n_samples)
    h[1:] = lfilter([(1.0 - phi) / f.a], [1.0, -phi], v[:-1])
    return h, v


def _evaluate_held(f: FirstOrderRoad, h: np.ndarray, v: np.ndarray, dt: float,
                   t: np.ndarray) -> np.ndarray:
    """Exact profile at arbitrary times ``t`` (zero for ``t < 0``) from samples and held drive."""
    out = np.zeros_like(t)
    inside = t >= 0.0
    k = np.minimum(np.floor(t[inside] / dt).astype(int), len(h) - 1)
    tau = t[inside] - k * dt
    decay = np.exp(-f.a * tau)
    out[inside] = decay * h[k] + (1.0 - decay) / f.a * v[k]
    return out


def bump_profile(t, start: float = 0.0) -> np.ndarray:
    """Eq. (2.35) at times ``t``: one 0.25 s cosine bump 0.03 m high beginning at ``start``."""
    tau = np.asarray(t, dtype=float) - start
    inside = (tau >= 0.0) & (tau <= BUMP_DURATION)
    return np.where(inside, BUMP_HALF_HEIGHT * (1.0 - np.cos(BUMP_OMEGA * tau)), 0.0)


def make_road(name: str, duration: float, dt: float = SAMPLE_TIME, seed: int = 0,
              params: VehicleParams | None = None, speed: float | None = None, *,
              bump_start: float = 0.0) -> Road:
    """Generate road ``name`` on ``t = 0, dt, ..., <= duration``.

    Parameters
    ----------
    name : str
        One of :data:`ROAD_NAMES`.
    duration : float
        Length of the record [s], > 0.
    dt : float
        Sampling time [s], > 0 (thesis: 0.0025).
    seed : int
        Seed of the random roads (``numpy.random.default_rng(seed)``).
    params : VehicleParams, optional
        Supplies the wheelbase ``l_f + l_r`` for the rear delay; defaults if omitted.
    speed : float, optional
        Vehicle speed [m/s]; the road's default (:func:`default_speed`) if omitted.
    bump_start : float
        Start time of the bump [s] (``bump`` only).

    Examples
    --------
    >>> r = make_road("smooth", duration=1.0, seed=3)
    >>> r.speed, len(r.t), round(r.delay, 5)
    (30.0, 401, 0.09813)
    """
    _check_name(name)
    duration = _check_positive("duration", duration)
    dt = _check_positive("dt", dt)
    speed = default_speed(name) if speed is None else _check_positive("speed", speed)
    params = VehicleParams() if params is None else params
    delay = (params.l_f + params.l_r) / speed
    n_samples = int(math.floor(duration / dt + 1e-9)) + 1
    t = np.arange(n_samples) * dt
    if name == "bump":
        h_f = bump_profile(t, bump_start)
        h_r = bump_profile(t - delay, bump_start)
    else:
        f = road_filter(name, speed)
        h_f, v = _held_noise_profile(f, n_samples, dt, np.random.default_rng(seed))
        h_r = _evaluate_held(f, h_f, v, dt, t - delay)
    for a in (t, h_f, h_r):
        a.setflags(write=False)
    return Road(t=t, h_f=h_f, h_r=h_r, name=name, speed=speed, dt=dt, delay=delay)
