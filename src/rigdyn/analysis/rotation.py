"""Rotation numbers and the classification of an angle's motion as rotation or oscillation.

For any angle theta [rad] driven at angular frequency Omega [rad/s] (a pendulum, a rotor's whirl
angle): the rotation number R = (theta(t2) - theta(t1)) / (Omega (t2 - t1)) counts revolutions per
forcing period (thesis Eq. 6.16 with nu_peak Omega on the tau axis). The classification works on
stroboscopic samples (one per forcing period, see :func:`rigdyn.analysis.stroboscopic`): a featurizer
(:func:`motion_features`) and a grouping (:func:`classify_motion`), the pair that
:func:`rigdyn.analysis.basins.basins_of_attraction` takes.
"""

from __future__ import annotations

import enum
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rigdyn.errors import ConfigError

__all__ = ["MOTION_FEATURES", "MOTION_NAMES", "Motion", "classify_motion", "motion_features", "rotation_number",
           "running_rotation_number"]

TWO_PI = 2.0 * math.pi


class Motion(enum.IntEnum):
    """Labels of :func:`classify_motion` (-1: none of them: chaotic, other periods, not settled)."""

    UNCLASSIFIED = -1
    CLOCKWISE = 0  # theta decreasing, one sense of rotation every period
    ANTICLOCKWISE = 1  # theta increasing
    PERIOD_2_OSCILLATION = 2  # bounded, repeating every two forcing periods
    REST = 3  # bounded, at or decaying to the rest position theta = 0


MOTION_NAMES = ("clockwise rotation", "anticlockwise rotation", "period-2 oscillation", "hanging rest")
MOTION_FEATURES = ("winding", "steady_advance", "excursion", "amplitude_early", "amplitude_late",
                   "period2_residual")


