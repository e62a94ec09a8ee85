"""Names and orderings of every model's signals: the single source of truth.

Every other module indexes states, inputs, outputs and parameters by the names
declared here, never by position.  The order of each tuple is the order of the
rows/columns in the generated matrices and of the entries of the CasADi
function arguments.

Sign conventions (stated once, used everywhere)
-----------------------------------------------
* Vertical displacements ``z_*`` are positive **up**, measured from the static
  equilibrium with the body level (spring preloads balance gravity).
* Pitch ``theta`` is positive **nose down**: the body points above the axles
  are at ``z_bf = z_b - l_f*sin(theta)`` (front) and
  ``z_br = z_b + l_r*sin(theta)`` (rear).  This is the convention of the
  thesis' eq. (2.11); the thesis' eq. (2.18) uses the opposite sign.
* Suspension travel ``z_b{f,r} - z_w{f,r}`` is positive in **extension**;
  tyre compression ``z_w{f,r} - h_{f,r}`` follows the thesis' eq. (2.25a)
  (positive when the wheel is above the road profile, i.e. the tyre unloads).
* Slow-active: the actuator (displacement ``u'`` behind the 2nd-order
  low-pass) sits in series with the spring; the spring is stretched by
  ``z_bf - z_wf - u'``: a positive ``u'`` lengthens the strut and lifts the body.
* Full-active: the actuator force is positive when it pushes the body **up**
  and the wheel down.

Examples
--------
>>> from symsusp import names
>>> names.states("passive")[:4]
('z_b', 'theta', 'z_wf', 'z_wr')
>>> names.controls("slow-active")
('u_f', 'u_r')
"""

from __future__ import annotations

from ..errors import SymsuspError

MODELS: tuple[str, ...] = ("passive", "slow-active", "full-active", "full-active-ideal")

#: Model parameters, in the order of the ``p`` argument of every CasADi function.
PARAMETERS: tuple[str, ...] = (
    "M_b",  # half-car body mass [kg]
    "J_y",  # body pitch moment of inertia [kg m^2]
    "m_wf",  # front wheel (unsprung) mass [kg]
    "m_wr",  # rear wheel (unsprung) mass [kg]
    "l_f",  # distance centre of mass -> front axle [m]
    "l_r",  # distance centre of mass -> rear axle [m]
    "k_bf",  # front suspension spring stiffness [N/m]
    "k_br",  # rear suspension spring stiffness [N/m]
    "c_bf",  # front suspension damping [N s/m]
    "c_br",  # rear suspension damping [N s/m]
    "k_wf",  # front tyre stiffness [N/m]
    "k_wr",  # rear tyre stiffness [N/m]
    "omega_lpf_f",  # slow-active front low-pass natural frequency [rad/s]
    "omega_lpf_r",  # slow-active rear low-pass natural frequency [rad/s]
    "zeta_lpf_f",  # slow-active front low-pass damping ratio [-]
    "zeta_lpf_r",  # slow-active rear low-pass damping ratio [-]
    "omega_fa_f",  # full-active front actuator bandwidth [rad/s]
    "omega_fa_r",  # full-active rear actuator bandwidth [rad/s]
    "g",  # gravitational acceleration [m/s^2]
)

UNITS: dict[str, str] = {
    "M_b": "kg", "J_y": "kg m^2", "m_wf": "kg", "m_wr": "kg", "l_f": "m", "l_r": "m",
    "k_bf": "N/m", "k_br": "N/m", "c_bf": "N s/m", "c_br": "N s/m",
    "k_wf": "N/m", "k_wr": "N/m", "omega_lpf_f": "rad/s", "omega_lpf_r": "rad/s",
    "zeta_lpf_f": "-", "zeta_lpf_r": "-", "omega_fa_f": "rad/s", "omega_fa_r": "rad/s",
    "g": "m/s^2",
}

COORDINATES: tuple[str, ...] = ("z_b", "theta", "z_wf", "z_wr")
_VELOCITIES: tuple[str, ...] = ("dz_b", "dtheta", "dz_wf", "dz_wr")

_ACTUATOR_STATES: dict[str, tuple[str, ...]] = {
    "passive": (),
    # u' (low-pass output = actuator displacement) and its rate, per axle
    "slow-active": ("s_f", "s_r", "ds_f", "ds_r"),
    # lagged actuator force, per axle
    "full-active": ("F_f", "F_r"),
    "full-active-ideal": (),
}

DISTURBANCES: tuple[str, ...] = ("h_f", "h_r")
CONTROLS: tuple[str, ...] = ("u_f", "u_r")

#: Performance outputs, thesis eq. (2.25a).
PERFORMANCE: tuple[str, ...] = (
    "tyre_f",  # z_wf - h_f [m]
    "tyre_r",  # z_wr - h_r [m]
    "heave_acc",  # body heave acceleration at the centre of mass [m/s^2]
    "pitch_acc",  # body pitch acceleration [rad/s^2]
    "travel_f",  # z_bf - z_wf [m]
    "travel_r",  # z_br - z_wr [m]
    "cmd_f",  # actuator command u_f [m (slow-active) or N (full-active)]
    "cmd_r",
)

#: Measured outputs, thesis eq. (2.25b); prefixed ``y_`` so that names stay unique.
MEASURED: tuple[str, ...] = (
    "y_heave_acc",
    "y_pitch_acc",
    "y_wheel_acc_f",
    "y_wheel_acc_r",
    "y_travel_f",
    "y_travel_r",
    "y_pitch_rate",
)

#: Monitor outputs used by the effort metrics: the force the actuator transmits
#: (dynamic part, N) and its extension rate (m/s); their product is the power
#: the actuator delivers.
MONITOR: tuple[str, ...] = ("act_force_f", "act_force_r", "act_speed_f", "act_speed_r")

