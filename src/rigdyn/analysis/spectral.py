"""Spectra of uniformly sampled signals: amplitude spectrum, dominant frequency and PSD."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rigdyn.analysis.poincare import _increasing_times
from rigdyn.errors import ConfigError

Window = Literal["hann", "rectangular"]
_SCIPY_WINDOW = {"hann": "hann", "rectangular": "boxcar"}

# Largest spread of the time steps, relative to the mean step, still taken as uniform sampling:
# loose enough for times accumulated in floating point, tight enough to reject adaptive steps.
_UNIFORM_RTOL = 1e-6


@dataclass(frozen=True)
class AmplitudeSpectrum:
    """One-sided amplitude spectrum.

    Parameters
    ----------
    frequency : ndarray, shape (n // 2 + 1,)
        Bin frequencies [Hz], from 0 to the Nyquist frequency.
    amplitude : ndarray, shape (n // 2 + 1,)
        Amplitude in the signal's unit: a sinusoid of amplitude A on a bin gives A there.
    """

    frequency: NDArray[np.float64]
    amplitude: NDArray[np.float64]


@dataclass(frozen=True)
class PowerSpectrum:
    """One-sided power spectral density.

    Parameters
    ----------
    frequency : ndarray
        Frequencies [Hz].
    density : ndarray
        Power spectral density [(signal unit)^2/Hz]; its integral over frequency is the variance.
    """

    frequency: NDArray[np.float64]
    density: NDArray[np.float64]


def sample_interval(t: ArrayLike) -> float:
    """Return the step of uniformly sampled times.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing, uniformly spaced times [s].

    Returns
    -------
    float
        The time step [s], (t[-1] - t[0]) / (n - 1).

    Notes
    -----
    The sampling counts as uniform when every step is within a relative 1e-6 of the mean step.
    """
    times = _increasing_times(t)
    step = (times[-1] - times[0]) / (times.size - 1)
    spread = np.max(np.abs(np.diff(times) - step))
    if spread > _UNIFORM_RTOL * step:
        given = f"steps deviating by {spread:.3g} s from their mean {step:.3g} s"
        raise ConfigError("t", given, "uniformly spaced times")
    return float(step)


def _signal(t: ArrayLike, x: ArrayLike) -> tuple[float, NDArray[np.float64]]:
    """Return the sampling step [s] and the signal as a checked float array."""
    step = sample_interval(t)
    values = np.asarray(x, dtype=float)
    if values.shape != (np.size(t),):
        raise ConfigError("x", f"shape {values.shape}", f"a 1-D signal of {np.size(t)} samples")
    if not np.all(np.isfinite(values)):
        raise ConfigError("x", "non-finite values", "a finite signal")
    return step, values


def _check_window(window: str) -> str:
    """Return scipy's name of a window after checking it is one rigdyn offers."""
    if window not in _SCIPY_WINDOW:
        raise ConfigError("window", window, "'hann' or 'rectangular'")
    return _SCIPY_WINDOW[window]


def amplitude_spectrum(t: ArrayLike, x: ArrayLike, *, window: Window = "hann") -> AmplitudeSpectrum:
    """Compute the one-sided amplitude spectrum of a uniformly sampled signal.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniformly spaced times [s].
    x : array_like, shape (n,)
        Signal, in any unit.
    window : {'hann', 'rectangular'}, optional
        Taper applied after removing the mean. Hann reduces leakage far from a peak.

    Returns
    -------
    AmplitudeSpectrum
        Bin frequencies [Hz] (spacing 1/(n*dt)) and amplitudes in the signal's unit.

    Notes
    -----
    Discrete Fourier transform of the windowed, mean-removed signal, divided by the window's sum
    (its coherent gain) and doubled except at 0 Hz and the Nyquist frequency, so that a sinusoid
    of amplitude A at a bin frequency reads A (Harris, Proc. IEEE 66(1), 1978). Between bins the
    peak reads lower (scalloping loss: up to 15 % with Hann, 36 % rectangular).
    """
    step, values = _signal(t, x)
    from scipy import signal  # here: scipy.signal costs 65 MB and half a second to import
    taper = signal.get_window(_check_window(window), values.size)
    spectrum = np.abs(np.fft.rfft(taper * (values - values.mean()))) / taper.sum()
    one_sided = np.full(spectrum.size, 2.0)
    one_sided[0] = 1.0
    if values.size % 2 == 0:
        one_sided[-1] = 1.0
    return AmplitudeSpectrum(np.fft.rfftfreq(values.size, step), one_sided * spectrum)


def dominant_frequency(
    t: ArrayLike,
    x: ArrayLike,
    *,
    window: Window = "hann",
    band: tuple[float, float] | None = None,
) -> float:
    """Estimate the frequency of the largest spectral peak, to a fraction of a bin.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniformly spaced times [s].
    x : array_like, shape (n,)
        Signal, in any unit.
    window : {'hann', 'rectangular'}, optional
        Taper, as in :func:`amplitude_spectrum`.
    band : (float, float), optional
        Frequency range [Hz] searched for the peak, inclusive. Default: all bins above 0 Hz.

    Returns
    -------
    float
        Frequency of the peak [Hz].

    Notes
    -----
    The largest bin k and its two neighbours are fitted with a parabola in log amplitude
    (Gaussian interpolation); the vertex gives the offset
    d = (ln a[k-1] - ln a[k+1]) / (2 (ln a[k-1] - 2 ln a[k] + ln a[k+1])) in bins, ``|d| <= 1/2``.
    With a Hann window its bias for a pure tone is at most about 0.016 bin, so a record of N
    cycles gives a relative error below 0.02/N; without a window it is about 0.2 bin (Gasior &
    Gonzalez, "Improving FFT frequency measurement resolution by parabolic and Gaussian spectrum
    interpolation", 2004). A peak in the first or last bin is returned without interpolation.
    """
    spectrum = amplitude_spectrum(t, x, window=window)
    f, a = spectrum.frequency, spectrum.amplitude
    low, high = (0.0, np.inf) if band is None else band
    if not (0 <= low < high):
        raise ConfigError("band", band, "(f_low, f_high) with 0 <= f_low < f_high [Hz]")
    searched = np.flatnonzero((f > 0) & (f >= low) & (f <= high))
    if searched.size == 0:
        raise ConfigError("band", band, f"a range holding a bin (bin spacing {f[1]:.3g} Hz)")
    k = int(searched[np.argmax(a[searched])])
    if a[k] == 0:
        raise ConfigError("x", "a signal without oscillation in the band", "a signal that varies")
    if k == 0 or k == a.size - 1:
        return float(f[k])
    # Bins that are exactly zero have no logarithm; the tiniest positive number stands in.
    left, centre, right = np.log(np.maximum(a[k - 1 : k + 2], np.finfo(float).tiny))
    curvature = left - 2 * centre + right
    # At a band edge a neighbour outside the band may be larger; the offset stays within the bin.
    offset = np.clip(0.5 * (left - right) / curvature, -0.5, 0.5) if curvature < 0 else 0.0
    return float(f[k] + offset * f[1])


def power_spectral_density(
    t: ArrayLike,
    x: ArrayLike,
    *,
    method: Literal["welch", "periodogram"] = "welch",
    segment_duration: float | None = None,
    window: Window = "hann",
) -> PowerSpectrum:
    """Estimate the one-sided power spectral density of a uniformly sampled signal.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniformly spaced times [s].
    x : array_like, shape (n,)
        Signal, in any unit.
    method : {'welch', 'periodogram'}, optional
        Welch's averaged periodogram (lower variance, coarser resolution) or one periodogram of
        the whole record.
    segment_duration : float, optional
        Welch only: segment length [s], > 0. Default: 256 samples, or the record if shorter.
    window : {'hann', 'rectangular'}, optional
        Taper of each segment.

    Returns
    -------
    PowerSpectrum
        Frequencies [Hz] and density [(signal unit)^2/Hz].

    Notes
    -----
    Wraps ``scipy.signal.welch`` (Welch, IEEE Trans. Audio Electroacoust. 15(2), 1967; segments
    overlapping by half) and ``scipy.signal.periodogram``, both with the mean removed and density
    scaling, so the integral of the density over frequency estimates the signal's variance.
    """
    from scipy import signal  # here: scipy.signal costs 65 MB and half a second to import

    step, values = _signal(t, x)
    taper = _check_window(window)
    if method == "periodogram":
        if segment_duration is not None:
            raise ConfigError("segment_duration", segment_duration, "None for a periodogram")
        f, density = signal.periodogram(values, fs=1 / step, window=taper, detrend="constant")
    elif method == "welch":
        if segment_duration is None:
            length = min(256, values.size)
        elif np.isfinite(segment_duration) and step <= segment_duration <= values.size * step:
            length = int(round(segment_duration / step))
        else:
            allowed = f"a duration in [{step:.3g}, {values.size * step:.3g}] s"
            raise ConfigError("segment_duration", segment_duration, allowed)
        f, density = signal.welch(
            values, fs=1 / step, window=taper, nperseg=length, detrend="constant"
        )
    else:
        raise ConfigError("method", method, "'welch' or 'periodogram'")
    return PowerSpectrum(f, density)
