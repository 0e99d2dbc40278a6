"""Period-1 rotating orbits of the harmonically excited pendulum, by shooting on the stroboscopic map.

The stroboscopic map P advances (theta, omega) by one forcing period T = 1 / f from forcing phase 0.
A period-1 rotation in the sense d (+1 anticlockwise, theta increasing) is a zero of

    G(theta, omega) = P(theta, omega) - (theta + 2 pi d, omega),

found by Newton's method with the Jacobian DP from central differences. The eigenvalues of DP at the
zero are the Floquet multipliers (their product is exp(-(c/m) T) by Liouville's formula). The map is
computed on the compiled ensemble engine (RK4, ``steps_per_period`` steps per period), all perturbed
states of one Jacobian in one ensemble call.

Along p at fixed w the orbit is followed by the general pseudo-arclength continuation of hybrid
orbits, :func:`rigdyn.analysis.continuation.continue_orbit`, through its fold, where a multiplier
reaches +1 and the stable rotation is born: the rotation threshold (:func:`rotation_fold`).

Everything is SI (rad, rad/s, s, m); p and w are the nondimensional amplitude and frequency of
Eq. 6.3 (p = A Omega^2 / g, w = Omega / w_n).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rigdyn.analysis.continuation import Continuation, continue_orbit
from rigdyn.analysis.poincare import section_crossings
from rigdyn.errors import ConfigError, Status
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.pendulum.control import FOURIER_HARMONICS
from rigdyn.pendulum.model import (FORCING, OMEGA, THETA, HarmonicForcing, PendulumParams, PendulumRigParams,
                                   harmonic_forcing, initial_state, pendulum_system)

__all__ = ["RotatingOrbit", "RotationFold", "find_rotating_orbit", "rotation_fold", "stroboscopic_map"]

TWO_PI = 2.0 * math.pi
STEPS_PER_PERIOD = 1000  # RK4 steps per forcing period: map error ~1e-10 rad at 2 Hz
DIFFERENCE_STEP = 1e-6  # central-difference step in theta [rad] and theta' = omega / w_n [1]


def _steady(forcing: HarmonicForcing) -> HarmonicForcing:
    """The forcing at its initial frequency, phase 0 and no ramp (the orbit's section)."""
    return dataclasses.replace(forcing, phase=0.0, hold=0.0, ramp_down=0.0, ramp_up=0.0,
                               low_frequency=forcing.frequency)


def stroboscopic_map(pendulum: PendulumParams, forcings: list[HarmonicForcing], states: np.ndarray, *,
                     periods: int = 1, steps_per_period: int = STEPS_PER_PERIOD) -> np.ndarray:
    """(theta, omega) after ``periods`` forcing periods from forcing phase 0, for each row.

    Parameters
    ----------
    pendulum : PendulumParams
        The pendulum (SI).
    forcings : list of HarmonicForcing
        One steady forcing per row (all at the same frequency [Hz]).
    states : array (m, 2)
        Initial (theta [rad], omega [rad/s]).
    periods, steps_per_period : int
        How many periods, and RK4 steps per period.

    Returns
    -------
    array (m, 2)
        The images (theta [rad], omega [rad/s]), NaN for a member that failed.
    """
    frequency = forcings[0].frequency
    if any(abs(f.frequency - frequency) > 1e-12 * frequency for f in forcings):
        raise ConfigError("forcings", [f.frequency for f in forcings], "forcings at one frequency")
    system = pendulum_system(pendulum, forcings[0])
    x0 = np.array([initial_state(th, om, f) for (th, om), f in zip(states, forcings)])
    rows = np.array([PendulumRigParams(pendulum, f).to_array() for f in forcings])
    n = periods * steps_per_period
    result = simulate_ensemble(system, x0, (0.0, periods / frequency), 1.0 / (frequency * steps_per_period),
                               params=rows, save_every=n)
    out = result.x_final[:, [THETA, OMEGA]].copy()
    out[result.status != Status.SUCCESS] = np.nan
    return out


def _residual_and_jacobian(pendulum, forcing, v, direction, steps):
    """G at v = (theta, theta'_nd), its Jacobian and the monodromy DP, from one ensemble call.

    theta' is scaled by w_n so both unknowns are O(1)."""
    w_n = pendulum.natural_frequency
    h = DIFFERENCE_STEP
    theta, velocity = v[0], v[1]
    offsets = [(0, 0), (h, 0), (-h, 0), (0, h), (0, -h)]
    states = np.array([(theta + a, (velocity + b) * w_n) for a, b in offsets])
    images = stroboscopic_map(pendulum, [forcing] * len(offsets), states, steps_per_period=steps)
    scaled = np.column_stack([images[:, 0], images[:, 1] / w_n])
    start = np.array([[theta + a + TWO_PI * direction, velocity + b] for a, b in offsets])
    g = scaled - start
    monodromy = np.column_stack([(scaled[1] - scaled[2]) / (2 * h), (scaled[3] - scaled[4]) / (2 * h)])
    return g[0], monodromy - np.eye(2), monodromy


@dataclass(frozen=True)
class RotatingOrbit:
    """A period-1 rotating orbit and its stability (SI).

    Attributes
    ----------
    pendulum, forcing : PendulumParams, HarmonicForcing
        The parameters it belongs to (steady forcing, section at forcing phase 0).
    direction : int
        +1 anticlockwise (theta increasing), -1 clockwise.
    theta0, omega0 : float
        Fixed point of the stroboscopic map at forcing phase 0: theta [rad] in [-pi, pi), omega [rad/s].
    t, theta, omega : arrays
        One period of the orbit from the section [s, rad, rad/s] (theta unwrapped from theta0).
    velocity_at_bottom, velocity_at_top : float
        ``|omega|`` [rad/s] where theta = 0 and theta = pi (mod 2 pi).
    floquet_multipliers : array (2,) complex
        Eigenvalues of the monodromy matrix.
    residual : float
        ``|G|`` at the solution [rad, theta' / w_n].
    iterations : int
        Newton iterations taken.
    fourier : tuple of float
        a_0..a_K, b_1..b_K of theta(phi) - phi for the anticlockwise orbit [rad]
        (K = control.FOURIER_HARMONICS), for the orbit-matched switch-off.
    """

    pendulum: PendulumParams
    forcing: HarmonicForcing
    direction: int
    theta0: float
    omega0: float
    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    velocity_at_bottom: float
    velocity_at_top: float
    floquet_multipliers: np.ndarray
    residual: float
    iterations: int
    fourier: tuple[float, ...]

    @property
    def stable(self) -> bool:
        """All Floquet multipliers inside the unit circle."""
        return bool(np.all(np.abs(self.floquet_multipliers) < 1.0))

    @property
    def period(self) -> float:
        """Forcing period T [s]."""
        return 1.0 / self.forcing.frequency


def _guess(pendulum, forcing, direction, steps):
    """A start for Newton: the best settled section point of rotating starts.

    A first round of 16 starts over 60 periods usually finds a rotation; a second of 64 starts over
    100 periods looks further (small basins, slow transients)."""
    w_n = pendulum.natural_frequency
    rate = TWO_PI * forcing.frequency
    coarse = max(steps // 4, 100)
    for speeds, angles, periods in (((1.0, 1.3), 8, 60), (np.linspace(0.6, 1.6, 8), 8, 100)):
        starts = np.array([(th, direction * rate * v) for v in speeds
                           for th in np.linspace(-math.pi, math.pi, angles, endpoint=False)])
        images = stroboscopic_map(pendulum, [forcing] * len(starts), starts, periods=periods, steps_per_period=coarse)
        after = stroboscopic_map(pendulum, [forcing] * len(starts), images, periods=4, steps_per_period=coarse)
        advance = (after[:, 0] - images[:, 0]) * direction / 4
        settled = np.hypot((after[:, 0] - images[:, 0]) * direction - 4 * TWO_PI, (after[:, 1] - images[:, 1]) / w_n)
        rotating = np.flatnonzero(np.abs(advance - TWO_PI) < 0.05)
        if rotating.size:
            theta, omega = images[rotating[np.argmin(settled[rotating])]]
            return np.array([(theta + math.pi) % TWO_PI - math.pi, omega / w_n])
    return None


def _newton(pendulum, forcing, v, direction, steps, tol, max_iterations):
    for iteration in range(1, max_iterations + 1):
        g, jac, monodromy = _residual_and_jacobian(pendulum, forcing, v, direction, steps)
        if not np.all(np.isfinite(g)):
            return v, np.inf, iteration, None
        step = np.linalg.solve(jac, -g)
        # damped Newton: halve the step until the residual falls
        norm = np.linalg.norm(g)
        for _ in range(20):
            trial = v + step
            g_trial = _residual_and_jacobian(pendulum, forcing, trial, direction, steps)[0]
            if np.linalg.norm(g_trial) < norm or norm < tol:
                break
            step = step / 2
        v = trial
        if np.linalg.norm(g_trial) < tol:
            return v, float(np.linalg.norm(g_trial)), iteration, \
                _residual_and_jacobian(pendulum, forcing, v, direction, steps)[2]
    return v, float(np.linalg.norm(g_trial)), max_iterations, None


def find_rotating_orbit(pendulum: PendulumParams, forcing: HarmonicForcing, *, direction: int = 1,
                        guess: tuple[float, float] | None = None, steps_per_period: int = STEPS_PER_PERIOD,
                        tol: float = 1e-10, max_iterations: int = 30) -> RotatingOrbit:
    """The period-1 rotating orbit at the forcing's initial frequency, by Newton shooting.

    Parameters
    ----------
    pendulum : PendulumParams
        The pendulum (SI).
    forcing : HarmonicForcing
        Amplitude [m] and frequency [Hz]; phase and ramp are ignored (section at phase 0).
    direction : {+1, -1}
        Sense of rotation (+1: theta increasing).
    guess : (float, float), optional
        Start (theta [rad], omega [rad/s]) on the section; default: where the best settled of up to
        80 rotating initial states is after 60-100 periods (this finds a stable orbit whose basin
        they reach; otherwise continue from nearby parameters with ``guess``). Orbits found without
        a guess are kept per process (the search is deterministic).
    steps_per_period : int
        RK4 steps per forcing period of the shooting.
    tol : float
        Newton's tolerance on ``|G|`` [rad, theta' / w_n].
    max_iterations : int
        Newton iterations before giving up.

    Returns
    -------
    RotatingOrbit

    Raises
    ------
    ConfigError
        On a bad direction, or when no rotating orbit is found (``guess`` could help).
    """
    if direction not in (-1, 1):
        raise ConfigError("direction", direction, "+1 (anticlockwise) or -1 (clockwise)")
    forcing = _steady(forcing)
    if guess is None:
        return _searched_orbit(pendulum, forcing, direction, steps_per_period, tol, max_iterations)
    return _shoot(pendulum, forcing, direction, guess, steps_per_period, tol, max_iterations)


@functools.lru_cache(maxsize=256)
def _searched_orbit(pendulum, forcing, direction, steps_per_period, tol, max_iterations):
    return _shoot(pendulum, forcing, direction, None, steps_per_period, tol, max_iterations)


def _shoot(pendulum, forcing, direction, guess, steps_per_period, tol, max_iterations):
    w_n = pendulum.natural_frequency
    if guess is None:
        v = _guess(pendulum, forcing, direction, steps_per_period)
        if v is None:
            raise ConfigError("find_rotating_orbit", forcing, "parameters with a stable rotation, or a guess")
    else:
        v = np.array([guess[0], guess[1] / w_n], dtype=float)
    v, residual, iterations, monodromy = _newton(pendulum, forcing, v, direction, steps_per_period, tol, max_iterations)
    if monodromy is None:
        raise ConfigError("find_rotating_orbit", f"no convergence from {v} (|G| = {residual:.2e})",
                          "a better guess (theta [rad], omega [rad/s]) or other parameters")
    return _describe(pendulum, forcing, direction, v, residual, iterations, monodromy, steps_per_period)


def _describe(pendulum, forcing, direction, v, residual, iterations, monodromy, steps):
    w_n = pendulum.natural_frequency
    theta0 = (v[0] + math.pi) % TWO_PI - math.pi
    system = pendulum_system(pendulum, forcing)
    period = 1.0 / forcing.frequency
    run = simulate_ensemble(system, initial_state(theta0, v[1] * w_n, forcing)[None, :], (0.0, period),
                            period / steps, params=PendulumRigParams(pendulum, forcing).to_array())
    t, theta, omega = run.t, run.x[:, 0, THETA], run.x[:, 0, OMEGA]
    states = np.column_stack([theta, omega])
    _, at_bottom = section_crossings(t, states, lambda x: np.sin(0.5 * x[:, 0]))
    _, at_top = section_crossings(t, states, lambda x: np.cos(0.5 * x[:, 0]))
    phase = TWO_PI * forcing.frequency * t[:-1]
    deviation = direction * theta[:-1] - phase  # the anticlockwise orbit's theta(phi) - phi
    spectrum = np.fft.rfft(deviation) / deviation.size
    a = [spectrum[0].real] + [2 * spectrum[k].real for k in range(1, FOURIER_HARMONICS + 1)]
    b = [-2 * spectrum[k].imag for k in range(1, FOURIER_HARMONICS + 1)]
    return RotatingOrbit(
        pendulum=pendulum, forcing=forcing, direction=direction, theta0=float(theta0), omega0=float(v[1] * w_n),
        t=t, theta=theta, omega=omega,
        velocity_at_bottom=float(np.mean(np.abs(at_bottom[:, 1]))) if len(at_bottom) else math.nan,
        velocity_at_top=float(np.mean(np.abs(at_top[:, 1]))) if len(at_top) else math.nan,
        floquet_multipliers=np.linalg.eigvals(monodromy), residual=residual, iterations=iterations,
        fourier=tuple(float(c) for c in a + b),
    )


@dataclass(frozen=True)
class RotationFold:
    """The fold in p of the period-1 rotation at one w, and the branch of rotations that leads to it.

    Attributes
    ----------
    w : float
        Forcing frequency ratio w = Omega / w_n [1].
    p : float
        Nondimensional forcing amplitude at the fold [1]: the smallest p with a period-1 rotation of
        this branch. NaN when none was located.
    multipliers : array (2,) complex
        Floquet multipliers of (theta, omega) at the fold, largest modulus first; one of them is +1
        there. NaN when no fold was located.
    start : RotatingOrbit or None
        The stable rotation the branch starts from (None: no rotation found at any start amplitude).
    branch : rigdyn.analysis.continuation.Continuation or None
        The branch from the start down to the fold and one point beyond it, as
        :func:`rigdyn.analysis.continuation.continue_orbit` gives it: parameter ``p`` [1], each orbit's
        ``x0`` the full state at forcing phase 0 [rad, rad/s, s, s, rad, rad/s, rad/s^2], its
        ``multipliers`` those of (theta, omega).
    stop_reason : str
        Why the continuation ended.
    """

    w: float
    p: float
    multipliers: np.ndarray
    start: RotatingOrbit | None
    branch: Continuation | None
    stop_reason: str

    @property
    def located(self) -> bool:
        """Whether a fold was located."""
        return bool(np.isfinite(self.p))


FOLD_STEP = 0.03  # initial arclength step of the fold's continuation, in the scaled unknowns (theta, omega, p)


def rotation_fold(pendulum: PendulumParams, w: float, *, p_from: float | Sequence[float] = 0.2, direction: int = 1,
                  p_min: float = 0.0, step: float = FOLD_STEP, max_step: float | None = None,
                  max_points: int = 200, tol: float = 1e-8, rtol: float = 1e-9,
                  atol: float = 1e-10, locate_tol: float = 1e-3) -> RotationFold:
    """The fold in p of the period-1 rotation at the frequency ratio ``w``: where the rotation is born.

    The stable rotation is found by :func:`find_rotating_orbit` at the first amplitude of ``p_from``
    that has one, and followed towards smaller p by the general hybrid-orbit continuation
    :func:`rigdyn.analysis.continuation.continue_orbit` on the pendulum's :class:`rigdyn.System`
    (unknowns theta and omega; theta and the forcing phase advance by 2 pi per forcing period) until
    dp/ds changes sign: the fold, where a Floquet multiplier passes +1. Below it no period-1 rotation
    exists. The continuation stops one point past the fold (``stop_at``), instead of following the
    unstable branch back up to the start.

    Parameters
    ----------
    pendulum : PendulumParams
        The pendulum (SI: m, m/s^2, kg/s, ...).
    w : float
        Forcing frequency ratio w = Omega / w_n [1] (Eq. 6.3).
    p_from : float or sequence of float
        Nondimensional forcing amplitudes p = A Omega^2 / g [1] at which a stable rotation is
        looked for, in this order; the branch starts at the first that has one.
    direction : {+1, -1}
        Sense of rotation (+1: theta increasing); the fold of the mirror rotation is the same.
    p_min : float
        The continuation stops below this p [1] (no fold then).
    step, max_step : float
        Initial and largest arclength step in the scaled unknowns of
        :func:`~rigdyn.analysis.continuation.continue_orbit` (theta and omega divided by their
        largest magnitudes along the orbit, p as it is); ``max_step`` defaults to ``3 * step``.
        Short steps keep the fold's secant search short.
    max_points : int
        Points of the branch at most.
    tol : float
        Newton tolerance of the corrector (relative, on the unknowns).
    rtol, atol : float
        Integration tolerances of the flow and its variational equations. The defaults put the fold
        within 1e-9 of the one at 1e-11 / 1e-12 (w = 1.7 to 2.6, gamma = 0.01), at a lower cost.
    locate_tol : float
        Tolerance of the fold's location in scaled arclength; p is stationary in arclength there,
        so the default moves p by far less than 1e-9.

    Returns
    -------
    RotationFold
        ``p`` and ``multipliers`` NaN, and ``stop_reason`` saying why, when no fold was located
        (no stable rotation at any ``p_from``, or the continuation ended before a fold).
    """
    starts = (p_from,) if np.ndim(p_from) == 0 else tuple(p_from)
    none = np.full(2, np.nan, dtype=complex)
    start = None
    for p0 in starts:
        try:
            start = find_rotating_orbit(pendulum, harmonic_forcing(float(p0), w=w, pendulum=pendulum),
                                        direction=direction)
        except ConfigError:
            continue
        break
    if start is None:
        return RotationFold(float(w), math.nan, none, None, None,
                            f"no stable period-1 rotation found at p = {', '.join(f'{q:g}' for q in starts)}")
    forcing = start.forcing
    rate = TWO_PI * forcing.frequency
    p_start = forcing.amplitude * rate**2 / pendulum.gravity

    def set_p(system, p):
        amplitude = p * pendulum.gravity / rate**2
        return system.with_params(dataclasses.replace(system.params,
                                                      forcing=system.params.forcing.replace(amplitude=amplitude)))

    system = pendulum_system(pendulum, forcing)
    shift = np.zeros(system.n_states)
    shift[[THETA, FORCING]] = TWO_PI * direction, TWO_PI
    branch = continue_orbit(set_p(system, p_start), initial_state(start.theta0, start.omega0, forcing), "p",
                            value=p_start, set_parameter=set_p, unknowns=[THETA, OMEGA], shift=shift,
                            period=1.0 / forcing.frequency, bounds=(p_min, p_start), step=step,
                            max_step=3 * step if max_step is None else max_step, max_points=max_points, direction=-1,
                            tol=tol, rtol=rtol, atol=atol, locate_tol=locate_tol, stop_at=("fold",))
    if not branch.folds:
        return RotationFold(float(w), math.nan, none, start, branch, branch.stop_reason)
    fold = branch.folds[0]
    return RotationFold(float(w), fold.parameter, fold.orbit.multipliers, start, branch, branch.stop_reason)
