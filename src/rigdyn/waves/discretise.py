"""Frequency discretisations of a wave spectrum: equal energy (thesis Eq. 6.12) and uniform.

A discretisation splits [w_0, w_r] into r bands [w_{k-1}, w_k] [rad/s]; component k sits at the upper
edge w_k, as in thesis Eqs. 6.12-6.14 (the last component at the cut-off w_r).
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import numpy as np
from numpy.typing import NDArray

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
        Eq. 6.12 (Pierson-Moskowitz only; 'auto' picks it when it applies) or inversion of the
        spectrum's cumulative energy (any spectrum).

    Returns
    -------
    Discretisation
        Edges with w_0 = 0 and F(w_k) = (k/r) F(w_r).

    Notes
    -----
    For Pierson-Moskowitz F(w) is proportional to exp(-B/w^4), so F(w_k) = (k/r) F(w_r) solves to
    w_k = (B / (ln(r/k) + B / w_r^4))^(1/4) (Eq. 6.12; Najdecka et al., used in thesis Sec. 6.7).

    The numeric inversion tabulates F once on the edges of the spectrum's cumulative-energy panels
    (:meth:`Spectrum.panel_edges`, about 300 up to 5 w_p), starts each w_k by linear interpolation
    inside its panel and refines all of them together by Newton steps on F(w) - (k/r) F(w_r) with
    F' = S, kept inside the panel's bracket (bisection where a step would leave it), until the
    steps are below 4 machine epsilons of w_k: 100 bands of a JONSWAP spectrum take a few ms.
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
        upper = np.append(_invert_cumulative(spectrum, k[:-1] / components, cutoff), cutoff)
    upper[-1] = cutoff  # ln(r/r) = 0 returns w_r up to rounding; pin it exactly
    return Discretisation(np.concatenate([[0.0], upper]), "equal_energy")


def _invert_cumulative(
    spectrum: Spectrum, shares: NDArray[np.float64], cutoff: float
) -> NDArray[np.float64]:
    """Frequencies [rad/s] below ``cutoff`` with ``shares`` (in (0, 1)) of F(cutoff) below them."""
    grid = spectrum.panel_edges(cutoff)
    table = spectrum.cumulative(grid)
    target = shares * table[-1]
    # Bracket [grid[i], grid[i + 1]] with F(grid[i]) <= target < F(grid[i + 1]).
    i = np.clip(np.searchsorted(table, target, side="right") - 1, 0, grid.size - 2)
    low, high = grid[i], grid[i + 1]
    w = low + (target - table[i]) / (table[i + 1] - table[i]) * (high - low)
    for _ in range(100):
        gap = spectrum.cumulative(w) - target
        low, high = np.where(gap <= 0, w, low), np.where(gap > 0, w, high)
        density = spectrum.density(w)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(density > 0, w - gap / density, np.nan)
        # Newton inside the bracket, bisection where it would leave it (or S vanishes).
        new = np.where((step >= low) & (step <= high), step, 0.5 * (low + high))
        converged = np.abs(new - w) <= 4 * np.finfo(float).eps * w
        w = new
        if np.all(converged):
            return w
    raise RuntimeError("equal_energy: the inversion of the cumulative energy did not converge")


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


