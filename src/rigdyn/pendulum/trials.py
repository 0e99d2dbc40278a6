"""Initiation and maintenance trials of the rotation controllers on the compiled ensemble engine.

A trial is one member of an ensemble of the controlled pendulum (:func:`control.controlled_pendulum`):
every member has its own forcing, controller and start, and all of them run in one parallel call.
Random starts are drawn from the master seed with :mod:`rigdyn.core.random` (member j, stream
``THETA_STREAM`` for theta0 and ``PHASE_STREAM`` for the forcing phase), so they depend on the seed
and the member index alone, as the noise inside the run does.

Outcomes, from the saved states (SI):

* initiated: over the last ``window`` seconds theta' keeps one sign and theta advances one revolution
  per forcing period within ``tolerance`` (a period-1 rotation);
* kept: theta' never changes sign (a rotating pendulum that loses the rotation swings back);
* mean ``|u|`` = (integral of ``|u|``) / duration [1].
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from rigdyn.analysis.rotation import rotation_number
from rigdyn.core.random import member_keys, uniforms
from rigdyn.errors import ConfigError
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.solution import EnsembleResult
from rigdyn.pendulum.control import SAMPLE_PERIOD, RotationControlParams, controlled_pendulum, loop_params
from rigdyn.pendulum.model import EFFORT, IMPULSE, OMEGA, THETA, HarmonicForcing, PendulumParams, initial_state

__all__ = ["PHASE_STREAM", "THETA_STREAM", "initiated", "initiation_study", "kept_rotation", "mean_abs_u",
           "motor_command", "replace_phase", "rest_starts", "run_trials"]

THETA_STREAM, PHASE_STREAM = 11, 12
STEP = 1e-3  # RK4 step [s], equal to the controller's hold


def rest_starts(members: int, seed: int, *, theta_half_width: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Starts near rest: theta0 ~ U(-w, w) [rad] with theta'0 = 0, forcing phase ~ U(0, 2 pi) [rad]."""
    keys = member_keys(seed, members)
    theta = uniforms(keys, THETA_STREAM, 0, -theta_half_width, theta_half_width)
    phase = uniforms(keys, PHASE_STREAM, 0, 0.0, 2 * math.pi)
    return theta, phase


def run_trials(pendulum: PendulumParams, forcings: Sequence[HarmonicForcing],
               controllers: Sequence[RotationControlParams], starts: np.ndarray, duration: float, *,
               seed: int, save_interval: float = 0.01, workers: int | None = None,
               hold: float = SAMPLE_PERIOD) -> EnsembleResult:
    """Run one trial per member: forcing, controller and start (theta [rad], omega [rad/s]) per row.

    Parameters
    ----------
    pendulum : PendulumParams
        The pendulum (SI), shared by all members.
    forcings, controllers : sequences
        One per member (the forcing's phase is the member's forcing phase at t = 0).
    starts : array (members, 2)
        Initial theta [rad] and omega [rad/s].
    duration : float
        Length of every trial [s].
    seed : int
        Master seed of the members' noise.
    save_interval : float
        Time between saved states [s], a multiple of the 1 ms step.
    workers : int, optional
        Threads.
    hold : float
        The controller's zero-order hold [s], a multiple of the 1 ms step (1 ms on the rig).
    """
    n = len(forcings)
    if len(controllers) != n or len(starts) != n or n == 0:
        raise ConfigError("trials", (n, len(controllers), len(starts)), "as many controllers and starts as forcings (>= 1)")
    save_every = int(round(save_interval / STEP))
    if save_every < 1 or abs(save_every * STEP - save_interval) > 1e-9:
        raise ConfigError("save_interval", save_interval, f"a multiple of {STEP} s")
    every = int(round(hold / STEP))
    if every < 1 or abs(every * STEP - hold) > 1e-9:
        raise ConfigError("hold", hold, f"a multiple of the {STEP} s step [s]")
    slowest = min(forcings, key=lambda f: f.lowest_frequency)
    system = controlled_pendulum(pendulum, slowest, hold=hold)
    rows = np.array([loop_params(pendulum, f, c) for f, c in zip(forcings, controllers)])
    x0 = np.array([initial_state(th, om, f) for (th, om), f in zip(starts, forcings)])
    return simulate_ensemble(system, x0, (0.0, duration), STEP, params=rows, seed=seed, save_every=save_every,
                             workers=workers)


