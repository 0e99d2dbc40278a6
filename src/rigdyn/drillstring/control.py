"""Top-drive controllers for the 2-DOF drill-string: sliding mode (thesis 4.4) and two baselines.

Every controller here drives :func:`rigdyn.drillstring.models.two_dof` (measured states
x1 = w_t [rad/s], x2 = theta_t - theta_b [rad], x3 = w_b [rad/s]) and shares these conventions:

* **On/off windows.** The controller acts in up to :data:`MAX_WINDOWS` time windows [on, off); outside
  them the motor gives the open-loop torque T_0. Whether it acts is decided from the command's own
  time argument, so with an actuator delay d the motor still applies T_0 during [on, on + d]
  (closed_loop evaluates the command at t - d on the delayed states).
* **Restart at switch-on.** A timed guard (t minus the next switching time; the discrete state counts
  the switchings) resets the internal states at every switch-on; while off they are frozen.
* **Actuator.** The delay is the core's :class:`~rigdyn.core.closed_loop.Actuator`, a parameter of
  the loop (``"actuator.delay"``) like the floor and the ceiling of the motor torque, which are
  clipped in the command (the same thing, since the core clips the delayed command too): no value of
  any of them compiles the integrators anew.

Sliding mode (Eqs 4.22-4.27; the thesis' c_rt is c_t, I1 = int_t0^t (x1 - w_d),
I2 = int_t0^t (x1 - x3) = x2 - x2(t0))::

    s    = (x1 - w_d) + lambda I1 + lambda I2
    T_eq = (c^ + c_t^) x1 - c^ x3 + k^ x2 - J_t^ lambda (x1 - w_d) - J_t^ lambda (x1 - x3)
    T_sw = - sum_i M_i q_i s / (|s| + delta1 exp(-delta2 Q_i)) - kappa s,   Q_i = int_t0^t q_i
    (M_i, q_i) = (M_c, |x1 - x3|), (M_ct, |x1|), (M_k, |x2|), (M_Jt, lambda |x1 - w_d|), (M_Jt, lambda |x1 - x3|)

PI speed loop ("soft speed" style): T = T_0 + k_p (w_d - x1) + k_i I, I' = w_d - x1.

Torque feedback ("soft torque" style): the string torque T_s = k^ x2 + c^ (x1 - x3), high-pass
filtered (time constant tau), lowers the speed set-point so that the top yields to torque surges:
e = w_d - x1 - g_T (T_s - F), F' = (T_s - F) / tau, T = T_0 + k_p e + k_i I, I' = e.

The three laws share one compiled controller (the law is a code in the parameter array), and the
actuator delay is a parameter value, so every controller with any delay, 0 included, runs on the same
compiled integrators.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields
from typing import ClassVar

import numba
import numpy as np

from rigdyn.core.closed_loop import Actuator, ClosedLoopParams, Controller, closed_loop
from rigdyn.core.system import Guard, Params, System, Variable, stage_kernel
from rigdyn.drillstring.models import TwoDofParams, two_dof
from rigdyn.errors import ConfigError

MAX_WINDOWS = 4
N_GAINS = 12  # law-specific entries of the shared parameter layout
SLIDING_MODE, PI_SPEED, SOFT_TORQUE = 0, 1, 2
_NEVER = math.inf
# the shared layout: [on_1, off_1, ..., on_4, off_4, T_0, floor, ceiling, law, w_d, gains(12)]
_T0, _FLOOR, _CEIL, _LAW, _WD, _G = 8, 9, 10, 11, 12, 13


@dataclass(frozen=True)
class TopDriveParams(Params):
    """The leading fields of every top-drive controller: windows, open-loop torque, torque limits.

    Subclasses add ``target_speed`` and their gains (``GAINS``, in layout order); :meth:`to_array`
    writes the shared layout of the module docstring, which :meth:`names` and :meth:`index` follow.
    """

    on_1: float = _NEVER  # switch-on time of window 1 [s]
    off_1: float = _NEVER  # switch-off time of window 1 [s]
    on_2: float = _NEVER  # [s]
    off_2: float = _NEVER  # [s]
    on_3: float = _NEVER  # [s]
    off_3: float = _NEVER  # [s]
    on_4: float = _NEVER  # [s]
    off_4: float = _NEVER  # [s]
    open_loop_torque: float = 39.57  # motor torque while the controller is off T_0 [N m], section 4.3.2
    floor: float = -math.inf  # smallest torque the motor applies [N m] (22.62 in section 4.6)
    ceiling: float = math.inf  # largest torque the motor applies [N m] (none given in the thesis)
    target_speed: float = 3.1  # desired top and bit speed w_d [rad/s], section 4.4.2

    LAW: ClassVar[int] = -1  # law code in the shared layout (subclasses)
    GAINS: ClassVar[tuple[str, ...]] = ()  # law-specific fields in layout order (subclasses)

    def __post_init__(self) -> None:
        if not self.floor < self.ceiling:
            raise ConfigError("ceiling", self.ceiling, f"a torque above the floor {self.floor} [N m]")
        times = [getattr(self, f"{e}_{i}") for i in range(1, MAX_WINDOWS + 1) for e in ("on", "off")]
        finite = [v for v in times if math.isfinite(v)]
        if any(b < a for a, b in zip(times, times[1:])) or any(v < 0 for v in finite):
            raise ConfigError("windows", tuple(times), "increasing times >= 0 [s] (on_1 <= off_1 <= on_2 ...)")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        base = tuple(f.name for f in fields(TopDriveParams))
        pad = tuple(f"unused_{i}" for i in range(N_GAINS - len(cls.GAINS)))
        return base[:_LAW] + ("law",) + base[_LAW:] + cls.GAINS + pad

    def to_array(self) -> np.ndarray:
        values = {f.name: float(getattr(self, f.name)) for f in fields(self)} | {"law": float(self.LAW)}
        return np.array([values.get(n, 0.0) for n in self.names()])

    def windows(self) -> tuple[tuple[float, float], ...]:
        """The windows [(on, off)] [s] that ever switch on."""
        pairs = [(getattr(self, f"on_{i}"), getattr(self, f"off_{i}")) for i in range(1, MAX_WINDOWS + 1)]
        return tuple((a, b) for a, b in pairs if math.isfinite(a))


def window_fields(windows) -> dict[str, float]:
    """Fields ``on_i``/``off_i`` for a sequence of (on, off) windows [s]; off may be inf (stays on).

    Raises
    ------
    ConfigError
        For more than MAX_WINDOWS windows.
    """
    windows = [tuple(map(float, w)) for w in windows]
    if len(windows) > MAX_WINDOWS or any(len(w) != 2 for w in windows):
        raise ConfigError("windows", windows, f"at most {MAX_WINDOWS} (on, off) pairs")
    out = {}
    for i in range(MAX_WINDOWS):
        on, off = windows[i] if i < len(windows) else (_NEVER, _NEVER)
        out[f"on_{i + 1}"], out[f"off_{i + 1}"] = on, off
    return out


@dataclass(frozen=True)
class SlidingModeParams(TopDriveParams):
    """Sliding-mode controller, Eqs 4.22-4.27; defaults: section 4.4.2 case 1 (spec)."""

    surface_gain: float = 0.8  # lambda [1/s], section 4.4.2
    c_hat: float = 0.0051  # estimated string damping [N m s/rad], section 4.4.2
    ct_hat: float = 10.47  # estimated motor damping [N m s/rad], section 4.4.2
    k_hat: float = 10.0  # estimated string stiffness [N m/rad], section 4.4.2
    jt_hat: float = 13.92  # estimated motor inertia [kg m^2], section 4.4.2
    m_c: float = 0.00255  # bound on |c^ - c| [N m s/rad], section 4.4.2
    m_ct: float = 3.0  # bound on |c_t^ - c_t| [N m s/rad], section 4.4.2
    m_k: float = 5.0  # bound on |k^ - k| [N m/rad], section 4.4.2
    m_jt: float = 2.0  # bound on |J_t^ - J_t| [kg m^2], section 4.4.2
    delta1: float = 0.01  # boundary-layer width [rad/s], section 4.4.2
    delta2: float = 1e-5  # decay rate of the boundary layer [1/(unit of the integral of q_i)], section 4.4.2
    kappa: float = 1.0  # proportional reaching gain [N m s/rad], section 4.4.2

    LAW = SLIDING_MODE
    GAINS = ("surface_gain", "c_hat", "ct_hat", "k_hat", "jt_hat", "m_c", "m_ct", "m_k", "m_jt", "delta1",
             "delta2", "kappa")


@dataclass(frozen=True)
class PISpeedParams(TopDriveParams):
    """PI loop on the top speed ("soft speed" style baseline, not in the thesis). Default gains: the best
    of a coarse grid on the delayed rig (scenario drill_control_comparison, ``tune_baselines``)."""

    proportional_gain: float = 50.0  # k_p [N m s/rad]
    integral_gain: float = 20.0  # k_i [N m/rad]

    LAW = PI_SPEED
    GAINS = ("proportional_gain", "integral_gain")


@dataclass(frozen=True)
class SoftTorqueParams(TopDriveParams):
    """PI loop whose set-point yields to the high-passed string torque (baseline, not in the thesis).
    Default gains: the best of a coarse grid on the delayed rig (as for :class:`PISpeedParams`)."""

    proportional_gain: float = 50.0  # k_p [N m s/rad]
    integral_gain: float = 5.0  # k_i [N m/rad]
    torque_gain: float = 0.03  # set-point drop per N m of high-passed string torque g_T [rad/(s N m)]
    filter_time: float = 3.0  # high-pass time constant tau [s]
    k_hat: float = 10.0  # string stiffness used to estimate the string torque [N m/rad]
    c_hat: float = 0.0051  # string damping used to estimate the string torque [N m s/rad]

    LAW = SOFT_TORQUE
    GAINS = ("proportional_gain", "integral_gain", "torque_gain", "filter_time", "k_hat", "c_hat")


# ---- kernels (pc in the shared layout) -----------------------------------------------------------
# The command, the derivative and the switching guard run at every integrator stage: stage kernels
# (core.system), compiled without reference counting and inlined by LLVM into the integrators' loops.
# They allocate nothing; the restart runs only at switchings and keeps numba's defaults.

@stage_kernel
def controller_on(t, pc):
    """True while t lies in one of the windows [on_i, off_i)."""
    for i in range(MAX_WINDOWS):
        if pc[2 * i] <= t < pc[2 * i + 1]:
            return True
    return False


@stage_kernel
def _sliding_mode(y, xc, pc):
    wd, lam = pc[_WD], pc[_G]
    c, ct, k, jt = pc[_G + 1], pc[_G + 2], pc[_G + 3], pc[_G + 4]
    m_c, m_ct, m_k, m_jt = pc[_G + 5], pc[_G + 6], pc[_G + 7], pc[_G + 8]
    d1, d2, kappa = pc[_G + 9], pc[_G + 10], pc[_G + 11]
    x1, x2, x3 = y[0], y[1], y[2]
    s = (x1 - wd) + lam * xc[0] + lam * xc[1]
    t_eq = (c + ct) * x1 - c * x3 + k * x2 - jt * lam * (x1 - wd) - jt * lam * (x1 - x3)
    a = abs(s)
    t_sw = -(m_c * abs(x1 - x3) * s / (a + d1 * math.exp(-d2 * xc[2]))
             + m_ct * abs(x1) * s / (a + d1 * math.exp(-d2 * xc[3]))
             + m_k * abs(x2) * s / (a + d1 * math.exp(-d2 * xc[4]))
             + m_jt * lam * abs(x1 - wd) * s / (a + d1 * math.exp(-d2 * xc[5]))
             + m_jt * lam * abs(x1 - x3) * s / (a + d1 * math.exp(-d2 * xc[6]))) - kappa * s
    return t_eq + t_sw


@stage_kernel
def _string_torque_estimate(y, k_hat, c_hat):
    return k_hat * y[1] + c_hat * (y[0] - y[2])


@stage_kernel
def _soft_torque_error(y, xc, pc):
    t_string = _string_torque_estimate(y, pc[_G + 4], pc[_G + 5])
    return pc[_WD] - y[0] - pc[_G + 2] * (t_string - xc[1])


@stage_kernel
def top_drive_command(t, y, yd, xc, zc, pc, out):
    law = int(pc[_LAW])
    if not controller_on(t, pc):
        torque = pc[_T0]
    elif law == SLIDING_MODE:
        torque = _sliding_mode(y, xc, pc)
    elif law == PI_SPEED:
        torque = pc[_T0] + pc[_G] * (pc[_WD] - y[0]) + pc[_G + 1] * xc[0]
    else:
        torque = pc[_T0] + pc[_G] * _soft_torque_error(y, xc, pc) + pc[_G + 1] * xc[0]
    out[0] = min(max(torque, pc[_FLOOR]), pc[_CEIL])


@stage_kernel
def top_drive_derivative(t, y, xc, pc, dxc):
    for i in range(dxc.shape[0]):
        dxc[i] = 0.0
    if not controller_on(t, pc):
        return
    law = int(pc[_LAW])
    x1, x2, x3 = y[0], y[1], y[2]
    if law == SLIDING_MODE:
        lam = pc[_G]
        dxc[0] = x1 - pc[_WD]
        dxc[1] = x1 - x3
        dxc[2] = abs(x1 - x3)
        dxc[3] = abs(x1)
        dxc[4] = abs(x2)
        dxc[5] = lam * abs(x1 - pc[_WD])
        dxc[6] = lam * abs(x1 - x3)
    elif law == PI_SPEED:
        dxc[0] = pc[_WD] - x1
    else:
        dxc[0] = _soft_torque_error(y, xc, pc)
        dxc[1] = (_string_torque_estimate(y, pc[_G + 4], pc[_G + 5]) - xc[1]) / pc[_G + 3]


@stage_kernel
def _next_switch(t, y, xc, zc, pc):
    """t minus the next switching time; zc[0] counts the switchings so far (even: off)."""
    n = int(zc[0])
    if n >= 2 * MAX_WINDOWS:
        return np.nan
    return t - pc[n]


@numba.njit(cache=True)
def _restart(t, y, xc, zc, pc):
    if int(zc[0]) % 2 == 0:  # switching on: the internal states start afresh
        for i in range(xc.shape[0]):
            xc[i] = 0.0
        if int(pc[_LAW]) == SOFT_TORQUE:  # the filter starts at the present torque (no jump)
            xc[1] = _string_torque_estimate(y, pc[_G + 4], pc[_G + 5])
    zc[0] += 1.0


_STATES = (
    Variable("controller_state_1", "rad", "SMC: I1 = int (w_t - w_d); PI: int (w_d - w_t); soft torque: int e"),
    Variable("controller_state_2", "rad", "SMC: I2 = int (w_t - w_b); soft torque: low-passed string torque F [N m]"),
    Variable("controller_state_3", "rad", "SMC: int |w_t - w_b|"),
    Variable("controller_state_4", "rad", "SMC: int |w_t|"),
    Variable("controller_state_5", "rad s", "SMC: int |twist|"),
    Variable("controller_state_6", "rad", "SMC: int lambda |w_t - w_d| [rad/s]"),
    Variable("controller_state_7", "rad", "SMC: int lambda |w_t - w_b| [rad/s]"),
)


@functools.cache
def top_drive_controller() -> Controller:
    """The compiled top-drive controller (sliding mode, PI speed or soft torque, by parameters)."""
    return Controller("top_drive", SlidingModeParams(), top_drive_command, states=_STATES,
                      derivative=top_drive_derivative,
                      discrete=(Variable("switchings", "1", "controller switch-on/off events so far"),),
                      guards=(Guard("switch", _next_switch, +1, _restart),))


@functools.cache
def _loop_structure() -> System:
    # built with a delay, so that the delay is a parameter value, 0 included (the integrators read the
    # present state for a lag of 0): one compiled loop for every delay
    return closed_loop(two_dof(), top_drive_controller(), Actuator(delay=1.0))


def drill_loop(plant: TwoDofParams, controller: TopDriveParams, *, delay: float = 0.0) -> System:
    """The 2-DOF drill-string with a top-drive controller and an actuator delay, as one System.

    Parameters
    ----------
    plant : TwoDofParams
        The 2-DOF model's parameters (SI).
    controller : SlidingModeParams, PISpeedParams or SoftTorqueParams
        The controller with its settings, windows, open-loop torque and torque floor/ceiling [N m].
    delay : float
        Actuator transport delay [s] (0.4 in section 4.6).

    Returns
    -------
    System
        States (top_speed, twist, bit_speed, controller_state_1..7); modes stick, slip; discrete
        state: the switching count; the delay is its parameter ``"actuator.delay"``. Every
        controller with any delay, 0 included, shares the compiled integrators.
    """
    if not isinstance(plant, TwoDofParams):
        raise ConfigError("plant", type(plant).__name__, "TwoDofParams")
    if not isinstance(controller, TopDriveParams) or controller.LAW < 0:
        raise ConfigError("controller", type(controller).__name__,
                          "SlidingModeParams, PISpeedParams or SoftTorqueParams")
    if not (math.isfinite(delay) and delay >= 0):
        raise ConfigError("delay", delay, "a finite delay >= 0 [s]")
    loop = _loop_structure()
    return loop.with_params(ClosedLoopParams(plant, controller, Actuator(delay=float(delay)), loop.params.sensor))


def loop_initial_state(loop: System, plant_state=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Composed initial state: the plant's (default: at rest, no twist), then the controller's zeros."""
    return np.concatenate([np.asarray(plant_state, dtype=float), np.zeros(loop.n_states - 3)])


def loop_initial_discrete(controller: TopDriveParams, t_start: float = 0.0) -> np.ndarray:
    """The switching count for a run that starts at ``t_start`` [s] (its initial discrete state)."""
    times = controller.to_array()[:_T0]
    return np.array([float(np.sum(times <= t_start))])


def switching_times(controller: TopDriveParams, delay: float = 0.0) -> list[float]:
    """Times [s] at which the applied torque switches law: window edges shifted by the delay."""
    return sorted(t + delay for w in controller.windows() for t in w if math.isfinite(t))
