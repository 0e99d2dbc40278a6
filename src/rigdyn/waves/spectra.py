"""Sea-wave spectra: Pierson-Moskowitz (thesis Eq. 6.11 and the two-parameter form) and JONSWAP.

All spectra are one-sided power spectral densities of the surface elevation in angular frequency,
S(w) [m^2 s/rad] for w [rad/s] > 0, so that the elevation variance is the zeroth moment
m0 = integral of S(w) dw [m^2]. Spectral moments are m_n = integral of w^n S(w) dw [m^2 (rad/s)^n];
the periods and bandwidths built from them are in :mod:`rigdyn.waves.seastate`.

Two families of forms: the thesis' one-parameter Pierson-Moskowitz spectrum (Hs alone, the peak fixed
by Hs; the default of the thesis scenarios), and the (Hs, Tp[, gamma]) forms of IEC 61400-3 and
DNV-RP-C205 (``PiersonMoskowitz.from_peak_period``, ``Jonswap.from_peak_period``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray
from scipy import integrate, special

from rigdyn.errors import ConfigError

__all__ = ["G", "Jonswap", "PiersonMoskowitz", "Spectrum", "spectral_density"]

G = 9.81
"""Gravitational acceleration [m/s^2] used by the thesis."""

_PM_ALPHA = 8.1e-3  # Phillips constant of Eq. 6.11 [1]
_PM_BETA = 0.032  # B = 0.032 (g / Hs)^2 in Eq. 6.11 [1]
# quad tolerances: relative 1e-13 keeps numerical moments and band energies near double precision.
_QUAD = {"epsabs": 0.0, "epsrel": 1e-13, "limit": 500}
# Gauss-Legendre rule of the cumulative energy: 16 nodes integrate a panel over which S changes by a
# factor of a few (the panels below) to near double precision.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)
# Panel edges of the cumulative energy, in units of the peak frequency: geometric (ratio 1.1) below
# 0.3 and above 3, uniform (the spectrum's resolution, 0.01 by default) in between, where the peak is.
_PANEL_LOW, _PANEL_HIGH, _PANEL_RATIO = 0.3, 3.0, 1.1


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

    Notes
    -----
    Moments come from adaptive quadrature (``scipy.integrate.quad``, relative 1e-13, split at
    ``tail_start``). The cumulative energy F(w) comes from 16-point Gauss-Legendre panels, vectorised
    over all the frequencies asked for at once: panels ``resolution`` w_peak wide on
    [0.3, 3] w_peak, geometric with ratio 1.1 below and above, and edges at ``tail_start`` and at
    every frequency asked for. For spectra of the w^-5 exp(-1.25 (w_p / w)^4) family this agrees
    with the adaptive quadrature to about 1e-14 relative at a small fraction of its cost; a subclass
    with features narrower than ``resolution`` w_peak sets a finer ``resolution``.
    """

    significant_height: float  # Hs [m]
    peak_frequency: float  # [rad/s]
    tail_start: float  # frequency [rad/s] above which S decays monotonically (for splitting quad)

    @property
    def resolution(self) -> float:
        """Width of the cumulative energy's panels near the peak, relative to w_peak [1]."""
        return 0.01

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

    def panel_edges(self, high: float) -> NDArray[np.float64]:
        """Edges [rad/s] of the Gauss-Legendre panels of :meth:`cumulative` on [0, high].

        Parameters
        ----------
        high : float
            Upper end [rad/s], finite and > 0.

        Returns
        -------
        ndarray
            Increasing edges from 0 to ``high``, with ``tail_start`` among them when below ``high``.
        """
        wp = self.peak_frequency
        h = self.resolution
        steps = int(math.ceil((_PANEL_HIGH - _PANEL_LOW) / h))
        below = _PANEL_LOW / _PANEL_RATIO ** np.arange(1, 48)  # down to about 4e-3 w_peak
        above = _PANEL_HIGH * _PANEL_RATIO ** np.arange(1, 1 + max(0, int(math.ceil(
            math.log(max(high / (wp * _PANEL_HIGH), 1.0)) / math.log(_PANEL_RATIO)))))
        relative = np.concatenate([below, np.linspace(_PANEL_LOW, _PANEL_HIGH, steps + 1), above])
        edges = np.concatenate([[0.0, high, self.tail_start], wp * relative])
        return np.unique(edges[edges <= high])

    def cumulative(self, omega: ArrayLike) -> NDArray[np.float64]:
        """Energy below each frequency, F(w) = integral of S from 0 to w [m^2], w in rad/s.

        All the frequencies are edges of one set of Gauss-Legendre panels (see the class notes), so
        F is consistent across them: F(w_2) - F(w_1) is the integral over [w_1, w_2].
        """
        w = _frequencies(omega)
        flat = w.ravel()
        if flat.size == 0 or flat.max() == 0:
            return np.zeros(w.shape)
        edges = np.unique(np.concatenate([self.panel_edges(float(flat.max())), flat]))
        low, high = edges[:-1], edges[1:]
        half = 0.5 * (high - low)
        nodes = (0.5 * (low + high))[:, None] + half[:, None] * _GL_NODES
        energy = np.concatenate([[0.0], np.cumsum(half * (self.density(nodes) @ _GL_WEIGHTS))])
        return energy[np.searchsorted(edges, flat)].reshape(w.shape)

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
    """Pierson-Moskowitz spectrum S(w) = A w^-5 exp(-B / w^4) [m^2 s/rad], in one of two forms.

    * Thesis Eq. 6.11 (``peak_period=None``, the default of the thesis scenarios): one parameter,
      A = 8.1e-3 g^2, B = 0.032 (g / Hs)^2 [rad^4/s^4]; the peak 0.4 sqrt(g / Hs) is fixed by Hs.
    * Two-parameter (Hs, Tp) form of IEC 61400-3 and DNV-RP-C205 (2010) Sec. 3.5.5
      (:meth:`from_peak_period`): A = (5/16) Hs^2 wp^4, B = (5/4) wp^4 with wp = 2 pi / Tp, so that
      4 sqrt(m0) = Hs exactly; ``g`` plays no part.

    Parameters
    ----------
    significant_height : float
        Hs [m], > 0.
    g : float, optional
        Gravitational acceleration [m/s^2] of the thesis form.
    peak_period : float or None, optional
        Tp [s], > 0, keyword only: the two-parameter form; None gives thesis Eq. 6.11.

    Notes
    -----
    Closed forms (substitute x = B / w^4): F(w) = A / (4 B) exp(-B / w^4);
    m_n = A / 4 B^((n - 4)/4) Gamma(1 - n/4); peak at (0.8 B)^(1/4)
    (Pierson & Moskowitz, J. Geophys. Res. 69(24), 1964).

    The two forms differ in level. At the same Hs, Eq. 6.11 has m0 = 8.1e-3 / (4 x 0.032) Hs^2
    = Hs^2 / 15.80, so its 4 sqrt(m0) = 1.00623 Hs; with the peak it implies (Tp = 2 pi / (0.4
    sqrt(g / Hs))) the two-parameter form has the same shape B and A = 8.0e-3 g^2 instead of
    8.1e-3 g^2: Eq. 6.11 carries 8.1 / 8.0 = 1.0125 times the energy (1.25 % more) at every w.
    """

    significant_height: float
    g: float = G
    peak_period: float | None = dataclasses.field(default=None, kw_only=True)

    def __post_init__(self) -> None:
        _positive("significant_height", self.significant_height)
        _positive("g", self.g)
        if self.peak_period is not None:
            _positive("peak_period", self.peak_period)

    @classmethod
    def from_peak_period(cls, significant_height: float, peak_period: float) -> PiersonMoskowitz:
        """The two-parameter form from Hs [m] and the peak period Tp [s] (IEC 61400-3, DNV-RP-C205)."""
        return cls(significant_height, peak_period=peak_period)

    @property
    def form(self) -> str:
        """``"thesis"`` (Eq. 6.11, Hs alone) or ``"two_parameter"`` (Hs and Tp)."""
        return "thesis" if self.peak_period is None else "two_parameter"

    @property
    def shape_b(self) -> float:
        """B [rad^4/s^4]: 0.032 (g / Hs)^2 (Eq. 6.11) or (5/4) (2 pi / Tp)^4 (two-parameter)."""
        if self.peak_period is None:
            return _PM_BETA * (self.g / self.significant_height) ** 2
        return 1.25 * (2 * math.pi / self.peak_period) ** 4

    @property
    def scale_a(self) -> float:
        """A [m^2 rad^4/s^5], so that S = A w^-5 exp(-B w^-4): 8.1e-3 g^2 or (5/16) Hs^2 wp^4."""
        if self.peak_period is None:
            return _PM_ALPHA * self.g**2
        return 5 / 16 * self.significant_height**2 * (2 * math.pi / self.peak_period) ** 4

    @property
    def peak_frequency(self) -> float:
        """Analytic peak [rad/s]: (0.8 B)^(1/4) = 0.4 sqrt(g / Hs) (Eq. 6.11) or 2 pi / Tp."""
        if self.peak_period is None:
            return (0.8 * self.shape_b) ** 0.25
        return 2 * math.pi / self.peak_period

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

    Notes
    -----
    With gamma = 1 and either normalisation this is the two-parameter Pierson-Moskowitz form
    (``PiersonMoskowitz.from_peak_period``). The DNV factor is a fit: with sigma = 0.07 / 0.09 its
    4 sqrt(m0) / Hs is 1 at gamma = 1, 0.9989 at gamma = 2, 1.0012 at gamma = 3.3 and 0.9912 at
    gamma = 7 (by quadrature); choose ``'exact'`` where Hm0 must equal Hs. Moments come from quadrature,
    the cumulative energy from Gauss-Legendre panels 0.01 w_p wide (or min(sigma) / 7 w_p if
    narrower) near the peak, with an edge at w_p where sigma switches.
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
        """The (Hs, Tp, gamma) form of DNV-RP-C205 from Hs [m] and the peak period Tp [s].

        ``kwargs`` are the other fields (``gamma``, ``sigma_low``, ``sigma_high``, ``normalisation``).
        """
        return cls(significant_height, 2 * math.pi / _positive("peak_period", peak_period), **kwargs)

    @property
    def tail_start(self) -> float:
        return self.peak_frequency

    @property
    def resolution(self) -> float:
        """Panel width near the peak relative to w_p [1]: 0.01, or min(sigma) / 7 if narrower."""
        return min(0.01, min(self.sigma_low, self.sigma_high) / 7)

    def density(self, omega: ArrayLike) -> NDArray[np.float64]:
        """S(w) [m^2 s/rad] at w [rad/s]; S(0) = 0."""
        w = _frequencies(omega)
        wp, hs = self.peak_frequency, self.significant_height
        sigma = np.where(w <= wp, self.sigma_low, self.sigma_high)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            pm = 5 / 16 * hs**2 * wp**4 / w**5 * np.exp(-1.25 * (wp / w) ** 4)
            peak = self.gamma ** np.exp(-((w - wp) ** 2) / (2 * sigma**2 * wp**2))
        return np.where(w > 0, self._scale * pm * peak, 0.0)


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
