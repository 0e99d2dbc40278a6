"""Rotation controllers of the harmonically excited pendulum (thesis sections 6.5-6.6, spec).

Every law is multi-switching (it acts along the swing, sgn(theta')), saturated at the motor limit
|u| <= ``limit`` and held for ``sample_period`` (1 ms zero-order hold, as on the rig). u is the motor
torque divided by m g l [1]; velocities are SI [rad/s] and the gains the thesis' nondimensional k.

===========================  ==========================================================================
law                          command before the limit
===========================  ==========================================================================
``none``                     0 (the uncontrolled pendulum, with the same hold and noise)
``bang_bang``                k sgn(theta') (Eq. 6.5)
``velocity_comparison``      k sgn(theta') (v_ref - |v_last|) / w_n, with v_last the last |theta'| at
                             theta = 0 while theta in [-pi, 0), at theta = pi while in [0, pi)
                             (Eqs. 6.6-6.7 as the spec reads them: the printed sign brakes), or
                             (``speed_rule`` LATEST) at the latest passage through 0 or pi
``velocity_comparison_literal``  k sgn(theta') (|v_last| - v_ref) / w_n (Eq. 6.7 as printed)
``tdf``                      k sgn(theta') (2 pi - |theta(t) - theta(t - T)|) (symmetric, default)
``tdf_literal``              k sgn(theta') (theta(t - T) - theta(t) + 2 pi) (Eq. 6.10 as printed)
===========================  ==========================================================================

T is the current forcing period 2 pi / phi_t read from the forcing states (``lag="current"``) or a
fixed lag. A switch-off rule turns the law off for good: ``"revolutions"`` after the first full
revolution(s) counted from theta = 0 (bang-bang "immediate"), ``"orbit"`` when the state comes within
``orbit_tolerance`` of the period-1 rotating orbit at the current forcing phase (distance in
(theta [rad], theta' / w_n) at the same phase, to the orbit in the sense of the motion).

All laws are one compiled controller that dispatches on a parameter, so that every law, gain and
forcing runs on the same compiled closed loop (one compilation, and one ensemble can mix laws).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field

import numba
import numpy as np

from rigdyn.core.closed_loop import Actuator, ClosedLoopParams, Controller, Sensor, closed_loop
from rigdyn.core.random import uniform
from rigdyn.core.system import Delay, Guard, Params, System, Variable
from rigdyn.errors import ConfigError
from rigdyn.pendulum.model import (FORCING, OMEGA, THETA, HarmonicForcing, PendulumParams,
                                   PendulumRigParams, natural_frequency, pendulum_system, reciprocal)

__all__ = [
    "FOURIER_HARMONICS",
    "Law",
    "LagRule",
    "RotationControlParams",
    "SpeedRule",
    "SwitchOff",
    "controlled_pendulum",
    "loop_params",
    "rotation_controller",
]

TWO_PI = 2.0 * math.pi
FOURIER_HARMONICS = 8  # harmonics of theta*(phi) - phi kept for the orbit-matched switch-off
SAMPLE_PERIOD = 1e-3  # zero-order hold of the rig's controller [s] (spec)
CONTROL_NOISE_STREAM, EXCITATION_NOISE_STREAM = 7001, 7002  # core.random streams of the two noises


class Law(enum.IntEnum):
    """The control law (a parameter of the one compiled controller)."""

    NONE = 0
    BANG_BANG = 1
    VELOCITY_COMPARISON = 2
    TDF = 3
    TDF_LITERAL = 4
    VELOCITY_COMPARISON_LITERAL = 5


class SwitchOff(enum.IntEnum):
    """When the law is switched off for good."""

    NEVER = 0
    REVOLUTIONS = 1
    ORBIT = 2


class LagRule(enum.IntEnum):
    """The lag of time-delayed feedback."""

    CURRENT_PERIOD = 0
    FIXED = 1


class SpeedRule(enum.IntEnum):
    """Which latched speed velocity comparison compares with its reference."""

    HALVES = 0  # theta in [-pi, 0): the speed at theta = 0; in [0, pi): at theta = pi (spec)
    LATEST = 1  # the speed at the latest passage through theta = 0 or pi (mirror-symmetric)


# the codes as plain ints for the kernels
_BANG_BANG, _VC, _TDF, _TDF_LITERAL, _VC_LITERAL = (int(Law.BANG_BANG), int(Law.VELOCITY_COMPARISON), int(Law.TDF),
                                                    int(Law.TDF_LITERAL), int(Law.VELOCITY_COMPARISON_LITERAL))
# indices into the controller's parameter array
LAW, GAIN, LIMIT, W_N, SWITCH_OFF, REVOLUTIONS, TOLERANCE, V_BOTTOM, V_TOP, LAG_RULE, FIXED_LAG, \
    CONTROL_NOISE, EXCITATION_NOISE, SPEED_RULE, ORBIT = range(15)
# indices into the controller's discrete states
LAST_BOTTOM, LAST_TOP, OFF, NOISE_U, NOISE_D, LATEST_AT_TOP = range(6)


@dataclass(frozen=True)
class RotationControlParams(Params):
    """Parameters of the rotation controller (module docstring); defaults: uncontrolled.

    ``orbit`` holds the Fourier coefficients (a_0..a_K, b_1..b_K, K = FOURIER_HARMONICS) of
    theta*(phi) - phi [rad] of the anticlockwise period-1 orbit (see ``RotatingOrbit.fourier``)."""

    law: float = float(Law.NONE)  # Law code [1]
    gain: float = 0.0  # k [1] (velocity comparison: per unit theta' / w_n)
    limit: float = 0.3  # motor limit |u| <= limit [1] (spec)
    natural_frequency: float = natural_frequency()  # w_n [rad/s], scales velocities to theta'
    switch_off: float = float(SwitchOff.NEVER)  # SwitchOff code [1]
    revolutions: float = 1.0  # full revolutions from theta = 0 before the "revolutions" switch-off [1]
    orbit_tolerance: float = 0.3  # distance to the orbit for the "orbit" switch-off [1]
    v_ref_bottom: float = 0.0  # |theta'| of the desired orbit at theta = 0 [rad/s]
    v_ref_top: float = 0.0  # |theta'| of the desired orbit at theta = pi [rad/s]
    lag_rule: float = float(LagRule.CURRENT_PERIOD)  # LagRule code [1]
    fixed_lag: float = 0.5  # lag with LagRule.FIXED [s]
    control_noise: float = 0.0  # half-width of uniform noise added to u at each sample [1]
    excitation_noise: float = 0.0  # half-width of uniform noise added to Y_tt / g at each sample [1]
    speed_rule: float = float(SpeedRule.HALVES)  # SpeedRule code of velocity comparison [1]
    orbit: tuple[float, ...] = field(default=(0.0,) * (2 * FOURIER_HARMONICS + 1))

    def __post_init__(self) -> None:
        codes = {"law": Law, "switch_off": SwitchOff, "lag_rule": LagRule, "speed_rule": SpeedRule}
        for name, kind in codes.items():
            value = getattr(self, name)
            if value not in [float(m) for m in kind]:
                raise ConfigError(f"controller.{name}", value, "one of " + ", ".join(f"{m.value} ({m.name})" for m in kind))
        for name in ("gain", "limit", "natural_frequency", "revolutions", "orbit_tolerance", "v_ref_bottom",
                     "v_ref_top", "fixed_lag", "control_noise", "excitation_noise"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"controller.{name}", value, "a finite number >= 0")
        if len(self.orbit) != 2 * FOURIER_HARMONICS + 1:
            raise ConfigError("controller.orbit", len(self.orbit), f"{2 * FOURIER_HARMONICS + 1} coefficients")

    def to_array(self) -> np.ndarray:
        scalars = [float(getattr(self, f.name)) for f in dataclasses.fields(self) if f.name != "orbit"]
        return np.array(scalars + list(self.orbit), dtype=np.float64)


@numba.njit(cache=True)
def _sign(v):
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@numba.njit(cache=True)
def _wrap(angle):
    """Angle in [-pi, pi) [rad]."""
    return (angle + math.pi) % TWO_PI - math.pi


@numba.njit(cache=True)
def orbit_distance(y, pc):
    """Distance of the state to the period-1 orbit at the same forcing phase [1] (see module doc)."""
    phase = y[FORCING] % TWO_PI
    rate = y[FORCING + 1]
    c1, s1 = math.cos(phase), math.sin(phase)
    ck, sk = 1.0, 0.0
    deviation = pc[ORBIT]
    slope = 1.0
    for k in range(1, FOURIER_HARMONICS + 1):
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1  # cos(k phi), sin(k phi) by rotation
        a, b = pc[ORBIT + k], pc[ORBIT + FOURIER_HARMONICS + k]
        deviation += a * ck + b * sk
        slope += k * (b * ck - a * sk)
    direction = 1.0 if y[OMEGA] >= 0.0 else -1.0  # the clockwise orbit is the mirror image
    d_theta = _wrap(y[THETA] - direction * (phase + deviation))
    d_velocity = (y[OMEGA] - direction * rate * slope) * reciprocal(pc[W_N])
    return math.sqrt(d_theta * d_theta + d_velocity * d_velocity)


@numba.njit(cache=True)
def rotation_command(t, y, yd, xc, zc, pc, out):
    """The held command: out[0] = u (motor), out[1] = excitation disturbance (module docstring)."""
    law = int(pc[LAW])
    s = _sign(y[OMEGA])
    u = 0.0
    if zc[OFF] == 0.0:
        k = pc[GAIN]
        if law == _BANG_BANG:
            u = k * s
        elif law == _VC or law == _VC_LITERAL:
            if pc[SPEED_RULE] == 0.0:
                bottom = _wrap(y[THETA]) < 0.0
            else:
                bottom = zc[LATEST_AT_TOP] == 0.0
            last = zc[LAST_BOTTOM] if bottom else zc[LAST_TOP]
            reference = pc[V_BOTTOM] if bottom else pc[V_TOP]
            error = (reference - last) if law == _VC else (last - reference)
            u = k * s * error * reciprocal(pc[W_N])
        elif law == _TDF:
            u = k * s * (TWO_PI - abs(y[THETA] - yd[0]))
        elif law == _TDF_LITERAL:
            u = k * s * (yd[0] - y[THETA] + TWO_PI)
    u += zc[NOISE_U]
    limit = pc[LIMIT]
    out[0] = min(max(u, -limit), limit)
    out[1] = zc[NOISE_D]


@numba.njit(cache=True)
def rotation_lags(t, y, xc, zc, pc, out):
    """Lag of theta(t - T) [s]: the current forcing period 2 pi / phi_t, or the fixed lag."""
    out[0] = TWO_PI * reciprocal(y[FORCING + 1]) if pc[LAG_RULE] == 0.0 else pc[FIXED_LAG]


@numba.njit(cache=True)
def rotation_noise(k, t, key, zc, pc):
    """Refresh the control and excitation noise at sample k (uniform, seeded per member)."""
    u_noise, d_noise = pc[CONTROL_NOISE], pc[EXCITATION_NOISE]
    zc[NOISE_U] = u_noise * (2.0 * uniform(key, CONTROL_NOISE_STREAM, k) - 1.0) if u_noise > 0.0 else 0.0
    zc[NOISE_D] = d_noise * (2.0 * uniform(key, EXCITATION_NOISE_STREAM, k) - 1.0) if d_noise > 0.0 else 0.0


@numba.njit(cache=True)
def bottom_passage(t, y, xc, zc, pc):
    """Guard: zero where theta = 2 pi n (the bottom)."""
    return math.sin(0.5 * y[THETA])


@numba.njit(cache=True)
def top_passage(t, y, xc, zc, pc):
    """Guard: zero where theta = pi + 2 pi n (the top)."""
    return math.cos(0.5 * y[THETA])


@numba.njit(cache=True)
def near_orbit(t, y, xc, zc, pc):
    """Guard: falls through zero when the state comes within the tolerance of the orbit."""
    if pc[SWITCH_OFF] != 2.0 or zc[OFF] != 0.0:
        return 1.0
    return orbit_distance(y, pc) - pc[TOLERANCE]


@numba.njit(cache=True)
def latch_bottom(t, y, xc, zc, pc):
    """At the bottom: keep |theta'|; after the set number of full revolutions, the optional switch-off."""
    zc[LAST_BOTTOM] = abs(y[OMEGA])
    zc[LATEST_AT_TOP] = 0.0
    if pc[SWITCH_OFF] == 1.0 and abs(round(y[THETA] * (1.0 / TWO_PI))) >= pc[REVOLUTIONS]:
        zc[OFF] = 1.0


