"""Peaks, valleys and value ranges of a sampled signal."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rigdyn.analysis.poincare import _increasing_times, _states
from rigdyn.analysis.spectral import sample_interval
from rigdyn.errors import ConfigError


@dataclass(frozen=True)
class Extrema:
    """Peaks or valleys of a signal.

    Parameters
    ----------
    index : ndarray of int, shape (m,)
        Sample indices, increasing.
    time : ndarray, shape (m,)
        Times [s].
    value : ndarray, shape (m,)
        Signal values, in the signal's unit.
    prominence : ndarray, shape (m,)
        Prominences (>= 0), in the signal's unit.
    """

    index: NDArray[np.intp]
    time: NDArray[np.float64]
    value: NDArray[np.float64]
    prominence: NDArray[np.float64]


@dataclass(frozen=True)
class ValueRange:
    """Smallest and largest values of a signal over a time window.

    Parameters
    ----------
    minimum : float or ndarray
        Smallest value, per component for a multi-component signal, in the signal's unit.
    maximum : float or ndarray
        Largest value, in the signal's unit.
    """

    minimum: float | NDArray[np.float64]
    maximum: float | NDArray[np.float64]

    @property
    def peak_to_peak(self) -> float | NDArray[np.float64]:
        """Maximum minus minimum, in the signal's unit."""
        return self.maximum - self.minimum


def _extrema(
    t: ArrayLike,
    x: ArrayLike,
    sign: float,
    height: float | None,
    prominence: float | None,
    distance: float | None,
) -> Extrema:
    """Peaks of sign*x; valleys are the peaks of -x."""
    times = _increasing_times(t)
    values = _states(x, times.size)
    if values.ndim != 1:
        raise ConfigError("x", f"shape {values.shape}", f"a 1-D signal of {times.size} samples")
    if prominence is not None and not prominence >= 0:
        raise ConfigError("prominence", prominence, "a number >= 0, or None")
    separation = None
    if distance is not None:
        if not (np.isfinite(distance) and distance > 0):
            raise ConfigError("distance", distance, "a finite duration > 0 [s], or None")
        # The tiny slack keeps a distance that is a whole number of steps from rounding up by one.
        separation = max(1, int(np.ceil(distance / sample_interval(times) - 1e-9)))
    # A zero prominence threshold keeps every peak but makes scipy return the prominences.
    from scipy import signal  # here: scipy.signal costs 65 MB and half a second to import
    found, properties = signal.find_peaks(
        sign * values,
        height=None if height is None else sign * height,
        prominence=0.0 if prominence is None else prominence,
        distance=separation,
    )
    return Extrema(found, times[found], values[found], properties["prominences"])


def find_peaks(
    t: ArrayLike,
    x: ArrayLike,
    *,
    height: float | None = None,
    prominence: float | None = None,
    distance: float | None = None,
) -> Extrema:
    """Find the local maxima of a signal.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing times [s].
    x : array_like, shape (n,)
        Signal, in any unit.
    height : float, optional
        Smallest value a peak may have, in the signal's unit.
    prominence : float, optional
        Smallest prominence a peak may have (>= 0), in the signal's unit.
    distance : float, optional
        Smallest time between neighbouring peaks [s], > 0; needs uniformly sampled `t`. Smaller
        peaks closer than this to a larger one are dropped.

    Returns
    -------
    Extrema
        Indices, times [s], values and prominences of the peaks.

    Notes
    -----
    Wraps ``scipy.signal.find_peaks``. A peak is a sample larger than its neighbours (the middle
    of a flat top for a plateau); its prominence is its height above the higher of the two lowest
    points between it and a higher sample on either side (or the signal's end).
    """
    return _extrema(t, x, 1.0, height, prominence, distance)


def find_valleys(
    t: ArrayLike,
    x: ArrayLike,
    *,
    height: float | None = None,
    prominence: float | None = None,
    distance: float | None = None,
) -> Extrema:
    """Find the local minima of a signal.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing times [s].
    x : array_like, shape (n,)
        Signal, in any unit.
    height : float, optional
        Largest value a valley may have, in the signal's unit.
    prominence : float, optional
        Smallest depth of a valley (>= 0), in the signal's unit.
    distance : float, optional
        Smallest time between neighbouring valleys [s], > 0; needs uniformly sampled `t`.

    Returns
    -------
    Extrema
        Indices, times [s], values and prominences (depths, >= 0) of the valleys.

    Notes
    -----
    The valleys of x are the peaks of -x found by ``scipy.signal.find_peaks``; see
    :func:`find_peaks`.
    """
    return _extrema(t, x, -1.0, height, prominence, distance)


def value_range(
    t: ArrayLike,
    x: ArrayLike,
    t_start: float = -np.inf,
    t_end: float = np.inf,
) -> ValueRange:
    """Return the smallest and largest values of a signal over a time window.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing times [s].
    x : array_like, shape (n, ...)
        Signal with time on axis 0, in any unit.
    t_start, t_end : float, optional
        Window [t_start, t_end] [s], inclusive, t_start <= t_end. Default: the whole record.

    Returns
    -------
    ValueRange
        Minimum and maximum over the stored samples in the window (per component), and their
        difference as ``peak_to_peak``.

    Notes
    -----
    Only stored samples are used: a fine enough grid, or samples at the extrema (e.g. from
    :func:`rigdyn.analysis.poincare.section_crossings` on the velocity), is the caller's concern.
    """
    times = _increasing_times(t)
    values = _states(x, times.size)
    if not t_start <= t_end:
        raise ConfigError("t_end", t_end, f"a time >= t_start = {t_start!r} [s]")
    inside = (times >= t_start) & (times <= t_end)
    if not inside.any():
        raise ConfigError("t_start, t_end", (t_start, t_end), "a window holding a sample")
    window = values[inside]
    low, high = window.min(axis=0), window.max(axis=0)
    if window.ndim == 1:
        return ValueRange(float(low), float(high))
    return ValueRange(low, high)