DESCRIPTIONS: dict[str, str] = {
    "z_b": "body heave at the centre of mass [m]",
    "theta": "body pitch, positive nose down [rad]",
    "z_wf": "front wheel vertical displacement [m]",
    "z_wr": "rear wheel vertical displacement [m]",
    "dz_b": "body heave velocity [m/s]",
    "dtheta": "body pitch rate [rad/s]",
    "dz_wf": "front wheel vertical velocity [m/s]",
    "dz_wr": "rear wheel vertical velocity [m/s]",
    "s_f": "front actuator displacement u'_f (low-pass output) [m]",
    "s_r": "rear actuator displacement u'_r (low-pass output) [m]",
    "ds_f": "front actuator displacement rate [m/s]",
    "ds_r": "rear actuator displacement rate [m/s]",
    "F_f": "front actuator force (lag output) [N]",
    "F_r": "rear actuator force (lag output) [N]",
    "h_f": "road height under the front tyre [m]",
    "h_r": "road height under the rear tyre [m]",
    "u_f": "front actuator command [m slow-active, N full-active]",
    "u_r": "rear actuator command [m slow-active, N full-active]",
    "tyre_f": "front tyre compression z_wf - h_f [m]",
    "tyre_r": "rear tyre compression z_wr - h_r [m]",
    "heave_acc": "body heave acceleration [m/s^2]",
    "pitch_acc": "body pitch acceleration [rad/s^2]",
    "travel_f": "front suspension travel z_bf - z_wf [m]",
    "travel_r": "rear suspension travel z_br - z_wr [m]",
    "cmd_f": "front actuator command [m or N]",
    "cmd_r": "rear actuator command [m or N]",
    "y_heave_acc": "measured body heave acceleration [m/s^2]",
    "y_pitch_acc": "measured body pitch acceleration [rad/s^2]",
    "y_wheel_acc_f": "measured front wheel acceleration [m/s^2]",
    "y_wheel_acc_r": "measured rear wheel acceleration [m/s^2]",
    "y_travel_f": "measured front suspension travel [m]",
    "y_travel_r": "measured rear suspension travel [m]",
    "y_pitch_rate": "measured body pitch rate [rad/s]",
    "act_force_f": "force transmitted by the front actuator, dynamic part [N]",
    "act_force_r": "force transmitted by the rear actuator, dynamic part [N]",
    "act_speed_f": "front actuator extension rate [m/s]",
    "act_speed_r": "rear actuator extension rate [m/s]",
}

#: Matrix blocks of the linear plant, with their (row group, column group).
MATRIX_BLOCKS: dict[str, tuple[str, str]] = {
    "A": ("states", "states"),
    "B1": ("states", "disturbances"),
    "B2": ("states", "controls"),
    "C1": ("performance", "states"),
    "D11": ("performance", "disturbances"),
    "D12": ("performance", "controls"),
    "C2": ("measured", "states"),
    "D21": ("measured", "disturbances"),
    "D22": ("measured", "controls"),
    "Cm": ("monitor", "states"),
    "Dm1": ("monitor", "disturbances"),
    "Dm2": ("monitor", "controls"),
}


def check_model(model: str) -> str:
    """Return ``model`` if it is a known model name, else raise a clear error."""
    if model not in MODELS:
        raise SymsuspError(
            f"unknown model {model!r}; valid models are: {', '.join(MODELS)}"
        )
    return model


def states(model: str) -> tuple[str, ...]:
    """State names of ``model`` in order: coordinates, velocities, actuator states."""
    return COORDINATES + _VELOCITIES + _ACTUATOR_STATES[check_model(model)]


def disturbances(model: str) -> tuple[str, ...]:
    """Disturbance input names ``w`` of ``model``."""
    check_model(model)
    return DISTURBANCES


def controls(model: str) -> tuple[str, ...]:
    """Control input names ``u`` of ``model`` (empty for the passive car)."""
    return () if check_model(model) == "passive" else CONTROLS


def performance(model: str) -> tuple[str, ...]:
    """Performance output names ``z`` of ``model`` (eq. 2.25a)."""
    if check_model(model) == "passive":
        return tuple(n for n in PERFORMANCE if not n.startswith("cmd_"))
    return PERFORMANCE


def measured(model: str) -> tuple[str, ...]:
    """Measured output names ``y`` of ``model`` (eq. 2.25b)."""
    check_model(model)
    return MEASURED


def monitor(model: str) -> tuple[str, ...]:
    """Monitor output names (actuator force and speed) of ``model``."""
    return () if check_model(model) == "passive" else MONITOR


def group(model: str, name: str) -> tuple[str, ...]:
    """Signal names of a group (``'states'``, ``'disturbances'``, ...) of ``model``."""
    groups = {
        "states": states, "disturbances": disturbances, "controls": controls,
        "performance": performance, "measured": measured, "monitor": monitor,
    }
    if name not in groups:
        raise SymsuspError(f"unknown signal group {name!r}; valid: {', '.join(groups)}")
    return groups[name](model)


def inputs(model: str) -> tuple[str, ...]:
    """All input names of the plant returned by :func:`symsusp.plant`: ``w`` then ``u``."""
    return disturbances(model) + controls(model)


def outputs(model: str) -> tuple[str, ...]:
    """All output names of the plant returned by :func:`symsusp.plant`: ``z``, ``y``, monitor."""
    return performance(model) + measured(model) + monitor(model)


def check_matrix(name: str) -> str:
    """Return ``name`` if it is a known matrix block, else raise a clear error."""
    if name not in MATRIX_BLOCKS:
        raise SymsuspError(
            f"unknown matrix {name!r}; valid matrices are: {', '.join(MATRIX_BLOCKS)}"
        )
    return name
