"""Sea-wave spectra: Pierson-Moskowitz (thesis Eq. 6.11) and JONSWAP, with moments and periods.

All spectra are one-sided power spectral densities of the surface elevation in angular frequency,
S(w) [m^2 s/rad] for w [rad/s] > 0, so that the elevation variance is the zeroth moment
m0 = integral of S(w) dw [m^2]. Spectral moments are m_n = integral of w^n S(w) dw [m^2 (rad/s)^n].
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray
from scipy import integrate, special

from rigdyn.errors import ConfigError

__all__ = ["G", "Jonswap", "PiersonMoskowitz", "SeaStatePeriods", "Spectrum", "sea_state_periods",
           "spectral_density"]

G = 9.81
"""Gravitational acceleration [m/s^2] used by the thesis."""

_PM_ALPHA = 8.1e-3  # Phillips constant of Eq. 6.11 [1]
_PM_BETA = 0.032  # B = 0.032 (g / Hs)^2 in Eq. 6.11 [1]
# quad tolerances: relative 1e-13 keeps numerical moments and band energies near double precision.
_QUAD = {"epsabs": 0.0, "epsrel": 1e-13, "limit": 500}


def _positive(field: str, value: float) -> float:
    if not (np.isfinite(value) and value > 0):
        raise ConfigError(field, value, "a finite number > 0")
    return float(value)


def _frequencies(omega: ArrayLike) -> NDArray[np.float64]:
    w = np.asarray(omega, dtype=float)
    if np.any(~np.isfinite(w)) or np.any(w < 0):
        raise ConfigError("omega", "values < 0 or non-finite", "finite frequencies >= 0 [rad/s]")
    return w


class Spectrum:
    """Base of the spectra: moments and cumulative energy from ``density`` by quadrature.

    A subclass provides ``density(omega)`` [m^2 s/rad], ``peak_frequency`` and ``tail_start`` [rad/s]
    and ``significant_height`` [m]; it overrides ``cumulative`` and ``moment`` where closed forms exist.
    """

    significant_height: float  # Hs [m]
    peak_frequency: float  # [rad/s]
    tail_start: float  # frequency [rad/s] above which S decays monotonically (for splitting quad)

    def density(self, omega: ArrayLike) -> NDArray[np.float64]:  # pragma: no cover - abstract
        raise NotImplementedError

    def _integral(self, n: float, low: float, high: float) -> float:
        def f(w: float) -> float:
            return w**n * float(self.density(w))
        # Split at the peak so quad sees the narrow peak and the long tail separately.
        split = self.tail_start
        if high <= split or low >= split:
            return integrate.quad(f, low, high, **_QUAD)[0]
        return integrate.quad(f, low, split, **_QUAD)[0] + integrate.quad(f, split, high, **_QUAD)[0]

    def cumulative(self, omega: ArrayLike) -> NDArray[np.float64]:
        """Energy below each frequency, F(w) = integral of S from 0 to w [m^2], w in rad/s."""
        w = _frequencies(omega)
        flat = [self._integral(0, 0.0, float(x)) if x > 0 else 0.0 for x in w.ravel()]
        return np.reshape(flat, w.shape)

    def moment(self, n: float) -> float:
        """Spectral moment m_n = integral of w^n S(w) dw [m^2 (rad/s)^n], for n < 4.

        Parameters
        ----------
        n : float
            Order; the w^-5 tail makes m_n finite only for n < 4.
        """
        if not n < 4:
            raise ConfigError("n", n, "an order < 4 (the w^-5 tail makes higher moments diverge)")
        return self._integral(n, 0.0, math.inf)

    @property
    def m0(self) -> float:
        """Elevation variance m0 [m^2]."""
        return self.moment(0)

    @property
    def spectral_significant_height(self) -> float:
        """Significant height from the spectrum, Hm0 = 4 sqrt(m0) [m]."""
        return 4.0 * math.sqrt(self.m0)


@dataclasses.dataclass(frozen=True)
class PiersonMoskowitz(Spectrum):
    """Pierson-Moskowitz spectrum of thesis Eq. 6.11.

    S(w) = 8.1e-3 g^2 / w^5 exp(-B / w^4) with B = 0.032 (g / Hs)^2 [rad^4/s^4].

    Parameters
    ----------
    significant_height : float
        Hs [m], > 0.
    g : float, optional
        Gravitational acceleration [m/s^2].

    Notes
    -----
    Closed forms (substitute x = B / w^4): F(w) = 8.1e-3 g^2 / (4 B) exp(-B / w^4);
    m_n = 8.1e-3 g^2 / 4 B^((n - 4)/4) Gamma(1 - n/4); m0 = Hs^2 / 15.80; peak at (0.8 B)^(1/4)
    = 0.4 sqrt(g / Hs) (Pierson & Moskowitz, J. Geophys. Res. 69(24), 1964).
    """

    significant_height: float
    g: float = G

    def __post_init__(self) -> None:
        _positive("significant_height", self.significant_height)
        _positive("g", self.g)

    @property
    def shape_b(self) -> float:
        """B = 0.032 (g / Hs)^2 [rad^4/s^4]."""
        return _PM_BETA * (self.g / self.significant_height) ** 2

    @property
    def scale_a(self) -> float:
        """A = 8.1e-3 g^2 [m^2 rad^4/s^5], so that S = A w^-5 exp(-B w^-4)."""
        return _PM_ALPHA * self.g**2

    @property
    def peak_frequency(self) -> float:
        """Analytic peak (0.8 B)^(1/4) = 0.4 sqrt(g / Hs) [rad/s]."""
        return (0.8 * self.shape_b) ** 0.25

    @property
    def tail_start(self) -> float:
        return self.peak_frequency

    def density(self, omega: ArrayLike) -> NDArray[np.float64]:
        """S(w) [m^2 s/rad] at w [rad/s]; S(0) = 0."""
        w = _frequencies(omega)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            s = self.scale_a / w**5 * np.exp(-self.shape_b / w**4)
        return np.where(w > 0, s, 0.0)

    def cumulative(self, omega: ArrayLike) -> NDArray[np.float64]:
        """F(w) = A / (4 B) exp(-B / w^4) [m^2], the energy below w [rad/s] (closed form)."""
        w = _frequencies(omega)
        with np.errstate(divide="ignore"):
            return self.scale_a / (4 * self.shape_b) * np.exp(-self.shape_b / w**4)

    def moment(self, n: float) -> float:
        """m_n = A / 4 B^((n - 4)/4) Gamma(1 - n/4) [m^2 (rad/s)^n], n < 4 (closed form)."""
        if not n < 4:
            raise ConfigError("n", n, "an order < 4 (the w^-5 tail makes higher moments diverge)")
        return float(self.scale_a / 4 * self.shape_b ** ((n - 4) / 4) * special.gamma(1 - n / 4))


@dataclasses.dataclass(frozen=True)
class Jonswap(Spectrum):
    """JONSWAP spectrum: a Pierson-Moskowitz shape sharpened by a peak enhancement factor gamma.

    S(w) = C (5/16) Hs^2 wp^4 w^-5 exp(-5/4 (wp / w)^4) gamma^exp(-(w - wp)^2 / (2 sigma^2 wp^2)),
    sigma = sigma_low for w <= wp and sigma_high above [m^2 s/rad].

    Parameters
    ----------
    significant_height : float
        Hs [m], > 0.
    peak_frequency : float
        wp [rad/s], > 0 (peak period Tp = 2 pi / wp).
    gamma : float, optional
        Peak enhancement factor [1], >= 1; 1 gives the two-parameter Pierson-Moskowitz shape.
    sigma_low, sigma_high : float, optional
        Relative peak widths below and above wp [1].
    normalisation : {'dnv', 'exact'}, optional
        C = 1 - 0.287 ln(gamma) (DNV-RP-C205, 2010, Sec. 3.5.5: 4 sqrt(m0) close to Hs), or C chosen
        by quadrature so that 4 sqrt(m0) = Hs exactly.
    """

    significant_height: float
    peak_frequency: float
    gamma: float = 3.3
    sigma_low: float = 0.07
    sigma_high: float = 0.09
    normalisation: str = "dnv"

    def __post_init__(self) -> None:
        _positive("significant_height", self.significant_height)
        _positive("peak_frequency", self.peak_frequency)
        _positive("sigma_low", self.sigma_low)
        _positive("sigma_high", self.sigma_high)
        if not (np.isfinite(self.gamma) and self.gamma >= 1):
            raise ConfigError("gamma", self.gamma, "a finite number >= 1")
        if self.normalisation not in ("dnv", "exact"):
            raise ConfigError("normalisation", self.normalisation, "'dnv' or 'exact'")
        scale = 1.0 - 0.287 * math.log(self.gamma)
        object.__setattr__(self, "_scale", scale)
        if self.normalisation == "exact":
            target = self.significant_height**2 / 16
            object.__setattr__(self, "_scale", scale * target / self.moment(0))

    @classmethod
    def from_peak_period(cls, significant_height: float, peak_period: float, **kwargs) -> Jonswap:
        """Build from Hs [m] and the peak period Tp [s]."""
        return cls(significant_height, 2 * math.pi / _positive("peak_period", peak_period), **kwargs)

    @property
    def tail_start(self) -> float:
        return self.peak_frequency

    def density(self, omega: ArrayLike) -> NDArray[np.float64]:
        """S(w) [m^2 s/rad] at w [rad/s]; S(0) = 0."""
        w = _frequencies(omega)
        wp, hs = self.peak_frequency, self.significant_height
        sigma = np.where(w <= wp, self.sigma_low, self.sigma_high)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            pm = 5 / 16 * hs**2 * wp**4 / w**5 * np.exp(-1.25 * (wp / w) ** 4)
            peak = self.gamma ** np.exp(-((w - wp) ** 2) / (2 * sigma**2 * wp**2))
        return np.where(w > 0, self._scale * pm * peak, 0.0)


@dataclasses.dataclass(frozen=True)
class SeaStatePeriods:
    """Characteristic periods of a spectrum [s].

    Parameters
    ----------
    peak : float
        Tp = 2 pi / w_peak.
    energy : float
        Te = 2 pi m_-1 / m0 (the period used in wave-energy resource assessment).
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
    """Return Tp, Te, Tm01 and Tz [s] of a spectrum from its moments."""
    m_1, m0, m1, m2 = (spectrum.moment(n) for n in (-1, 0, 1, 2))
    two_pi = 2 * math.pi
    return SeaStatePeriods(two_pi / spectrum.peak_frequency, two_pi * m_1 / m0, two_pi * m0 / m1,
                           two_pi * math.sqrt(m0 / m2))


def spectral_density(spectrum: Spectrum, omega: ArrayLike) -> xr.DataArray:
    """The spectrum on a frequency grid as a DataArray.

    Parameters
    ----------
    spectrum : PiersonMoskowitz or Jonswap
        The spectrum.
    omega : array_like, shape (n,)
        Angular frequencies [rad/s], >= 0.

    Returns
    -------
    xarray.DataArray
        S(w) [m^2 s/rad] along ``omega`` [rad/s].
    """
    w = _frequencies(omega)
    coord = {"omega": ("omega", w, {"units": "rad/s", "long_name": "angular frequency"})}
    return xr.DataArray(spectrum.density(w), dims="omega", coords=coord, name="spectral_density",
                        attrs={"units": "m^2 s/rad", "long_name": "wave elevation spectral density",
                               "spectrum": repr(spectrum)})