def initiated(result: EnsembleResult, frequencies: Sequence[float], *, window: float = 5.0,
              tolerance: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """(success, direction) per member: a period-1 rotation over the last ``window`` seconds.

    ``frequencies`` are the members' forcing frequencies at the end [Hz]; direction is +1
    (anticlockwise), -1 or 0 (no rotation)."""
    t = result.t
    tail = t >= t[-1] - window - 1e-9
    theta, omega = result.x[tail, :, THETA], result.x[tail, :, OMEGA]
    sign = np.sign(omega[-1])
    one_sense = np.all(np.sign(omega) == sign, axis=0) & (sign != 0)
    rate = 2 * math.pi * np.asarray(frequencies, dtype=float)
    r = np.array([rotation_number(t[tail], theta[:, j], rate[j]) for j in range(theta.shape[1])])
    success = one_sense & (np.abs(np.abs(r) - 1.0) <= tolerance) & np.all(np.isfinite(theta), axis=0)
    return success, np.where(success, sign, 0).astype(int)


def kept_rotation(result: EnsembleResult, direction: int | np.ndarray = 1, *, after: float = 0.0) -> np.ndarray:
    """Whether theta' kept the sign ``direction`` at every saved time from ``after`` [s] on."""
    keep = result.t >= after - 1e-12
    omega = result.x[keep, :, OMEGA]
    return np.all(omega * np.asarray(direction) > 0, axis=0)


def mean_abs_u(result: EnsembleResult) -> np.ndarray:
    """Time average of ``|u|`` over each trial [1]."""
    return result.x_final[:, EFFORT] / (result.t_final - result.t[0])


def motor_command(result: EnsembleResult) -> np.ndarray:
    """u [1] averaged over each save interval (from the impulse integral), shape (n_save - 1, members)."""
    return np.diff(result.x[:, :, IMPULSE], axis=0) / np.diff(result.t)[:, None]


def replace_phase(forcing: HarmonicForcing, phase: float) -> HarmonicForcing:
    """The forcing with another initial phase [rad]."""
    return dataclasses.replace(forcing, phase=float(phase))


def _attrs(units: str, long_name: str) -> dict:
    return {"units": units, "long_name": long_name}


def initiation_study(pendulum: PendulumParams, controllers: Sequence[str], frequencies: Sequence[float],
                     p_values: Sequence[float], *, trials: int, duration: float, window: float, seed: int,
                     save_interval: float = 0.05, examples: bool = False, options: dict | None = None,
                     workers: int | None = None, hold: float = SAMPLE_PERIOD):
    """Initiation from near rest for every controller x frequency [Hz] x p, as one ensemble.

    Trial i starts from the same theta0 ~ U(-0.05, 0.05) rad (theta'0 = 0) and forcing phase
    ~ U(0, 2 pi) for every controller and case (common random numbers: differences between
    controllers are not sampling noise in the starts). References of velocity comparison and the
    orbit-matched switch-off come from the period-1 orbit computed at each (f, p).

    Returns
    -------
    xarray.Dataset
        Per trial ``success``, ``direction``, ``mean_abs_u``; per cell the success rate with its 95 %
        Wilson interval and mean ``|u|`` with its t interval; the orbit velocities; with ``examples``
        theta [rad] and u [1] of trial 0 (at ``save_interval``).
    """
    import xarray as xr

    from rigdyn.analysis.statistics import mean_interval, proportion_interval
    from rigdyn.pendulum import presets
    from rigdyn.pendulum.model import harmonic_forcing
    from rigdyn.pendulum.orbits import find_rotating_orbit

    options = options or {}
    theta0, phase0 = rest_starts(trials, seed)
    orbits = {}
    for f in frequencies:
        for p in p_values:
            try:
                orbits[f, p] = find_rotating_orbit(pendulum, harmonic_forcing(p, frequency=f, pendulum=pendulum))
            except ConfigError:
                orbits[f, p] = None
    forcings, laws, starts, runnable = [], [], [], []
    for name in controllers:
        for f in frequencies:
            for p in p_values:
                orbit = orbits[f, p]
                ok = orbit is not None or name not in presets.NEEDS_ORBIT
                law = presets.controller(name if ok else "none", orbit=orbit if ok else None,
                                         natural_frequency=pendulum.natural_frequency, **options.get(name, {}))
                for i in range(trials):
                    forcings.append(harmonic_forcing(p, frequency=f, pendulum=pendulum, phase=float(phase0[i])))
                    laws.append(law)
                    starts.append((theta0[i], 0.0))
                    runnable.append(ok)
    result = run_trials(pendulum, forcings, laws, np.array(starts), duration, seed=seed,
                        save_interval=save_interval, workers=workers, hold=hold)
    success, direction = initiated(result, [fo.frequency for fo in forcings], window=window)
    effort = mean_abs_u(result)
    runnable = np.array(runnable)
    shape = (len(controllers), len(frequencies), len(p_values), trials)
    success_f = np.where(runnable, success, np.nan).astype(float).reshape(shape)
    rate, low, high = (np.full(shape[:3], np.nan) for _ in range(3))
    u_mean, u_low, u_high = (np.full(shape[:3], np.nan) for _ in range(3))
    eff = effort.reshape(shape)
    for idx in np.ndindex(*shape[:3]):
        if np.isnan(success_f[idx]).any():
            continue
        est = proportion_interval(int(success_f[idx].sum()), trials)
        rate[idx], low[idx], high[idx] = est.proportion, est.low, est.high
        if trials >= 2:
            m = mean_interval(eff[idx])
            u_mean[idx], u_low[idx], u_high[idx] = m.mean, m.low, m.high
    dims = ("controller", "frequency", "p")
    cell = {
        "success_rate": (dims, rate, _attrs("1", "share of trials in period-1 rotation at the end")),
        "success_low": (dims, low, _attrs("1", "95 % Wilson interval of the success rate, low end")),
        "success_high": (dims, high, _attrs("1", "95 % Wilson interval of the success rate, high end")),
        "mean_abs_u_mean": (dims, u_mean, _attrs("1", "mean over trials of the time average of |u|")),
        "mean_abs_u_low": (dims, u_low, _attrs("1", "95 % t interval of mean |u|, low end")),
        "mean_abs_u_high": (dims, u_high, _attrs("1", "95 % t interval of mean |u|, high end")),
    }
    velocity = np.array([[np.nan if orbits[f, p] is None else orbits[f, p].velocity_at_bottom for p in p_values]
                         for f in frequencies])
    velocity_top = np.array([[np.nan if orbits[f, p] is None else orbits[f, p].velocity_at_top for p in p_values]
                             for f in frequencies])
    data = cell | {
        "success": (dims + ("trial",), success_f, _attrs("1", "1: period-1 rotation over the last window")),
        "direction": (dims + ("trial",), direction.reshape(shape),
                      _attrs("1", "sense of the rotation reached: +1 anticlockwise, -1 clockwise, 0 none")),
        "mean_abs_u": (dims + ("trial",), eff, _attrs("1", "time average of |u| over the trial")),
        "gamma": ((), pendulum.gamma, _attrs("1", "nondimensional damping (c/m) / w_n")),
        "natural_frequency": ((), pendulum.natural_frequency, _attrs("rad/s", "w_n = sqrt(g / l)")),
        "theta0": (("trial",), theta0, _attrs("rad", "initial angle")),
        "phase0": (("trial",), phase0, _attrs("rad", "initial forcing phase")),
        "orbit_velocity_bottom": (("frequency", "p"), velocity,
                                  _attrs("rad/s", "|theta'| of the period-1 orbit at theta = 0")),
        "orbit_velocity_top": (("frequency", "p"), velocity_top,
                               _attrs("rad/s", "|theta'| of the period-1 orbit at theta = pi")),
    }
    coords = {
        "controller": ("controller", list(controllers), _attrs("1", "controller")),
        "frequency": ("frequency", list(frequencies), _attrs("Hz", "forcing frequency")),
        "p": ("p", list(p_values), _attrs("1", "nondimensional forcing amplitude A Omega^2 / g")),
        "trial": ("trial", np.arange(trials), _attrs("1", "trial index")),
    }
    if examples:
        first = np.arange(0, len(forcings), trials)
        theta = result.x[:, first, THETA].T.reshape(shape[:3] + (-1,))
        u = motor_command(result)[:, first].T.reshape(shape[:3] + (-1,))
        data["example_theta"] = (dims + ("time",), theta, _attrs("rad", "angle in trial 0"))
        data["example_u"] = (dims + ("time_u",), u, _attrs("1", "u = motor torque / (m g l) in trial 0, "
                                                           "averaged over each save interval"))
        coords["time"] = ("time", result.t, _attrs("s", "time"))
        coords["time_u"] = ("time_u", 0.5 * (result.t[1:] + result.t[:-1]), _attrs("s", "middle of a save interval"))
    return xr.Dataset(data, coords=coords)
