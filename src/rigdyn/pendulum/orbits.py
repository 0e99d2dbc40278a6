"""Period-1 rotating orbits of the harmonically excited pendulum, by shooting on the stroboscopic map.

The stroboscopic map P advances (theta, omega) by one forcing period T = 1 / f from forcing phase 0.
A period-1 rotation in the sense d (+1 anticlockwise, theta increasing) is a zero of

    G(theta, omega) = P(theta, omega) - (theta + 2 pi d, omega),

found by Newton's method with the Jacobian DP from central differences. The eigenvalues of DP at the
zero are the Floquet multipliers (their product is exp(-(c/m) T) by Liouville's formula). Along p at
fixed w the orbit is followed by pseudo-arclength continuation (Keller 1977; Kuznetsov, *Elements of
Applied Bifurcation Theory*, 2004, sec. 10.2) through its fold, where a multiplier reaches +1 and the
stable rotation is born: the rotation threshold.

The map is computed on the compiled ensemble engine (RK4, ``steps_per_period`` steps per period),
all perturbed states of one Jacobian in one ensemble call. Everything is SI (rad, rad/s, s, m); p and w
are the nondimensional amplitude and frequency of Eq. 6.3.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from rigdyn.analysis.poincare import section_crossings
from rigdyn.errors import ConfigError, Status
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.pendulum.control import FOURIER_HARMONICS
from rigdyn.pendulum.model import (OMEGA, THETA, HarmonicForcing, PendulumParams, PendulumRigParams,
                                   harmonic_forcing, initial_state, pendulum_system)

__all__ = ["Continuation", "RotatingOrbit", "continue_in_p", "find_rotating_orbit", "stroboscopic_map"]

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


def _residual_and_jacobian(pendulum, forcing, v, direction, steps, dp=None):
    """G at v = (theta, theta'_nd[, p]) and its derivatives, from one ensemble call.

    theta' is scaled by w_n so both unknowns are O(1). With ``dp`` the last column is dG/dp."""
    w_n = pendulum.natural_frequency
    h = DIFFERENCE_STEP
    theta, velocity = v[0], v[1]
    offsets = [(0, 0, 0), (h, 0, 0), (-h, 0, 0), (0, h, 0), (0, -h, 0)]
    if dp is not None:
        offsets += [(0, 0, dp), (0, 0, -dp)]
    base_p = v[2] if dp is not None else None
    forcings, states = [], []
    for a, b, c in offsets:
        f = forcing if base_p is None else harmonic_forcing(base_p + c, frequency=forcing.frequency, pendulum=pendulum)
        forcings.append(f)
        states.append((theta + a, (velocity + b) * w_n))
    images = stroboscopic_map(pendulum, forcings, np.array(states), steps_per_period=steps)
    scaled = np.column_stack([images[:, 0], images[:, 1] / w_n])
    start = np.array([[theta + a + TWO_PI * direction, velocity + b] for a, b, _ in offsets])
    g = scaled - start
    monodromy = np.column_stack([(scaled[1] - scaled[2]) / (2 * h), (scaled[3] - scaled[4]) / (2 * h)])
    jac = monodromy - np.eye(2)
    if dp is not None:
        jac = np.column_stack([jac, (g[5] - g[6]) / (2 * dp)])
    return g[0], jac, monodromy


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
class Continuation:
    """A branch of period-1 rotating orbits along p at fixed w, and its fold.

    Attributes
    ----------
    p : array
        Nondimensional amplitude along the branch [1].
    theta0, omega0 : arrays
        Section points [rad, rad/s].
    multipliers : array (n, 2) complex
        Floquet multipliers along the branch.
    fold_p : float
        p at the fold (NaN when none was passed): the smallest p with a period-1 rotation.
    fold_multipliers : array (2,) complex
        Multipliers at the fold (one of them +1 up to the continuation's accuracy).
    status : Status
        SUCCESS, or NO_CONVERGENCE when the corrector failed before the fold.
    """

    w: float
    p: np.ndarray
    theta0: np.ndarray
    omega0: np.ndarray
    multipliers: np.ndarray
    fold_p: float
    fold_multipliers: np.ndarray
    status: Status

    @property
    def stable(self) -> np.ndarray:
        return np.all(np.abs(self.multipliers) < 1.0, axis=1)


def _tangent(jac3, previous):
    """Unit null vector of the 2 x 3 Jacobian, oriented along ``previous``."""
    _, _, vt = np.linalg.svd(jac3)
    t = vt[-1]
    return t if np.dot(t, previous) >= 0 else -t


def continue_in_p(pendulum: PendulumParams, orbit: RotatingOrbit, *, p_min: float = 0.0, step: float = 0.02,
                  max_steps: int = 200, steps_per_period: int = STEPS_PER_PERIOD, tol: float = 1e-9,
                  fold_tol: float = 1e-7) -> Continuation:
    """Follow a rotating orbit towards smaller p at its w, by pseudo-arclength continuation.

    Parameters
    ----------
    pendulum : PendulumParams
        The pendulum (SI).
    orbit : RotatingOrbit
        The starting orbit (its forcing fixes the frequency).
    p_min : float
        Stop when the branch goes below this p [1].
    step : float
        Initial arclength step in (theta [rad], theta' / w_n, p).
    max_steps : int
        Continuation steps before stopping.
    steps_per_period : int
        RK4 steps per period of the shooting.
    tol : float
        Corrector tolerance.
    fold_tol : float
        Arclength tolerance of the fold location.

    Returns
    -------
    Continuation
        The branch, down to the fold (where dp/ds changes sign) and one step beyond it.
    """
    w_n = pendulum.natural_frequency
    forcing = orbit.forcing
    frequency = forcing.frequency
    p0 = forcing.amplitude * (TWO_PI * frequency) ** 2 / pendulum.gravity
    d = orbit.direction

    def jac_at(v):
        g, jac, mono = _residual_and_jacobian(pendulum, forcing, v, d, steps_per_period, dp=1e-6)
        return g, jac, mono

    def correct(v_pred, tangent):
        v = v_pred.copy()
        for _ in range(12):
            g, jac, mono = jac_at(v)
            if not np.all(np.isfinite(g)):
                return None
            system = np.vstack([jac, tangent])
            rhs = -np.concatenate([g, [np.dot(tangent, v - v_pred)]])
            dv = np.linalg.solve(system, rhs)
            v = v + dv
            if np.linalg.norm(dv) < tol:
                g, jac, mono = jac_at(v)
                return v, jac, mono
        return None

    v = np.array([orbit.theta0, orbit.omega0 / w_n, p0])
    _, jac, mono = jac_at(v)
    tangent = _tangent(jac, np.array([0.0, 0.0, -1.0]))
    points, multipliers = [v], [np.linalg.eigvals(mono)]
    status = Status.SUCCESS
    fold_p, fold_mult = math.nan, np.full(2, np.nan, dtype=complex)
    ds = step
    for _ in range(max_steps):
        corrected = correct(v + ds * tangent, tangent)
        if corrected is None:
            ds /= 2
            if ds < 1e-8:
                status = Status.NO_CONVERGENCE
                break
            continue
        v_new, jac_new, mono_new = corrected
        tangent_new = _tangent(jac_new, tangent)
        if tangent_new[2] > 0 > tangent[2]:  # dp/ds changed sign: the fold lies in this step
            fold_p, fold_mult = _locate_fold(v, tangent, ds, correct, fold_tol)
            points.append(v_new)
            multipliers.append(np.linalg.eigvals(mono_new))
            break
        v, tangent = v_new, tangent_new
        points.append(v)
        multipliers.append(np.linalg.eigvals(mono_new))
        if v[2] < p_min:
            break
        ds = min(ds * 1.5, step)
    points = np.array(points)
    return Continuation(w=TWO_PI * frequency / w_n, p=points[:, 2], theta0=(points[:, 0] + math.pi) % TWO_PI - math.pi,
                        omega0=points[:, 1] * w_n, multipliers=np.array(multipliers), fold_p=float(fold_p),
                        fold_multipliers=fold_mult, status=status)


def _locate_fold(v, tangent, ds, correct, fold_tol):
    """Bisect the arclength step from v until dp/ds = 0 is bracketed within fold_tol."""
    lo, hi = 0.0, ds
    best = (v[2], None)
    while hi - lo > fold_tol:
        mid = 0.5 * (lo + hi)
        corrected = correct(v + mid * tangent, tangent)
        if corrected is None:
            hi = mid
            continue
        v_mid, jac_mid, mono_mid = corrected
        t_mid = _tangent(jac_mid, tangent)
        best = (v_mid[2], mono_mid)
        if t_mid[2] < 0:
            lo = mid
        else:
            hi = mid
    mult = np.linalg.eigvals(best[1]) if best[1] is not None else np.full(2, np.nan, dtype=complex)
    return best[0], mult
