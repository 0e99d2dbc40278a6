"""The wave-excited pendulum (thesis Secs 6.8-6.9, Eq. 6.15): sea-wave forcing, initial states, R.

A wave scaled to the rig (:func:`rigdyn.waves.table_6_1_wave`, :func:`rigdyn.waves.scale_to_rig`) is
non-dimensional: y(tau) = sum_k b_k cos(nu_k tau + phi_k), y = Y / l, on tau = w_n t. The pendulum of
:mod:`rigdyn.pendulum.model` is SI, so :class:`WaveForcing` converts at its boundary:

    Y(t) = l y(w_n t),      Y_tt(t) = l w_n^2 y''(tau) = g y''(tau),      y'' = -sum b_k nu_k^2 cos(.)

and plugs into :func:`~rigdyn.pendulum.model.pendulum_system` like the shaker does. This is the
*reference* path: one ``cos`` per component and stage, on the general ensemble engine or the
event-accurate ``solve``. The Monte-Carlo studies run the same equation in the non-dimensional form
(theta'' + gamma theta' + (1 + y'') sin theta = u) in the compiled lane loop of
:mod:`rigdyn.pendulum.predictive`, with phasor forcing; the tests hold the two against each other.

Conversions (module functions): ``tau = w_n t``, ``theta' = omega / w_n``, ``gamma = (c/m) / w_n``.

Rotation number (Eq. 6.16, spec ``waves.md``): R = |theta(tau2) - theta(tau1)| / (nu_peak (tau2 - tau1))
with nu_peak = 2, tau1 = 0: revolutions per wave period, both senses counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar, Literal

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from rigdyn.analysis.rotation import rotation_number as _rotation_number
from rigdyn.analysis.rotation import running_rotation_number as _running_rotation_number
from rigdyn.core.random import member_keys, uniforms
from rigdyn.core.system import Params, System, Variable
from rigdyn.errors import ConfigError
from rigdyn.pendulum.model import FORCING, N_PENDULUM_PARAMS, OMEGA, PendulumParams, THETA, pendulum_dynamics, \
    pendulum_system
from rigdyn.waves import ScaledWave, random_phases

__all__ = [
    "INITIAL_ANGLE_STREAM", "INITIAL_RATE_STREAM", "PEAK_FREQUENCY", "WAVE_GAMMA", "InitialKind", "WaveForcing",
    "initial_states", "member_phases", "nondimensional_step", "rotation_number", "running_rotation_number",
    "wave_forcing_rows", "wave_pendulum_state", "wave_pendulum_system",
]

PEAK_FREQUENCY = 2.0
"""nu_peak [1]: the scaled wave's peak on the tau axis (2 w_n, spec ``waves.md``)."""

WAVE_GAMMA = 0.01
"""Non-dimensional damping of the wave studies (spec: the value of Fig. 6.3)."""

INITIAL_ANGLE_STREAM = 6101
INITIAL_RATE_STREAM = 6102
"""Streams of :mod:`rigdyn.core.random` for theta0 and theta'0 (the wave phases use 6013), so a member's
initial state and its wave are independent draws of its key."""

InitialKind = Literal["random", "rotating", "rest"]


@dataclass(frozen=True)
class WaveForcing(Params):
    """A scaled sea wave driving the pivot: Y(t) = l sum_k b_k cos(nu_k w_n t + phi_k) [m].

    Parameters
    ----------
    amplitude : tuple of float
        b_k [1], amplitudes of y = Y / l.
    frequency : tuple of float
        nu_k [1], frequencies on the tau = w_n t axis.
    phase : tuple of float
        phi_k [rad] of this realisation.
    peak_frequency : float
        nu_peak [1] (2): its period is what :attr:`current_period` reports.

    Notes
    -----
    Parameter array (after the pendulum's three): ``[r, b_1..b_r, nu_1..nu_r, phi_1..phi_r, nu_peak]``.
    States (from index ``FORCING``): the peak component's phase nu_peak w_n t [rad] and its rate
    nu_peak w_n [rad/s], so that controllers reading a forcing period (time-delayed feedback) see
    the wave's peak period; the forcing itself is evaluated from t directly (no drift).
    """

    amplitude: tuple[float, ...] = field(default=(0.0,))
    frequency: tuple[float, ...] = field(default=(PEAK_FREQUENCY,))
    phase: tuple[float, ...] = field(default=(0.0,))
    peak_frequency: float = PEAK_FREQUENCY

    states: ClassVar[tuple[Variable, ...]] = (
        Variable("wave_peak_phase", "rad", "phase nu_peak w_n t of the wave's peak component"),
        Variable("wave_peak_rate", "rad/s", "angular frequency nu_peak w_n of the wave's peak component"),
    )
    has_ramp: ClassVar[bool] = False

    def __post_init__(self) -> None:
        a, w, p = (np.asarray(v, dtype=float) for v in (self.amplitude, self.frequency, self.phase))
        if a.ndim != 1 or a.size == 0 or a.shape != w.shape or a.shape != p.shape:
            raise ConfigError("forcing.amplitude", f"lengths {a.size}, {w.size}, {p.size}",
                              "amplitude, frequency and phase of equal length >= 1")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(w)) and np.all(np.isfinite(p))):
            raise ConfigError("forcing.amplitude", "non-finite values", "finite b_k, nu_k, phi_k")
        if not (math.isfinite(self.peak_frequency) and self.peak_frequency > 0):
            raise ConfigError("forcing.peak_frequency", self.peak_frequency, "a number > 0")
        for name, values in (("amplitude", a), ("frequency", w), ("phase", p)):
            object.__setattr__(self, name, tuple(float(v) for v in values))

    @classmethod
    def from_wave(cls, wave: ScaledWave, phase: ArrayLike) -> "WaveForcing":
        """The forcing of one realisation of a scaled wave, with phases ``phase`` (shape (r,)) [rad]."""
        c = wave.components
        return cls(tuple(c.amplitude), tuple(c.frequency), tuple(np.asarray(phase, dtype=float)))

    @property
    def components(self) -> int:
        return len(self.amplitude)

    def to_array(self) -> np.ndarray:
        return np.concatenate([[float(self.components)], self.amplitude, self.frequency, self.phase,
                               [self.peak_frequency]])


