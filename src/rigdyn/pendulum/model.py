"""The vertically excited (parametric) pendulum of the rig, thesis Eqs. 6.1-6.4 and 6.15.

Dimensional form (SI, Eq. 6.1 divided by m l, with the motor torque and an excitation disturbance)::

    theta_tt = -(c/m) theta_t - ((g + Y_tt(t) + g d(t)) / l) sin(theta) + (g / l) u(t)

theta [rad] is measured from the hanging position, Y(t) [m] is the vertical displacement of the pivot,
u = (motor torque) / (m g l) [1] is the plant's first input and d = (base-acceleration disturbance) / g
[1] its second (noise added to the excitation, Fig. 6.10). With tau = w_n t, w_n = sqrt(g / l),
y = Y / l and gamma = (c/m) / w_n this is the nondimensional Eq. 6.15,

    theta'' + gamma theta' + (1 + y''(tau) + d) sin(theta) = u,

and for harmonic forcing Y = A cos(Omega t), y'' = -p cos(w tau) with w = Omega / w_n and
p = A Omega^2 / g (Eq. 6.3). :func:`to_nondimensional` and :func:`harmonic_forcing` convert.

State (SI): ``[theta, omega, effort, impulse, *forcing states]`` with ``omega = theta_t`` [rad/s],
``effort`` the integral of |u| and ``impulse`` the integral of u [s] (the integrators record states
only: the time average of |u| is effort / t, and u itself the slope of impulse). The forcing is a
separate object (:class:`HarmonicForcing`) that brings its own states (here the forcing phase phi, its
rate phi_t and the rate's slope phi_tt, which the controllers read like the rig's accelerometer) and
the pivot acceleration Y_tt, so another forcing (a multi-sine sea wave) plugs into the same pendulum.

A forcing is a :class:`Forcing`: a frozen :class:`~rigdyn.core.system.Params` dataclass (its values
follow the pendulum's three in the parameter array) whose class carries ``states`` (Variables from
index ``FORCING`` on), ``rhs`` (a module-level kernel that computes Y_tt from t, the forcing states and
its parameters, calls :func:`pendulum_dynamics` and writes the forcing states' derivatives),
``history`` (the state before t0), ``current_period`` (the forcing period [s] from its states, read by
time-delayed feedback) and ``guards`` (e.g. the corners of a ramp). Module-level kernels keep the
compiled code cached on disk (closures would compile in every process).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numba
import numpy as np

from typing import ClassVar, Protocol

from rigdyn.core.system import Guard, Kernel, Mode, Params, System, Variable
from rigdyn.errors import ConfigError

__all__ = [
    "EFFORT",
    "FORCING",
    "IMPULSE",
    "OMEGA",
    "THETA",
    "Forcing",
    "HarmonicForcing",
    "Nondimensional",
    "PendulumParams",
    "PendulumRigParams",
    "forcing_profile",
    "harmonic_forcing",
    "initial_state",
    "natural_frequency",
    "nondimensional_rhs",
    "pendulum_dynamics",
    "pendulum_system",
    "reciprocal",
    "to_nondimensional",
]

THETA, OMEGA, EFFORT, IMPULSE, FORCING = 0, 1, 2, 3, 4  # state indices; the forcing's states start at FORCING
N_PENDULUM_PARAMS = 3  # length, gravity, damping: the forcing's parameters follow in the array
TWO_PI = 2.0 * math.pi

RIG_LENGTH = 0.271  # pendulum length l [m], thesis section 6.2 / spec
GRAVITY = 9.81  # [m/s^2]


@numba.njit(cache=True)
def reciprocal(v):
    """1 / v [1 / unit of v], inf for 0. Kernels divide only through this: a plain ``/`` carries
    Python's ZeroDivisionError check, which makes the compiled ensemble loop several times slower,
    while a guarded division lets the compiler drop it."""
    return 1.0 / v if v != 0.0 else math.inf


def natural_frequency(length: float = RIG_LENGTH, gravity: float = GRAVITY) -> float:
    """w_n = sqrt(g / l) [rad/s] (6.0166 rad/s for the rig)."""
    return math.sqrt(gravity / length)


class Forcing(Protocol):
    """What :func:`pendulum_system` needs from a forcing (module docstring)."""

    states: ClassVar[tuple[Variable, ...]]
    rhs: ClassVar[Kernel]
    history: ClassVar[Kernel]
    current_period: ClassVar[Kernel]
    guards: ClassVar[tuple[Guard, ...]]

    def to_array(self) -> np.ndarray: ...


@dataclass(frozen=True)
class PendulumParams(Params):
    """The pendulum itself (SI). ``damping`` is c/m = gamma w_n; :meth:`with_gamma` sets it from gamma."""

    length: float = RIG_LENGTH  # l [m], thesis section 6.2
    gravity: float = GRAVITY  # g [m/s^2]
    damping: float = 0.03 * natural_frequency()  # c/m [1/s]; gamma = 0.03 (spec, harmonic studies)

    def __post_init__(self) -> None:
        for name in ("length", "gravity"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ConfigError(f"pendulum.{name}", getattr(self, name), "a finite number > 0")
        if not (math.isfinite(self.damping) and self.damping >= 0):
            raise ConfigError("pendulum.damping", self.damping, "a finite number >= 0 [1/s]")

    @property
    def natural_frequency(self) -> float:
        """w_n = sqrt(g / l) [rad/s]."""
        return natural_frequency(self.length, self.gravity)

    @property
    def gamma(self) -> float:
        """Nondimensional damping gamma = (c/m) / w_n [1]."""
        return self.damping / self.natural_frequency

    def with_gamma(self, gamma: float) -> "PendulumParams":
        """A copy whose damping c/m [1/s] gives the nondimensional damping ``gamma``."""
        return dataclasses.replace(self, damping=gamma * self.natural_frequency)


@dataclass(frozen=True)
class HarmonicForcing(Params):
    """Shaker motion Y = A cos(phi(t)) with an optional frequency ramp at constant displacement A.

    The frequency f(t) [Hz] is ``frequency`` until ``hold``, goes linearly to ``low_frequency`` over
    ``ramp_down`` seconds, back to ``frequency`` over ``ramp_up`` seconds, and stays there (no ramp
    when both durations are 0). phi(t) = phase + 2 pi int_0^t f, so the pivot acceleration is
    Y_tt = -A (phi_t^2 cos phi + phi_tt sin phi) (spec, Fig. 6.9) and p = A (2 pi f)^2 / g follows
    the frequency squared.
    """

    amplitude: float = 0.01  # shaker displacement amplitude A [m]
    frequency: float = 2.0  # forcing frequency f0 before and after the ramp [Hz]
    phase: float = 0.0  # forcing phase phi at t = 0 [rad]
    hold: float = 0.0  # time at f0 before the ramp starts [s]
    ramp_down: float = 0.0  # duration of the ramp from f0 to low_frequency [s]
    low_frequency: float = 2.0  # frequency at the end of the downward ramp [Hz]
    ramp_up: float = 0.0  # duration of the ramp from low_frequency back to f0 [s]

    def __post_init__(self) -> None:
        for name in ("frequency", "low_frequency"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ConfigError(f"forcing.{name}", getattr(self, name), "a finite frequency > 0 [Hz]")
        for name in ("amplitude", "hold", "ramp_down", "ramp_up"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ConfigError(f"forcing.{name}", getattr(self, name), "a finite number >= 0")
        if not math.isfinite(self.phase):
            raise ConfigError("forcing.phase", self.phase, "a finite angle [rad]")

    # what the pendulum needs from any forcing (see pendulum_system)
    states = (Variable("forcing_phase", "rad", "forcing phase phi (unwrapped)"),
              Variable("forcing_rate", "rad/s", "forcing angular frequency dphi/dt"),
              Variable("forcing_rate_change", "rad/s^2", "rate of change of the forcing angular frequency"))

    @property
    def period(self) -> float:
        """Forcing period at t = 0 [s] (constant without a ramp)."""
        return 1.0 / self.frequency

    @property
    def has_ramp(self) -> bool:
        """Whether the frequency changes at all (a ramp of zero length on one side is a jump)."""
        return self.ramp_down > 0 or self.ramp_up > 0

    @property
    def lowest_frequency(self) -> float:
        """Lowest frequency the profile reaches [Hz]."""
        return min(self.frequency, self.low_frequency) if self.has_ramp else self.frequency

    @property
    def duration(self) -> float:
        """End of the ramp [s] (hold + ramp_down + ramp_up)."""
        return self.hold + self.ramp_down + self.ramp_up

    def p_at(self, frequency: float, gravity: float = GRAVITY) -> float:
        """Nondimensional amplitude p = A (2 pi f)^2 / g [1] at ``frequency`` [Hz]."""
        return self.amplitude * (TWO_PI * frequency) ** 2 / gravity


@numba.njit(cache=True)
def forcing_profile(t, pf):
    """(phi [rad], phi_t [rad/s], phi_tt [rad/s^2]) of :class:`HarmonicForcing` at t [s], closed form.

    ``pf`` is ``HarmonicForcing.to_array()``; phi_tt is the slope of the segment that starts at or
    before t. Before t = 0 the initial frequency continues."""
    f0, phi0, hold, down, fl, up = pf[1], pf[2], pf[3], pf[4], pf[5], pf[6]
    t1 = hold
    t2 = t1 + down
    t3 = t2 + up
    if t < t1:
        return phi0 + TWO_PI * f0 * t, TWO_PI * f0, 0.0
    phase = phi0 + TWO_PI * f0 * t1
    if t < t2:
        s = t - t1
        slope = (fl - f0) / down
        return phase + TWO_PI * (f0 * s + 0.5 * slope * s * s), TWO_PI * (f0 + slope * s), TWO_PI * slope
    phase += math.pi * (f0 + fl) * down
    if t < t3:
        s = t - t2
        slope = (f0 - fl) / up
        return phase + TWO_PI * (fl * s + 0.5 * slope * s * s), TWO_PI * (fl + slope * s), TWO_PI * slope
    phase += math.pi * (fl + f0) * up
    return phase + TWO_PI * f0 * (t - t3), TWO_PI * f0, 0.0


@numba.njit(cache=True)
def _slope_after(t, pf):
    """phi_tt [rad/s^2] on the segment of the profile that follows t (0 outside the ramp)."""
    t1 = pf[3]
    t2 = t1 + pf[4]
    t3 = t2 + pf[6]
    if t < t1 or t >= t3:
        return 0.0
    if t < t2:
        return TWO_PI * (pf[5] - pf[1]) * reciprocal(pf[4])
    return TWO_PI * (pf[1] - pf[5]) * reciprocal(pf[6])


@numba.njit(cache=True)
def _rate_after(t, pf):
    """phi_t [rad/s] just after t (a zero-length ramp is a jump of the frequency)."""
    f0, fl = pf[1], pf[5]
    t1 = pf[3]
    t2 = t1 + pf[4]
    t3 = t2 + pf[6]
    if t < t1 or t >= t3:
        return TWO_PI * f0
    if t < t2:
        return TWO_PI * (f0 + (fl - f0) * (t - t1) * reciprocal(pf[4]))
    return TWO_PI * (fl + (f0 - fl) * (t - t2) * reciprocal(pf[6]))


@numba.njit(cache=True)
def _corner_time(p, index):
    """Time [s] of corner ``index`` (0, 1, 2) of the frequency profile."""
    a = N_PENDULUM_PARAMS
    corner = p[a + 3]
    if index >= 1:
        corner += p[a + 4]
    if index >= 2:
        corner += p[a + 6]
    return corner


@numba.njit(cache=True)
def ramp_start(t, x, u, z, p):
    """Guard: the downward ramp starts (t = hold)."""
    return t - _corner_time(p, 0)


@numba.njit(cache=True)
def ramp_turn(t, x, u, z, p):
    """Guard: the upward ramp starts (t = hold + ramp_down)."""
    return t - _corner_time(p, 1)


@numba.njit(cache=True)
def ramp_end(t, x, u, z, p):
    """Guard: the ramp ends (t = hold + ramp_down + ramp_up)."""
    return t - _corner_time(p, 2)


@numba.njit(cache=True)
def _enter_segment(x, p, index):
    """phi_t and phi_tt of the segment that starts at corner ``index``, evaluated at the corner time
    itself (not at the located crossing), so a continuous profile is not disturbed and a zero-length
    ramp (a frequency jump) is taken. phi needs no reset: between corners it is quadratic in t, which
    RK4 integrates exactly, and the steps are split at the corners."""
    pf = p[N_PENDULUM_PARAMS:]
    corner = _corner_time(p, index)
    x[FORCING + 1] = _rate_after(corner, pf)
    x[FORCING + 2] = _slope_after(corner, pf)


@numba.njit(cache=True)
def enter_ramp_down(t, x, u, z, p):
    """Reset at ramp_start."""
    _enter_segment(x, p, 0)


@numba.njit(cache=True)
def enter_ramp_up(t, x, u, z, p):
    """Reset at ramp_turn."""
    _enter_segment(x, p, 1)


@numba.njit(cache=True)
def enter_final_hold(t, x, u, z, p):
    """Reset at ramp_end."""
    _enter_segment(x, p, 2)


@numba.njit(cache=True)
def _harmonic_period(xf):
    """The current forcing period [s] from the forcing states: 2 pi / phi_t."""
    return TWO_PI * reciprocal(xf[1])


@numba.njit(cache=True)
def pendulum_dynamics(t, x, u, p, base_acceleration, dx):
    """theta_t, omega_t and the effort rate from the pivot acceleration Y_tt [m/s^2] (Eq. 6.1)."""
    length, gravity, damping = p[0], p[1], p[2]
    lift = gravity + base_acceleration + gravity * u[1]
    dx[THETA] = x[OMEGA]
    inverse_length = reciprocal(length)
    dx[OMEGA] = -damping * x[OMEGA] + inverse_length * (gravity * u[0] - lift * math.sin(x[THETA]))
    dx[EFFORT] = abs(u[0])
    dx[IMPULSE] = u[0]


@numba.njit(cache=True)
def harmonic_pendulum_rhs(t, x, u, p, dx):
    """The pendulum on the shaker: Y_tt = -A (phi_t^2 cos phi + phi_tt sin phi) from the forcing
    states (phi, phi_t, phi_tt), which evolve as phi_t' = phi_tt, phi_tt' = 0 between corners."""
    phase, rate, rate_change = x[FORCING], x[FORCING + 1], x[FORCING + 2]
    lift = rate * rate * math.cos(phase)
    if rate_change != 0.0:  # only on a ramp: steady forcing saves a sine per stage
        lift += rate_change * math.sin(phase)
    acceleration = -p[N_PENDULUM_PARAMS] * lift
    pendulum_dynamics(t, x, u, p, acceleration, dx)
    dx[FORCING] = rate
    dx[FORCING + 1] = rate_change
    dx[FORCING + 2] = 0.0


@numba.njit(cache=True)
def harmonic_pendulum_history(t, t0, x0, p, out):
    """Before t0 the pendulum continues with its initial velocity (spec: the TDF history) and the
    forcing with its initial rate and rate change."""
    s = t - t0
    out[THETA] = x0[THETA] + x0[OMEGA] * s
    out[OMEGA] = x0[OMEGA]
    out[EFFORT] = x0[EFFORT]
    out[IMPULSE] = x0[IMPULSE]
    out[FORCING] = x0[FORCING] + (x0[FORCING + 1] + 0.5 * x0[FORCING + 2] * s) * s
    out[FORCING + 1] = x0[FORCING + 1] + x0[FORCING + 2] * s
    out[FORCING + 2] = x0[FORCING + 2]


# What the pendulum needs from a forcing: its states, the pendulum's rhs and history with it, the
# guards it brings, and the current period [s] from its states (read by time-delayed feedback).
# A sea-wave forcing provides the same attributes with its own module-level kernels.
HarmonicForcing.rhs = harmonic_pendulum_rhs  # type: ignore[attr-defined]
HarmonicForcing.history = harmonic_pendulum_history  # type: ignore[attr-defined]
HarmonicForcing.current_period = _harmonic_period  # type: ignore[attr-defined]
HarmonicForcing.guards = (  # type: ignore[attr-defined]
    Guard("ramp_start", ramp_start, +1, enter_ramp_down),
    Guard("ramp_turn", ramp_turn, +1, enter_ramp_up),
    Guard("ramp_end", ramp_end, +1, enter_final_hold),
)


@dataclass(frozen=True)
class PendulumRigParams(Params):
    """Pendulum and forcing parameters together; the kernels read ``[pendulum | forcing]``."""

    pendulum: PendulumParams
    forcing: Params  # a Forcing: HarmonicForcing here, a sea wave later

    def to_array(self) -> np.ndarray:
        return np.concatenate([self.pendulum.to_array(), self.forcing.to_array()])

    def as_dict(self) -> dict:
        return {"pendulum": self.pendulum.as_dict(), "forcing": self.forcing.as_dict()}


def pendulum_system(pendulum: PendulumParams | None = None, forcing: HarmonicForcing | None = None, *,
                    ramp_guards: bool | None = None) -> System:
    """The rig as a one-mode :class:`~rigdyn.core.system.System` (SI; layout: module docstring).

    Parameters
    ----------
    pendulum : PendulumParams, optional
        Length [m], gravity [m/s^2], damping c/m [1/s] (default: the rig, gamma = 0.03).
    forcing : HarmonicForcing, optional
        The shaker motion (default: A = 1 cm at 2 Hz). Any object with the attributes of
        :class:`HarmonicForcing` (``states``, ``rhs``, ``history``, ``current_period``, ``guards``)
        can take its place.
    ramp_guards : bool, optional
        Include the forcing's guards (the corners of a frequency ramp). Default: only when the
        forcing has a ramp. Without guards the compiled integrators are smaller and faster, so
        steady forcing (basins, orbits) leaves them out; runs that mix steady and ramped forcing
        in one compiled system keep them.

    Returns
    -------
    System
        Inputs: ``motor`` u = torque / (m g l) [1] and ``excitation_disturbance`` d [1] (added to
        Y_tt / g). Systems built for the same forcing type share their compiled code.
    """
    pendulum = pendulum or PendulumParams()
    forcing = forcing or HarmonicForcing()
    kind = type(forcing)
    if ramp_guards is None:
        ramp_guards = getattr(forcing, "has_ramp", True)
    return System(
        name="parametric_pendulum",
        states=(Variable("theta", "rad", "pendulum angle from the hanging position"),
                Variable("omega", "rad/s", "angular velocity"),
                Variable("effort", "s", "integral of |u| (motor torque / m g l) over time"),
                Variable("impulse", "s", "integral of u (motor torque / m g l) over time"))
        + kind.states,
        params=PendulumRigParams(pendulum, forcing),
        modes=(Mode("swing", kind.rhs),),
        guards=kind.guards if ramp_guards else (),
        inputs=(Variable("motor", "1", "motor torque / (m g l)"),
                Variable("excitation_disturbance", "1", "pivot-acceleration disturbance / g")),
        history=kind.history,
    )


def initial_state(theta: float, omega: float, forcing: HarmonicForcing, t0: float = 0.0) -> np.ndarray:
    """The state ``[theta, omega, 0, 0, phi, phi_t, phi_tt]`` at t0 [rad, rad/s, s, s, rad, rad/s, rad/s^2]."""
    pf = forcing.to_array()
    phase, rate, _ = forcing_profile(float(t0), pf)
    return np.array([theta, omega, 0.0, 0.0, phase, rate, _slope_after(float(t0), pf)], dtype=np.float64)


@dataclass(frozen=True)
class Nondimensional:
    """Nondimensional parameters of Eq. 6.3: damping gamma, amplitude p and frequency w [all 1]."""

    gamma: float
    p: float
    w: float


def to_nondimensional(pendulum: PendulumParams, forcing: HarmonicForcing) -> Nondimensional:
    """gamma = (c/m) / w_n, p = A Omega^2 / g, w = Omega / w_n at the forcing's initial frequency."""
    omega = TWO_PI * forcing.frequency
    return Nondimensional(pendulum.gamma, forcing.amplitude * omega**2 / pendulum.gravity,
                          omega / pendulum.natural_frequency)


