"""Measures of stick-slip and of its suppression, computed from sampled time histories.

Everything takes times [s] and signals in SI (bit speed [rad/s], torque [N m]) over a window
[t_start, t_end] and builds on :mod:`rigdyn.analysis` (spectra, value ranges). The thesis' measures
(dominant frequency, maximum bit speed, stick duration) sit beside the ones a drilling engineer
expects: stick fraction, settling time, limit-cycle amplitude and frequency, vibration reduction
1 - A_c / A_un, the severity index (max - min) / (2 mean) of the bit speed, and the growth of a
deviation from steady drilling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rigdyn.analysis.peaks import value_range
from rigdyn.analysis.spectral import dominant_frequency
from rigdyn.errors import ConfigError


def _window(t: ArrayLike, x: ArrayLike, t_start: float, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    x = np.asarray(x)
    if t.ndim != 1 or x.shape[:1] != t.shape:
        raise ConfigError("t, x", (t.shape, x.shape), "a 1-D time array and a signal with as many samples")
    inside = (t >= t_start) & (t <= t_end)
    if np.count_nonzero(inside) < 2:
        raise ConfigError("t_start, t_end", (t_start, t_end), f"a window holding samples of [{t[0]}, {t[-1]}] s")
    return t[inside], x[inside]


def bit_speed_frequency(t, bit_speed, t_start: float = -np.inf, t_end: float = np.inf,
                        band: tuple[float, float] | None = (0.05, 5.0)) -> float:
    """Dominant frequency of the bit speed over a window [Hz] (largest FFT peak, interpolated).

    ``band`` [Hz] excludes the mean and very slow drifts (default 0.05-5 Hz).
    """
    tw, xw = _window(t, bit_speed, t_start, t_end)
    return dominant_frequency(tw, xw, band=band)


@dataclass(frozen=True)
class StickStats:
    """Stick phases within a window.

    Attributes
    ----------
    fraction : float
        Time stuck / window length [1].
    durations : ndarray
        Durations of the stick phases that lie wholly inside the window [s].
    count : int
        Number of stick phases that start inside the window.
    """

    fraction: float
    durations: np.ndarray
    count: int

    @property
    def mean_duration(self) -> float:
        """Mean stick duration per cycle [s] (NaN without a complete stick phase)."""
        return float(np.mean(self.durations)) if self.durations.size else float("nan")


def stick_stats(t, stuck, t_start: float = -np.inf, t_end: float = np.inf) -> StickStats:
    """Stick fraction and stick durations from a sampled stuck flag (mode == stick).

    Parameters
    ----------
    t : array_like (n,)
        Increasing sample times [s].
    stuck : array_like of bool (n,)
        True where the bit is in the stick mode.
    t_start, t_end : float
        The window [s].

    Notes
    -----
    A phase starts at the first stuck sample and ends at the first free one, so durations carry
    the sampling step as resolution; the fraction is the share of stuck samples.
    """
    tw, sw = _window(t, np.asarray(stuck, dtype=bool), t_start, t_end)
    edges = np.diff(sw.astype(np.int8))
    starts = np.flatnonzero(edges == 1) + 1
    ends = np.flatnonzero(edges == -1) + 1
    durations = []
    for s in starts:
        later = ends[ends > s]
        if later.size:
            durations.append(tw[later[0]] - tw[s])
    return StickStats(float(np.mean(sw)), np.array(durations), int(starts.size))


def signal_range(t, x, t_start: float = -np.inf, t_end: float = np.inf) -> tuple[float, float]:
    """(min, max) of a signal over a window, in its unit."""
    r = value_range(t, x, t_start, t_end)
    return float(r.minimum), float(r.maximum)


def peak_to_peak(t, x, t_start: float = -np.inf, t_end: float = np.inf) -> float:
    """max - min of a signal over a window, in its unit."""
    low, high = signal_range(t, x, t_start, t_end)
    return high - low


def severity_index(t, bit_speed, t_start: float = -np.inf, t_end: float = np.inf) -> float:
    """Stick-slip severity (max - min) / (2 mean) of the bit speed over a window [1].

    0 for steady drilling; 1 when the bit just touches zero with a symmetric oscillation; above 1
    for stick-slip with sticking (the mean is pulled down by the stick phases).
    """
    tw, xw = _window(t, bit_speed, t_start, t_end)
    mean = float(np.mean(xw))
    if mean <= 0:
        raise ConfigError("bit_speed", f"mean {mean}", "a bit that turns on average (mean > 0)")
    return float((np.max(xw) - np.min(xw)) / (2 * mean))


def deviation_growth(t, deviation, t_start: float, t_end: float) -> tuple[float, float]:
    """How a deviation from an equilibrium develops over [t_start, t_end] [s]: the growth rate [1/s] of
    its RMS from the window's first half to its second, ln(RMS_2 / RMS_1) / (half the window), and the
    RMS over the second half (in the deviation's unit). A decaying linear mode gives its decay rate; a
    limit cycle about 0 with its RMS."""
    middle = 0.5 * (t_start + t_end)
    _, first = _window(t, deviation, t_start, middle)
    _, second = _window(t, deviation, middle, t_end)
    rms = [max(float(np.sqrt(np.mean(np.asarray(v, dtype=float) ** 2))), 1e-300) for v in (first, second)]
    return math.log(rms[1] / rms[0]) / (middle - t_start), rms[1]


def vibration_reduction(t, bit_speed, uncontrolled: tuple[float, float], controlled: tuple[float, float]) -> float:
    """1 - A_c / A_un with A the peak-to-peak bit speed in the two windows [1].

    Parameters
    ----------
    t, bit_speed : array_like
        Times [s] and bit speed [rad/s] of one run that holds both windows (or pass two runs
        through :func:`reduction_from_amplitudes`).
    uncontrolled, controlled : (float, float)
        The windows [s] of the uncontrolled stick-slip and of the controlled response.
    """
    return reduction_from_amplitudes(peak_to_peak(t, bit_speed, *uncontrolled),
                                     peak_to_peak(t, bit_speed, *controlled))


def reduction_from_amplitudes(uncontrolled: float, controlled: float) -> float:
    """1 - A_c / A_un [1] from the two peak-to-peak amplitudes (same unit)."""
    if not uncontrolled > 0:
        raise ConfigError("uncontrolled", uncontrolled, "a peak-to-peak amplitude > 0")
    return 1.0 - controlled / uncontrolled


def settling_time(t, x, target: float, switch_on: float, band: float = 0.02) -> float:
    """Time from ``switch_on`` [s] until x stays within ``band * |target|`` of ``target`` [s].

    Returns NaN when the last sample is outside the band (not settled within the record) and 0
    when x never leaves the band after ``switch_on``.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if not (0 < band < 1) or target == 0:
        raise ConfigError("band, target", (band, target), "0 < band < 1 and a target != 0")
    after = t >= switch_on
    outside = after & (np.abs(x - target) > band * abs(target))
    if not np.any(after):
        raise ConfigError("switch_on", switch_on, f"a time before the record ends ({t[-1]} s)")
    if outside[np.flatnonzero(after)[-1]]:
        return float("nan")
    if not np.any(outside):
        return 0.0
    last = np.flatnonzero(outside)[-1]
    return float(t[last + 1] - switch_on)


@dataclass(frozen=True)
class LimitCycle:
    """A settled oscillation in a window.

    Attributes
    ----------
    minimum, maximum : float
        Range of the signal [its unit].
    frequency : float
        Dominant frequency [Hz].
    """

    minimum: float
    maximum: float
    frequency: float

    @property
    def amplitude(self) -> float:
        """Half the peak-to-peak range [signal unit]."""
        return 0.5 * (self.maximum - self.minimum)


def limit_cycle(t, x, t_start: float, t_end: float = np.inf) -> LimitCycle:
    """Range and dominant frequency of an oscillation over a window (e.g. the last 20 s of a run)."""
    low, high = signal_range(t, x, t_start, t_end)
    return LimitCycle(low, high, bit_speed_frequency(t, x, t_start, t_end))


def cycle_amplitude_spread(t, x, t_start: float, t_end: float, period: float) -> float:
    """Relative spread (max - min) / mean of the per-cycle maxima [1]: 0 for a constant amplitude.

    The window is cut into consecutive pieces of length ``period`` [s] and each piece's maximum taken.
    """
    tw, xw = _window(t, x, t_start, t_end)
    if not period > 0:
        raise ConfigError("period", period, "a period > 0 [s]")
    index = np.floor((tw - tw[0]) / period).astype(int)
    complete = index < index.max()
    peaks = np.array([xw[complete & (index == k)].max() for k in np.unique(index[complete])])
    if peaks.size < 2:
        raise ConfigError("t_start, t_end", (t_start, t_end), f"a window of at least two periods of {period} s")
    return float((peaks.max() - peaks.min()) / peaks.mean())