@numba.njit(cache=True)
def latch_top(t, y, xc, zc, pc):
    """At the top: keep |theta'|."""
    zc[LAST_TOP] = abs(y[OMEGA])
    zc[LATEST_AT_TOP] = 1.0


@numba.njit(cache=True)
def switch_off(t, y, xc, zc, pc):
    zc[OFF] = 1.0


def rotation_controller(params: RotationControlParams | None = None, *, max_lag: float = 1.0,
                        sample_period: float = SAMPLE_PERIOD) -> Controller:
    """The rotation controller as a :class:`~rigdyn.core.closed_loop.Controller`.

    Parameters
    ----------
    params : RotationControlParams, optional
        Law, gains and switch-off (default: uncontrolled).
    max_lag : float
        Longest forcing period [s] the run reaches (history kept for the delayed angle).
    sample_period : float
        Zero-order hold [s] (1 ms on the rig).
    """
    return Controller(
        name="rotation_control",
        params=params or RotationControlParams(),
        command=rotation_command,
        discrete=(Variable("last_speed_bottom", "rad/s", "|theta'| at the last passage through theta = 0"),
                  Variable("last_speed_top", "rad/s", "|theta'| at the last passage through theta = pi"),
                  Variable("switched_off", "1", "1 once the law is switched off"),
                  Variable("control_noise", "1", "noise added to u"),
                  Variable("excitation_noise", "1", "noise added to Y_tt / g"),
                  Variable("latest_passage_at_top", "1", "1 when the latest passage was through theta = pi")),
        guards=(Guard("bottom", bottom_passage, 0, latch_bottom),
                Guard("top", top_passage, 0, latch_top),
                Guard("near_orbit", near_orbit, -1, switch_off)),
        delays=(Delay(THETA, None, "theta_one_period_ago"),),
        lags=rotation_lags,
        max_lag=max_lag,
        sample_period=sample_period,
        draw=rotation_noise,
    )


