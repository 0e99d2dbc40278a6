"""Sea-state statistics: significant height, periods and bandwidths from a spectrum's moments.

One computation, :func:`sea_state`, from the moments m_n = integral of w^n S(w) dw
[m^2 (rad/s)^n] of one of three sources:

* an analytic spectrum (:class:`~rigdyn.waves.spectra.Spectrum`): closed-form or quadrature moments;
* a sampled spectrum: numpy arrays (frequency, density) in a stated unit, or an
  ``xarray.DataArray`` whose frequency coordinate and values carry their units in ``attrs``;
  moments by the trapezoidal rule on the samples;
* an elevation record (:func:`sea_state_from_record`): Welch's estimate of its spectrum, then as
  a sampled spectrum.

Definitions (DNV-RP-C205, 2010, Sec. 3.5; Holthuijsen, Waves in Oceanic and Coastal Waters, 2007,
Sec. 6.4): Hm0 = 4 sqrt(m0); Te = 2 pi ``m_-1`` / m0 (energy period); Tm01 = 2 pi m0 / m1;
Tz = 2 pi sqrt(m0 / m2) (mean zero up-crossing period); Tp = 2 pi / w_p; spectral width
epsilon = sqrt(1 - m2^2 / (m0 m4)) (Cartwright & Longuet-Higgins, Proc. R. Soc. A 237, 1956) and
bandwidth nu = sqrt(m0 m2 / m1^2 - 1) (Longuet-Higgins, J. Geophys. Res. 80(18), 1975). Inside,
frequencies are angular [rad/s] and densities per rad/s [m^2 s/rad]: S(f) [m^2/Hz] = 2 pi S(w).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping
from typing import Literal

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from rigdyn.analysis.spectral import Window, power_spectral_density
from rigdyn.errors import ConfigError
from rigdyn.waves.spectra import Spectrum

__all__ = ["SeaState", "SeaStatePeriods", "sea_state", "sea_state_from_record", "sea_state_periods"]

FrequencyUnit = Literal["Hz", "rad/s"]

_TWO_PI = 2 * math.pi
_ORDERS = (-1, 0, 1, 2, 4)
# Spellings of the units read from attributes, after _unit_key; value: factor to rad/s or to m^2 s/rad.
_FREQUENCY_UNITS = {"hz": _TWO_PI, "1/s": _TWO_PI, "/s": _TWO_PI, "rad/s": 1.0, "rad/sec": 1.0}
_DENSITY_UNITS = {"m^2/hz": 1 / _TWO_PI, "m^2s": 1 / _TWO_PI, "m^2s/rad": 1.0, "m^2/(rad/s)": 1.0}
_FREQUENCY_FACTOR = {"Hz": _TWO_PI, "rad/s": 1.0}  # the ``units`` of array input, to rad/s


@dataclasses.dataclass(frozen=True)
class SeaState:
    """Integral statistics of a sea state, from the moments of its elevation spectrum.

    Parameters
    ----------
    significant_height : float
        Hm0 = 4 sqrt(m0) [m].
    peak_period : float
        Tp = 2 pi / w_p [s]; of a sampled spectrum, w_p from a parabola through the largest sample
        and its two neighbours.
    energy_period : float
        Te = 2 pi ``m_-1`` / m0 [s].
    mean_period : float
        Tm01 = 2 pi m0 / m1 [s].
    zero_crossing_period : float
        Tz = 2 pi sqrt(m0 / m2) [s], the mean up-crossing period of a Gaussian sea.
    bandwidth_epsilon : float
        epsilon = sqrt(1 - m2^2 / (m0 m4)) [1]; 1 for an analytic spectrum with a w^-5 tail (m4 is
        infinite), and dependent on the highest frequency for a sampled one.
    bandwidth_nu : float
        nu = sqrt(m0 m2 / m1^2 - 1) [1].
    moments : Mapping[int, float]
        m_n for n = -1, 0, 1, 2, 4 [m^2 (rad/s)^n] (w in rad/s whatever the input's unit).
    """

    significant_height: float
    peak_period: float
    energy_period: float
    mean_period: float
    zero_crossing_period: float
    bandwidth_epsilon: float
    bandwidth_nu: float
    moments: Mapping[int, float]

    @property
    def peak_frequency(self) -> float:
        """w_p = 2 pi / Tp [rad/s]."""
        return _TWO_PI / self.peak_period

    @classmethod
    def from_moments(cls, moments: Mapping[int, float], peak_frequency: float) -> SeaState:
        """The statistics from ``m_-1``, m0, m1, m2, m4 [m^2 (rad/s)^n] and w_p [rad/s].

        Parameters
        ----------
        moments : Mapping[int, float]
            m_n keyed by n; m4 may be ``inf``.
        peak_frequency : float
            w_p [rad/s], > 0.
        """
        m_1, m0, m1, m2, m4 = (float(moments[n]) for n in _ORDERS)
        if not (np.isfinite(m0) and m0 > 0):
            raise ConfigError("moments[0]", m0, "a variance m0 > 0 [m^2]")
        if not (np.isfinite(peak_frequency) and peak_frequency > 0):
            raise ConfigError("peak_frequency", peak_frequency, "a frequency > 0 [rad/s]")
        # max(0, .): rounding can take 1 - m2^2/(m0 m4) or m0 m2/m1^2 - 1 a hair below 0 for a line.
        epsilon = 1.0 if math.isinf(m4) else math.sqrt(max(0.0, 1.0 - m2**2 / (m0 * m4)))
        return cls(4.0 * math.sqrt(m0), _TWO_PI / peak_frequency, _TWO_PI * m_1 / m0,
                   _TWO_PI * m0 / m1, _TWO_PI * math.sqrt(m0 / m2), epsilon,
                   math.sqrt(max(0.0, m0 * m2 / m1**2 - 1.0)), dict(zip(_ORDERS, (m_1, m0, m1, m2, m4))))


def sea_state(
    source: Spectrum | xr.DataArray | ArrayLike,
    density: ArrayLike | None = None,
    /,
    *,
    units: FrequencyUnit | None = None,
) -> SeaState:
    """Hm0, Tp, Te, Tm01, Tz and the bandwidths of an analytic or a sampled spectrum.

    Parameters
    ----------
    source : Spectrum, xarray.DataArray or array_like, shape (n,)
        An analytic spectrum; or a 1-D DataArray of the density along a frequency coordinate, its
        units read from ``attrs["units"]`` of the coordinate ("Hz" or "rad/s") and of the values
        ("m^2/Hz" or "m^2 s/rad"; "m2 s rad-1" and similar spellings also read); or the sample
        frequencies, >= 0 and strictly increasing, with ``density`` and ``units``.
    density : array_like, shape (n,), optional
        Arrays only: the one-sided density at ``source``, >= 0, in m^2/Hz for ``units="Hz"`` and
        m^2 s/rad for ``units="rad/s"``.
    units : {'Hz', 'rad/s'}, optional
        Arrays only (required there): the unit of the frequencies, f [Hz] or w [rad/s], and with it
        that of the density.

    Returns
    -------
    SeaState
        Statistics; moments in rad/s.

    Notes
    -----
    An analytic spectrum gives its own moments (closed form for Pierson-Moskowitz, quadrature
    otherwise) and peak. A sampled spectrum is integrated with the trapezoidal rule between its
    first and last sample, which is what its statistics then describe: the energy above the last
    sample is not extrapolated (a w^-5 tail beyond w_max holds a share of about
    1.25 (w_p / w_max)^4 of m0 and 1.3 (w_p / w_max)^2 of m2). In ``m_-1`` the integrand at w = 0 is
    taken as 0 (a sea spectrum vanishes there faster than w). The trapezoidal rule is linear in the
    samples, so the same samples in Hz or in rad/s give the same statistics to rounding.
    """
    if isinstance(source, Spectrum):
        if density is not None or units is not None:
            raise ConfigError("density", "given with an analytic spectrum", "density=None, units=None")
        moments = {n: source.moment(n) for n in _ORDERS[:-1]} | {4: math.inf}
        return SeaState.from_moments(moments, source.peak_frequency)
    if isinstance(source, xr.DataArray):
        if density is not None or units is not None:
            raise ConfigError("density", "given with a DataArray", "density=None, units=None (in attrs)")
        omega, s = _from_dataarray(source)
    else:
        if density is None or units not in _FREQUENCY_FACTOR:
            raise ConfigError("units", units, "'Hz' or 'rad/s', with frequencies and a density")
        factor = _FREQUENCY_FACTOR[units]
        omega, s = _samples(source, density, factor, 1 / factor)
    return SeaState.from_moments(_sampled_moments(omega, s), _sampled_peak(omega, s))



def _unit_key(unit: object) -> str:
    key = str(unit).lower().replace("**", "^")
    for mark in " ·*":
        key = key.replace(mark, "")
    key = key.replace("m2", "m^2").replace("^-1", "-1")
    for power, ratio in (("rad-1", "/rad"), ("hz-1", "/hz"), ("s-1", "/s")):
        key = key.replace(power, ratio)
    return key


def _from_dataarray(da: xr.DataArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    if da.ndim != 1 or da.dims[0] not in da.coords:
        raise ConfigError("spectrum", f"a DataArray with dims {da.dims}",
                          "a 1-D DataArray along a frequency coordinate")
    coord = da[da.dims[0]]
    f_unit, s_unit = coord.attrs.get("units"), da.attrs.get("units")
    if _unit_key(f_unit) not in _FREQUENCY_UNITS:
        raise ConfigError(f"{da.dims[0]}.attrs['units']", f_unit, "'Hz' or 'rad/s'")
    if _unit_key(s_unit) not in _DENSITY_UNITS:
        raise ConfigError("attrs['units']", s_unit, "'m^2/Hz' or 'm^2 s/rad'")
    return _samples(coord.values, da.values, _FREQUENCY_UNITS[_unit_key(f_unit)],
                    _DENSITY_UNITS[_unit_key(s_unit)])


def _samples(
    frequency: ArrayLike, density: ArrayLike, to_rad_s: float, to_per_rad_s: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Checked w [rad/s] and S(w) [m^2 s/rad] from samples in other units."""
    f = np.asarray(frequency, dtype=float)
    s = np.asarray(density, dtype=float)
    if f.ndim != 1 or f.shape != s.shape or f.size < 3:
        raise ConfigError("density", f"shape {s.shape} with frequencies {f.shape}",
                          "two 1-D arrays of the same length >= 3")
    if not (np.all(np.isfinite(f)) and f[0] >= 0 and np.all(np.diff(f) > 0)):
        raise ConfigError("frequency", "values < 0, non-finite or not increasing",
                          "finite frequencies >= 0, strictly increasing")
    if not (np.all(np.isfinite(s)) and np.all(s >= 0) and np.any(s > 0)):
        raise ConfigError("density", "negative, non-finite or all-zero values", "finite values >= 0")
    return f * to_rad_s, s * to_per_rad_s


def _sampled_moments(omega: NDArray[np.float64], s: NDArray[np.float64]) -> dict[int, float]:
    moments = {}
    with np.errstate(divide="ignore", invalid="ignore"):
        for n in _ORDERS:
            integrand = np.where(omega > 0, omega**n * s, 0.0) if n < 0 else omega**n * s
            moments[n] = float(np.trapezoid(integrand, omega))
    return moments


def _sampled_peak(omega: NDArray[np.float64], s: NDArray[np.float64]) -> float:
    """Vertex of the parabola through the largest sample and its neighbours [rad/s]."""
    k = int(np.argmax(s))
    if k == 0 or k == s.size - 1:
        return float(omega[k])
    # In offsets from the largest sample: S - S_k = a u^2 + b u through both neighbours.
    u0, u2 = omega[k - 1] - omega[k], omega[k + 1] - omega[k]
    d0, d2 = s[k - 1] - s[k], s[k + 1] - s[k]
    det = u0 * u2 * (u0 - u2)
    a, b = (d0 * u2 - d2 * u0) / det, (u0**2 * d2 - u2**2 * d0) / det
    offset = float(np.clip(-b / (2 * a), u0, u2)) if a < 0 else 0.0
    return float(omega[k] + offset)


def sea_state_from_record(
    elevation: ArrayLike,
    step: float,
    *,
    segment_duration: float | None = None,
    window: Window = "hann",
) -> SeaState:
    """Sea-state statistics of a surface-elevation record, from its Welch spectrum.

    Parameters
    ----------
    elevation : array_like, shape (m,)
        Surface elevation [m], uniformly sampled.
    step : float
        Sampling interval [s], > 0.
    segment_duration : float, optional
        Length of Welch's segments [s] (resolution 1 / segment_duration Hz); default 256 samples,
        as in :func:`rigdyn.analysis.spectral.power_spectral_density`.
    window : {'hann', 'rectangular'}, optional
        Taper of each segment.

    Returns
    -------
    SeaState
        The statistics of the estimated spectrum (see :func:`sea_state`).

    Notes
    -----
    ``scipy.signal.welch`` through :func:`rigdyn.analysis.spectral.power_spectral_density`: segments
    overlapping by half, each mean removed, density scaling, so that m0 estimates the record's
    variance. Its sampling error is that of the record's length T: for a Gaussian sea the standard
    deviation of m0 is about sqrt(2 pi integral S(w)^2 dw / T) (Hm0 half of that relatively), and
    each density value scatters by about sqrt(2 / nu) with nu ~ 1.9 times the number of segments
    (Hann, half overlap), which bounds how well Tp can be located.
    """
    if not (np.isfinite(step) and step > 0):
        raise ConfigError("step", step, "a sampling interval > 0 [s]")
    x = np.asarray(elevation, dtype=float)
    estimate = power_spectral_density(np.arange(x.size) * float(step), x, method="welch",
                                      segment_duration=segment_duration, window=window)
    return sea_state(estimate.frequency, estimate.density, units="Hz")


@dataclasses.dataclass(frozen=True)
class SeaStatePeriods:
    """Characteristic periods of a spectrum [s] (deprecated: use :class:`SeaState`).

    Parameters
    ----------
    peak : float
        Tp = 2 pi / w_peak.
    energy : float
        Te = 2 pi ``m_-1`` / m0 (the period used in wave-energy resource assessment).
    mean : float
        Tm01 = 2 pi m0 / m1.
    zero_crossing : float
        Tz = 2 pi sqrt(m0 / m2), the mean up-crossing period of a Gaussian sea.
    """

    peak: float
    energy: float
    mean: float
    zero_crossing: float


def sea_state_periods(spectrum: Spectrum) -> SeaStatePeriods:
    """Return Tp, Te, Tm01 and Tz [s] of a spectrum (deprecated: use :func:`sea_state`)."""
    warnings.warn("sea_state_periods is deprecated; use sea_state(spectrum), whose peak_period, "
                  "energy_period, mean_period and zero_crossing_period are these periods",
                  DeprecationWarning, stacklevel=2)
    state = sea_state(spectrum)
    return SeaStatePeriods(state.peak_period, state.energy_period, state.mean_period,
                           state.zero_crossing_period)
