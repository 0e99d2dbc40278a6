"""Frequency discretisations of a wave spectrum: equal energy (thesis Eq. 6.12) and uniform.

A discretisation splits [w_0, w_r] into r bands [w_{k-1}, w_k] [rad/s]; component k sits at the upper
edge w_k, as in thesis Eqs. 6.12-6.14 (the last component at the cut-off w_r).
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy import optimize

from rigdyn.errors import ConfigError
from rigdyn.waves.spectra import PiersonMoskowitz, Spectrum

__all__ = ["Discretisation", "equal_energy", "uniform"]


@dataclasses.dataclass(frozen=True)
class Discretisation:
    """Band edges of a discretised spectrum.

    Parameters
    ----------
    edges : ndarray, shape (r + 1,)
        w_0 < w_1 < ... < w_r [rad/s].
    method : str
        How the edges were chosen (``"equal_energy"``, ``"uniform"``).
    """

    edges: NDArray[np.float64]
    method: str

    @property
    def frequency(self) -> NDArray[np.float64]:
        """Component frequencies w_k = upper band edges, shape (r,) [rad/s]."""
        return self.edges[1:]

    @property
    def width(self) -> NDArray[np.float64]:
        """Band widths dw_k = w_k - w_{k-1} (Eq. 6.14), shape (r,) [rad/s]."""
        return np.diff(self.edges)

    @property
    def midpoint(self) -> NDArray[np.float64]:
        """Band centres (w_{k-1} + w_k) / 2, shape (r,) [rad/s]."""
        return 0.5 * (self.edges[:-1] + self.edges[1:])

    @property
    def components(self) -> int:
        """Number of components r."""
        return self.edges.size - 1


def _check(components: int, cutoff: float, lowest: float = 0.0) -> None:
    if not (isinstance(components, (int, np.integer)) and components >= 1):
        raise ConfigError("components", components, "an integer >= 1")
    if not (np.isfinite(cutoff) and cutoff > lowest >= 0):
        raise ConfigError("cutoff", cutoff, f"a finite frequency > {lowest} rad/s")


def equal_energy(
    spectrum: Spectrum,
    components: int,
    cutoff: float,
    *,
    method: Literal["auto", "closed_form", "numeric"] = "auto",
) -> Discretisation:
    """Split [0, w_r] into r bands of equal energy (thesis Eq. 6.12).

    Parameters
    ----------
    spectrum : PiersonMoskowitz or Jonswap
        The spectrum.
    components : int
        r, the number of bands, >= 1.
    cutoff : float
        w_r [rad/s], the upper edge of the last band.
    method : {'auto', 'closed_form', 'numeric'}, optional
        Eq. 6.12 (Pierson-Moskowitz only; 'auto' picks it when it applies) or root finding on the
        spectrum's cumulative energy (any spectrum).

    Returns
    -------
    Discretisation
        Edges with w_0 = 0 and F(w_k) = (k/r) F(w_r).

    Notes
    -----
    For Pierson-Moskowitz F(w) is proportional to exp(-B/w^4), so F(w_k) = (k/r) F(w_r) solves to
    w_k = (B / (ln(r/k) + B / w_r^4))^(1/4) (Eq. 6.12; Najdecka et al., used in thesis Sec. 6.7).
    """
    _check(components, cutoff)
    closed = isinstance(spectrum, PiersonMoskowitz)
    if method not in ("auto", "closed_form", "numeric"):
        raise ConfigError("method", method, "'auto', 'closed_form' or 'numeric'")
    if method == "closed_form" and not closed:
        raise ConfigError("method", method, "'numeric' or 'auto' for a spectrum other than PM")
    k = np.arange(1, components + 1)
    if closed and method != "numeric":
        b = spectrum.shape_b
        upper = (b / (np.log(components / k) + b / cutoff**4)) ** 0.25
    else:
        total = float(spectrum.cumulative(cutoff))
        upper = np.array([_invert_cumulative(spectrum, share * total, cutoff)
                          for share in k[:-1] / components] + [cutoff])
    upper[-1] = cutoff  # ln(r/r) = 0 returns w_r up to rounding; pin it exactly
    return Discretisation(np.concatenate([[0.0], upper]), "equal_energy")


def _invert_cumulative(spectrum: Spectrum, energy: float, cutoff: float) -> float:
    """The frequency below ``cutoff`` [rad/s] with ``energy`` [m^2] below it."""
    def gap(w: float) -> float:
        return float(spectrum.cumulative(w)) - energy
    low = cutoff * 1e-3
    while gap(low) > 0:  # F rises from 0: move the bracket down until it holds less energy
        low *= 1e-1
    return optimize.brentq(gap, low, cutoff, xtol=1e-15, rtol=4 * np.finfo(float).eps)


def uniform(components: int, cutoff: float, *, lowest: float = 0.0) -> Discretisation:
    """Split [w_0, w_r] into r bands of equal width.

    Parameters
    ----------
    components : int
        r, >= 1.
    cutoff : float
        w_r [rad/s].
    lowest : float, optional
        w_0 [rad/s], >= 0 and < w_r.

    Returns
    -------
    Discretisation
        Edges w_0 + k (w_r - w_0)/r, k = 0..r.
    """
    _check(components, cutoff, lowest)
    edges = lowest + (cutoff - lowest) * np.arange(components + 1) / components
    edges[-1] = cutoff
    return Discretisation(edges, "uniform")