@numba.njit(cache=True)
def wave_pendulum_rhs(t, x, u, p, dx):
    """The pendulum on a wave: Y_tt = g y''(w_n t), y'' = -sum_k b_k nu_k^2 cos(nu_k w_n t + phi_k)."""
    base = N_PENDULUM_PARAMS
    gravity = p[1]
    wn = math.sqrt(gravity / p[0])
    r = int(p[base])
    tau = wn * t
    acceleration = 0.0
    for k in range(r):
        nu = p[base + 1 + r + k]
        acceleration -= p[base + 1 + k] * nu * nu * math.cos(nu * tau + p[base + 1 + 2 * r + k])
    pendulum_dynamics(t, x, u, p, gravity * acceleration, dx)
    dx[FORCING] = x[FORCING + 1]
    dx[FORCING + 1] = 0.0


@numba.njit(cache=True)
def wave_pendulum_history(t, t0, x0, p, out):
    """Before t0 the pendulum continues with its initial velocity, the peak phase with its rate."""
    s = t - t0
    out[:] = x0
    out[THETA] = x0[THETA] + x0[OMEGA] * s
    out[FORCING] = x0[FORCING] + x0[FORCING + 1] * s


@numba.njit(cache=True)
def wave_peak_period(xf):
    """The wave's peak period [s], 2 pi / (nu_peak w_n), from the forcing states."""
    return 2.0 * math.pi / xf[1] if xf[1] != 0.0 else math.inf


WaveForcing.rhs = wave_pendulum_rhs  # type: ignore[attr-defined]
WaveForcing.history = wave_pendulum_history  # type: ignore[attr-defined]
WaveForcing.current_period = wave_peak_period  # type: ignore[attr-defined]
WaveForcing.guards = ()  # type: ignore[attr-defined]


def wave_pendulum_system(forcing: WaveForcing, *, gamma: float = WAVE_GAMMA,
                         pendulum: PendulumParams | None = None) -> System:
    """The rig driven by a sea wave, on the general engines (SI; reference path, see module docstring).

    Parameters
    ----------
    forcing : WaveForcing
        The realisation (per-member phases go in params rows: :func:`wave_forcing_rows`).
    gamma : float
        Non-dimensional damping (c/m) / w_n [1], 0.01 for the wave studies.
    pendulum : PendulumParams, optional
        Length [m] and gravity [m/s^2] (default the rig); its damping is replaced by ``gamma``.

    Returns
    -------
    System
        States ``[theta, omega, effort, impulse, wave_peak_phase, wave_peak_rate]`` (SI); inputs as
        :func:`~rigdyn.pendulum.model.pendulum_system`.
    """
    if not (math.isfinite(gamma) and gamma >= 0):
        raise ConfigError("gamma", gamma, "a finite number >= 0")
    pendulum = (pendulum or PendulumParams()).with_gamma(gamma)
    return pendulum_system(pendulum, forcing, ramp_guards=False)


def wave_forcing_rows(system: System, phases: ArrayLike) -> NDArray[np.float64]:
    """Parameter rows of ``system`` (from :func:`wave_pendulum_system`), one per realisation.

    Parameters
    ----------
    system : System
        Its forcing gives b_k and nu_k.
    phases : array_like, shape (members, r)
        phi_k [rad] of each member.

    Returns
    -------
    ndarray, shape (members, n_params)
        For ``simulate_ensemble(params=...)``.
    """
    base = system.params.to_array()
    r = int(base[N_PENDULUM_PARAMS])
    phi = np.atleast_2d(np.asarray(phases, dtype=float))
    if phi.ndim != 2 or phi.shape[1] != r:
        raise ConfigError("phases", f"shape {phi.shape}", f"(members, {r})")
    rows = np.tile(base, (phi.shape[0], 1))
    start = N_PENDULUM_PARAMS + 1 + 2 * r
    rows[:, start:start + r] = phi
    return rows