def _times_and_angles(t: ArrayLike, theta: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    times = np.asarray(t, dtype=float)
    angles = np.asarray(theta, dtype=float)
    if times.ndim != 1 or times.size < 2 or np.any(np.diff(times) <= 0):
        raise ConfigError("t", f"shape {times.shape}", "at least 2 strictly increasing times [s]")
    if angles.shape[0] != times.size:
        raise ConfigError("theta", f"shape {angles.shape}", f"time on axis 0 with {times.size} samples")
    return times, angles


def rotation_number(t: ArrayLike, theta: ArrayLike, angular_frequency: float, *, t_start: float | None = None,
                    absolute: bool = False) -> NDArray[np.float64] | float:
    """Revolutions per forcing period between ``t_start`` and the end of the record.

    Parameters
    ----------
    t : array_like, shape (n,)
        Increasing times [s].
    theta : array_like, shape (n, ...)
        Unwrapped angle [rad], time on axis 0 (members on further axes).
    angular_frequency : float
        Forcing angular frequency Omega [rad/s] (nondimensional nu on a tau axis works the same).
    t_start : float, optional
        Start of the interval [s] (default: the first time); the nearest earlier sample is used.
    absolute : bool
        |theta(t2) - theta(t1)|: both senses of rotation count positive (Eq. 6.16).

    Returns
    -------
    float or ndarray
        R [1]: +1 for one anticlockwise revolution per period, -1 clockwise, 0 oscillation.
    """
    times, angles = _times_and_angles(t, theta)
    if not (math.isfinite(angular_frequency) and angular_frequency > 0):
        raise ConfigError("angular_frequency", angular_frequency, "a finite number > 0 [rad/s]")
    i = 0 if t_start is None else int(np.searchsorted(times, t_start, side="right") - 1)
    if not 0 <= i < times.size - 1:
        raise ConfigError("t_start", t_start, f"a time in [{times[0]}, {times[-1]}) [s]")
    change = angles[-1] - angles[i]
    r = (np.abs(change) if absolute else change) / (angular_frequency * (times[-1] - times[i]))
    return float(r) if np.ndim(r) == 0 else r


def running_rotation_number(t: ArrayLike, theta: ArrayLike, angular_frequency: float, *,
                            absolute: bool = True) -> NDArray[np.float64]:
    """R(t) = (theta(t) - theta(t0)) / (Omega (t - t0)) at every sample after the first (Fig. 6.17).

    Returns an array of the shape of ``theta`` with NaN at the first sample [1]."""
    times, angles = _times_and_angles(t, theta)
    if not (math.isfinite(angular_frequency) and angular_frequency > 0):
        raise ConfigError("angular_frequency", angular_frequency, "a finite number > 0 [rad/s]")
    change = angles - angles[0]
    elapsed = (times - times[0]).reshape((-1,) + (1,) * (angles.ndim - 1))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (np.abs(change) if absolute else change) / (angular_frequency * elapsed)
    r[0] = np.nan
    return r


def _energy_amplitude(theta: NDArray, omega: NDArray, natural_frequency: float) -> NDArray:
    """Swing amplitude [rad] of the free pendulum with the same energy (pi when over the top)."""
    energy = 0.5 * (omega / natural_frequency) ** 2 + 1.0 - np.cos(theta)
    return np.arccos(np.clip(1.0 - energy, -1.0, 1.0))


def motion_features(theta: ArrayLike, omega: ArrayLike, natural_frequency: float) -> NDArray[np.float64]:
    """Features of stroboscopic samples of a pendulum-like angle, one row per member.

    Parameters
    ----------
    theta, omega : array_like, shape (k, members)
        Unwrapped angle [rad] and its rate [rad/s] at k >= 4 successive forcing periods.
    natural_frequency : float
        sqrt(g / l) [rad/s], which scales omega and turns energy into an amplitude.

    Returns
    -------
    ndarray, shape (members, 6)
        Columns :data:`MOTION_FEATURES`: ``winding`` (mean revolutions per period), ``steady_advance``
        (smallest advance over one period along the mean sense [rev]), ``excursion`` (max - min of theta
        [rad]), ``amplitude_early`` and ``amplitude_late`` (largest energy amplitude [rad] in the first
        and the second half), ``period2_residual`` (largest |x_{k+2} - x_k| over the mean |x_{k+1} - x_k|,
        x = (wrapped theta, omega / w_n) [1]).
    """
    th = np.asarray(theta, dtype=float)
    om = np.asarray(omega, dtype=float)
    if th.ndim == 1:
        th, om = th[:, None], om[:, None]
    if th.shape != om.shape or th.ndim != 2 or th.shape[0] < 4:
        raise ConfigError("theta, omega", f"shapes {th.shape}, {om.shape}", "equal shapes (k >= 4, members)")
    if not (math.isfinite(natural_frequency) and natural_frequency > 0):
        raise ConfigError("natural_frequency", natural_frequency, "a finite number > 0 [rad/s]")
    k = th.shape[0]
    steps = np.diff(th, axis=0) / TWO_PI
    winding = steps.mean(axis=0)
    sense = np.where(winding >= 0, 1.0, -1.0)
    steady = (steps * sense).min(axis=0)
    excursion = th.max(axis=0) - th.min(axis=0)
    amplitude = _energy_amplitude(th, om, natural_frequency)
    early, late = amplitude[: k // 2].max(axis=0), amplitude[k // 2:].max(axis=0)
    wrapped = (th + math.pi) % TWO_PI - math.pi
    x = np.stack([wrapped, om / natural_frequency], axis=-1)
    one = np.linalg.norm(x[1:] - x[:-1], axis=-1).mean(axis=0)
    two = np.linalg.norm(x[2:] - x[:-2], axis=-1).max(axis=0)
    residual = two / np.maximum(one, 1e-12)
    return np.column_stack([winding, steady, excursion, early, late, residual])


def classify_motion(features: ArrayLike, *, rest_amplitude: float = 0.1, steady: float = 0.02,
                    period2_tolerance: float = 0.05) -> NDArray[np.int64]:
    """Group :func:`motion_features` rows into :class:`Motion` labels.

    Parameters
    ----------
    features : array_like, shape (members, 6)
        Output of :func:`motion_features`.
    rest_amplitude : float
        Amplitude [rad] below which a bounded motion counts as rest.
    steady : float
        Largest relative change of the amplitude from the first to the second half of the window
        of a period-2 oscillation [1].
    period2_tolerance : float
        Largest ``period2_residual`` of a period-2 oscillation [1].

    Returns
    -------
    ndarray of int
        ANTICLOCKWISE / CLOCKWISE when every period advances by at least half a revolution in one
        sense; for bounded motion (excursion below 2 pi) REST (small and not growing) or
        PERIOD_2_OSCILLATION; otherwise
        UNCLASSIFIED (-1), which includes bounded motion still on its way (with light damping a
        transient can outlive the run: lengthen it rather than guess the destination).
    """
    f = np.asarray(features, dtype=float)
    if f.ndim != 2 or f.shape[1] != len(MOTION_FEATURES):
        raise ConfigError("features", f"shape {f.shape}", f"(members, {len(MOTION_FEATURES)})")
    winding, advance, excursion, early, late, residual = f.T
    labels = np.full(f.shape[0], int(Motion.UNCLASSIFIED), dtype=np.int64)
    rotating = (np.abs(winding) >= 0.5) & (advance >= 0.5)
    labels[rotating & (winding > 0)] = Motion.ANTICLOCKWISE
    labels[rotating & (winding < 0)] = Motion.CLOCKWISE
    bounded = ~rotating & (excursion < TWO_PI)
    resting = bounded & (late < rest_amplitude) & (late <= early * (1.0 + steady))
    labels[resting] = Motion.REST
    steady_amplitude = np.abs(late - early) <= steady * np.maximum(early, 1e-12)
    labels[bounded & ~resting & steady_amplitude & (residual <= period2_tolerance)] = Motion.PERIOD_2_OSCILLATION
    return labels
