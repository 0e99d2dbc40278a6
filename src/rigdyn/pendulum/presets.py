"""Thesis parameter sets of the pendulum rig (chapter 6) and the controllers as the spec reads them.

Values the thesis does not print come from the spec (``docs/readings.md``): damping gamma = 0.03 for
the harmonic studies and 0.01 for the basins and waves, motor limit |u| <= 0.3, 1 ms hold, gains
k = 0.3 (bang-bang, velocity comparison) and k = 0.1 (time-delayed feedback).
"""

from __future__ import annotations

from rigdyn.errors import ConfigError
from rigdyn.pendulum.control import Law, LagRule, RotationControlParams, SpeedRule, SwitchOff
from rigdyn.pendulum.model import RIG_LENGTH, PendulumParams

__all__ = ["CONTROLLERS", "HARMONIC_GAMMA", "MOTOR_LIMIT", "WAVE_GAMMA", "controller", "rig"]

HARMONIC_GAMMA = 0.03  # nondimensional damping of the harmonic studies (spec)
WAVE_GAMMA = 0.01  # of Fig. 6.3 and the wave studies (spec)
MOTOR_LIMIT = 0.3  # |u| <= 0.3: one swing cannot lift the pendulum over the top (spec)

# name -> (law, gain k, switch-off): the spec's readings, and the printed forms kept for comparison
_CONTROLLERS = {
    "none": (Law.NONE, 0.0, SwitchOff.NEVER),
    "bang_bang": (Law.BANG_BANG, 0.3, SwitchOff.REVOLUTIONS),  # Eq. 6.5, off after one revolution
    "bang_bang_orbit": (Law.BANG_BANG, 0.3, SwitchOff.ORBIT),  # off near the period-1 orbit
    "velocity_comparison": (Law.VELOCITY_COMPARISON, 0.3, SwitchOff.NEVER),  # Eq. 6.7, pumping sign
    "velocity_comparison_halves": (Law.VELOCITY_COMPARISON, 0.3, SwitchOff.NEVER),  # the spec's halves rule
    "velocity_comparison_literal": (Law.VELOCITY_COMPARISON_LITERAL, 0.3, SwitchOff.NEVER),  # as printed
    "tdf": (Law.TDF, 0.1, SwitchOff.NEVER),  # symmetric TDF (spec default)
    "tdf_literal": (Law.TDF_LITERAL, 0.1, SwitchOff.NEVER),  # Eq. 6.10 as printed
}
CONTROLLERS = tuple(_CONTROLLERS)
NEEDS_ORBIT = ("bang_bang_orbit", "velocity_comparison", "velocity_comparison_halves", "velocity_comparison_literal")


def rig(gamma: float = HARMONIC_GAMMA, length: float = RIG_LENGTH) -> PendulumParams:
    """The rig pendulum (l = 0.271 m unless ``length`` [m] is given, g = 9.81 m/s^2) with nondimensional
    damping ``gamma`` (c/m = gamma w_n)."""
    return PendulumParams(length=length).with_gamma(gamma)


def controller(name: str, *, orbit=None, gain: float | None = None, limit: float = MOTOR_LIMIT,
               lag: str = "current", fixed_lag: float = 0.5, orbit_tolerance: float = 0.3,
               revolutions: float = 1.0, control_noise: float = 0.0, excitation_noise: float = 0.0,
               speed_rule: str = "latest", natural_frequency: float | None = None) -> RotationControlParams:
    """The controller ``name`` (one of :data:`CONTROLLERS`) with the spec's gain unless ``gain`` is given.

    Parameters
    ----------
    name : str
        ``none``, ``bang_bang``, ``bang_bang_orbit``, ``velocity_comparison``,
        ``velocity_comparison_halves`` (speed rule "halves"), ``velocity_comparison_literal``, ``tdf``
        or ``tdf_literal``.
    orbit : RotatingOrbit, optional
        The desired period-1 orbit: its velocities at theta = 0, pi [rad/s] are the references of
        velocity comparison, its Fourier coefficients the target of the orbit-matched switch-off.
        Required by the laws in ``NEEDS_ORBIT``.
    gain, limit : float
        k [1] and the motor limit [1].
    lag : {"current", "fixed"}
        TDF lag: the current forcing period, or ``fixed_lag`` [s].
    orbit_tolerance, revolutions : float
        Switch-off settings (distance [1]; full revolutions [1]).
    control_noise, excitation_noise : float
        Half-widths of the uniform noise on u and on Y_tt / g [1], refreshed every sample.
    speed_rule : {"latest", "halves"}
        Velocity comparison: the speed at the latest passage through 0 or pi (default: it treats
        both senses of rotation alike, as the rig does), or the spec's halves (theta in [-pi, 0):
        speed at 0; [0, pi): speed at pi), which compares a speed one revolution old for one sense of
        rotation and initiates 33 of 40 trials at 1.6 Hz, p = 0.3, against 40 of 40.
    natural_frequency : float, optional
        w_n [rad/s] (default: the orbit's pendulum, else the rig's).
    """
    if name not in _CONTROLLERS:
        raise ConfigError("controller", name, "one of " + ", ".join(CONTROLLERS))
    if lag not in ("current", "fixed"):
        raise ConfigError("lag", lag, "'current' or 'fixed'")
    if speed_rule not in ("halves", "latest"):
        raise ConfigError("speed_rule", speed_rule, "'halves' or 'latest'")
    if name in NEEDS_ORBIT and orbit is None:
        raise ConfigError(f"{name}.orbit", None, "the desired RotatingOrbit (find_rotating_orbit)")
    law, k, off = _CONTROLLERS[name]
    if name == "velocity_comparison_halves":
        speed_rule = "halves"
    extra = {}
    if orbit is not None:
        extra = {"v_ref_bottom": orbit.velocity_at_bottom, "v_ref_top": orbit.velocity_at_top,
                 "orbit": orbit.fourier}
        natural_frequency = natural_frequency or orbit.pendulum.natural_frequency
    return RotationControlParams(
        law=float(law), gain=k if gain is None else gain, limit=limit,
        natural_frequency=natural_frequency or PendulumParams().natural_frequency,
        switch_off=float(off), revolutions=revolutions, orbit_tolerance=orbit_tolerance,
        lag_rule=float(LagRule.CURRENT_PERIOD if lag == "current" else LagRule.FIXED), fixed_lag=fixed_lag,
        control_noise=control_noise, excitation_noise=excitation_noise,
        speed_rule=float(SpeedRule.HALVES if speed_rule == "halves" else SpeedRule.LATEST), **extra)