def wave_pendulum_state(theta: ArrayLike, velocity: ArrayLike, *, natural_frequency: float,
                        peak_frequency: float = PEAK_FREQUENCY) -> NDArray[np.float64]:
    """SI states of :func:`wave_pendulum_system` from non-dimensional (theta [rad], theta' [1]).

    Returns shape (members, 6): omega = theta' w_n [rad/s], effort and impulse 0 [s], peak phase 0
    [rad], peak rate nu_peak w_n [rad/s]."""
    th, v = np.broadcast_arrays(np.atleast_1d(np.asarray(theta, float)), np.atleast_1d(np.asarray(velocity, float)))
    out = np.zeros((th.size, 6))
    out[:, THETA], out[:, OMEGA] = th, v * natural_frequency
    out[:, FORCING + 1] = peak_frequency * natural_frequency
    return out


def nondimensional_step(step_s: float, duration_s: float, natural_frequency: float) -> tuple[float, int]:
    """The tau step h = w_n dt [1] and the number of steps round(duration / dt).

    Raises
    ------
    ConfigError
        Unless 0 < step_s <= duration_s.
    """
    if not (math.isfinite(step_s) and step_s > 0):
        raise ConfigError("step_s", step_s, "a step > 0 [s]")
    if not (math.isfinite(duration_s) and duration_s >= step_s):
        raise ConfigError("duration_s", duration_s, f"a duration >= step_s = {step_s} [s]")
    return natural_frequency * step_s, int(round(duration_s / step_s))


def initial_states(seed: int, members: ArrayLike, kind: InitialKind = "random", *,
                   angle_range: tuple[float, float] = (-math.pi, math.pi),
                   velocity_range: tuple[float, float] = (-2.0, 2.0)) -> NDArray[np.float64]:
    """Non-dimensional initial states (theta [rad], theta' [1]) of members, by global index.

    Parameters
    ----------
    seed : int
        Master seed (the same as the waves': the streams differ).
    members : array_like of int
        Global member indices.
    kind : {'random', 'rotating', 'rest'}
        theta0 ~ U(angle_range), theta'0 ~ U(velocity_range) from streams
        :data:`INITIAL_ANGLE_STREAM`, :data:`INITIAL_RATE_STREAM` (spec default); (0, 2); (0, 0).
    angle_range, velocity_range : (float, float)
        Bounds of the uniform draws [rad], [1].

    Returns
    -------
    ndarray, shape (members, 2)
    """
    index = np.atleast_1d(np.asarray(members))
    if index.ndim != 1 or index.dtype.kind not in "iu" or np.any(index < 0):
        raise ConfigError("members", members, "a 1-D array of member indices >= 0")
    out = np.zeros((index.size, 2))
    if kind == "random":
        keys = member_keys(seed, index.astype(np.int64))
        out[:, 0] = uniforms(keys, INITIAL_ANGLE_STREAM, 0, *angle_range)
        out[:, 1] = uniforms(keys, INITIAL_RATE_STREAM, 0, *velocity_range)
    elif kind == "rotating":
        out[:, 1] = 2.0
    elif kind != "rest":
        raise ConfigError("initial", kind, "'random', 'rotating' or 'rest'")
    return out


def member_phases(seed: int, members: ArrayLike, components: int) -> NDArray[np.float64]:
    """phi_k [rad] of each member's wave (stream 6013 of its key), shape (members, r)."""
    index = np.atleast_1d(np.asarray(members)).astype(np.int64)
    return random_phases(seed, index, components)


def rotation_number(theta_start: ArrayLike, theta_end: ArrayLike, duration_tau: float, *,
                    peak_frequency: float = PEAK_FREQUENCY) -> NDArray[np.float64] | float:
    """R = |theta(tau2) - theta(tau1)| / (nu_peak (tau2 - tau1)) [1] (Eq. 6.16, both senses count).

    Parameters
    ----------
    theta_start, theta_end : array_like
        Unwrapped angles [rad] at tau1 and tau2.
    duration_tau : float
        tau2 - tau1 [1] (= w_n (t2 - t1)).
    peak_frequency : float
        nu_peak [1].
    """
    theta = np.stack([np.asarray(theta_start, float), np.asarray(theta_end, float)])
    if not (math.isfinite(duration_tau) and duration_tau > 0):
        raise ConfigError("duration_tau", duration_tau, "a number > 0")
    return _rotation_number([0.0, float(duration_tau)], theta, peak_frequency, absolute=True)


def running_rotation_number(tau: ArrayLike, theta: ArrayLike, *,
                            peak_frequency: float = PEAK_FREQUENCY) -> NDArray[np.float64]:
    """R(tau) = |theta(tau) - theta(tau1)| / (nu_peak (tau - tau1)) at every sample (Fig. 6.17) [1].

    ``theta`` has time on axis 0; NaN at the first sample."""
    return _running_rotation_number(tau, theta, peak_frequency, absolute=True)