def harmonic_forcing(p: float, *, w: float | None = None, frequency: float | None = None,
                     pendulum: PendulumParams | None = None, **ramp: float) -> HarmonicForcing:
    """The shaker motion with nondimensional amplitude ``p`` at ``w`` (or ``frequency`` [Hz]).

    A = p g / Omega^2 [m]; ``ramp`` passes phase, hold, ramp_down, low_frequency, ramp_up on."""
    pendulum = pendulum or PendulumParams()
    if (w is None) == (frequency is None):
        raise ConfigError("harmonic_forcing", {"w": w, "frequency": frequency}, "exactly one of w, frequency")
    f = frequency if frequency is not None else w * pendulum.natural_frequency / TWO_PI
    if not (math.isfinite(p) and p >= 0):
        raise ConfigError("p", p, "a finite number >= 0")
    ramp.setdefault("low_frequency", f)
    return HarmonicForcing(amplitude=p * pendulum.gravity / (TWO_PI * f) ** 2, frequency=f, **ramp)


def nondimensional_rhs(tau: float, state, gamma: float, p: float, w: float, u: float = 0.0) -> list[float]:
    """Eq. 6.3 / 6.15 with harmonic forcing, theta'' = u - gamma theta' - (1 - p cos(w tau)) sin theta.

    Plain Python on nondimensional [theta, theta'] (tau = w_n t, theta' = omega / w_n): an independent
    statement of the model for cross-checks with scipy, not used by the compiled engine."""
    theta, velocity = state
    return [velocity, u - gamma * velocity - (1.0 - p * math.cos(w * tau)) * math.sin(theta)]