def controlled_pendulum(pendulum: PendulumParams | None = None, forcing: HarmonicForcing | None = None,
                        controller: RotationControlParams | None = None, *, hold: float = SAMPLE_PERIOD) -> System:
    """The rig under the rotation controller: plant + controller as one System (SI).

    The ramp guards are always present, so every forcing, law and gain shares one compiled loop;
    ``max_lag`` follows the forcing's longest period. ``hold`` [s] is the controller's zero-order hold
    (1 ms on the rig; part of the loop's structure: another value compiles another loop).
    """
    forcing = forcing or HarmonicForcing()
    plant = pendulum_system(pendulum, forcing, ramp_guards=True)
    max_lag = 1.05 / forcing.lowest_frequency + 2 * hold
    return closed_loop(plant, rotation_controller(controller, max_lag=max_lag, sample_period=hold))


def loop_params(pendulum: PendulumParams, forcing: HarmonicForcing, controller: RotationControlParams) -> np.ndarray:
    """One parameter row of the controlled pendulum (:func:`controlled_pendulum`): pendulum, forcing,
    controller, and the loop's actuator and sensor, which this rig leaves ideal (the motor limit and
    the noise are the controller's, so they can differ between the plant's two inputs)."""
    return ClosedLoopParams(PendulumRigParams(pendulum, forcing), controller, Actuator(), Sensor()).to_array()
