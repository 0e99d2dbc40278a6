"""Periodicity of a sequence of stroboscopic (Poincaré) samples."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rigdyn.errors import ConfigError

UNCLASSIFIED = -1
"""Period reported when no period 1..max_period fits (chaotic, quasi-periodic or not settled)."""


@dataclass(frozen=True)
class Periodicity:
    """Outcome of a periodicity classification.

    Parameters
    ----------
    period : int
        Smallest period n (number of forcing periods per cycle, 1..max_period) for which the samples
        repeat within tolerance, or ``UNCLASSIFIED`` (-1).
    residual : float
        Normalised residual (dimensionless) of `period`; for an unclassified sequence, the smallest
        residual over the candidate periods. A value <= 1 means "repeats within tolerance".
    residuals : tuple of float
        Normalised residual of each candidate period n = 1..max_period (entry n - 1).
    """

    period: int
    residual: float
    residuals: tuple[float, ...]

    @property
    def is_periodic(self) -> bool:
        """True when a period 1..max_period was found."""
        return self.period != UNCLASSIFIED


def classify_period(
    samples: ArrayLike,
    *,
    max_period: int = 8,
    atol: float = 1e-6,
    rtol: float = 1e-6,
    angles: Sequence[int] = (),
) -> Periodicity:
    """Find the smallest period with which a sequence of stroboscopic samples repeats.

    Parameters
    ----------
    samples : array_like, shape (m,) or (m, d)
        Successive stroboscopic samples (sample index on axis 0, state components on axis 1), with
        the transient already removed. At least 2*max_period samples.
    max_period : int, optional
        Largest period tested, >= 1.
    atol : float, optional
        Absolute tolerance, > 0, in the unit of each component (rad for angles).
    rtol : float, optional
        Relative tolerance, >= 0.
    angles : sequence of int, optional
        Indices of angle-like components [rad], whose differences are taken modulo 2*pi.

    Returns
    -------
    Periodicity
        The period (``UNCLASSIFIED`` = -1 when none fits) and the residuals.

    Notes
    -----
    Period n fits when every sample matches the one n steps later, component by component, as in
    ``numpy.isclose``: ``|x[k+n, j] - x[k, j]| <= atol + rtol*|x[k, j]|`` for all k, j. The residual
    of n is the largest ratio of the left side to the right side. For angle components the
    difference is wrapped to [-pi, pi) and ``|x[k, j]|`` is replaced by pi, since a wrapped angle has
    no magnitude of its own. Requiring 2*max_period samples means every point of a candidate
    cycle is compared at least once. Chaotic and quasi-periodic responses, and responses with a
    period above max_period, are reported as unclassified.
    """
    x = np.asarray(samples, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    whole = isinstance(max_period, (int, np.integer)) and not isinstance(max_period, bool)
    if not whole or max_period < 1:
        raise ConfigError("max_period", max_period, "an integer >= 1")
    if x.ndim != 2 or x.shape[0] < 2 * max_period:
        allowed = f"shape (m,) or (m, d) with m >= 2*max_period = {2 * max_period}"
        raise ConfigError("samples", f"shape {x.shape}", allowed)
    if not np.all(np.isfinite(x)):
        raise ConfigError("samples", "non-finite values", "finite samples")
    if not (np.isfinite(atol) and atol > 0):
        raise ConfigError("atol", atol, "a finite number > 0")
    if not (np.isfinite(rtol) and rtol >= 0):
        raise ConfigError("rtol", rtol, "a finite number >= 0")
    is_angle = np.zeros(x.shape[1], dtype=bool)
    for j in angles:
        if not (isinstance(j, (int, np.integer)) and -x.shape[1] <= j < x.shape[1]):
            raise ConfigError("angles", list(angles), f"indices of components 0..{x.shape[1] - 1}")
        is_angle[j] = True
    # (sweeps classify thousands of times: no work without angles, and one tolerance without rtol,
    # where the largest ratio is the largest difference over atol, to the last bit)
    tolerance = atol + rtol * np.where(is_angle, np.pi, np.abs(x)) if rtol > 0 else None
    wrap = is_angle.any()
    residuals = []
    for n in range(1, max_period + 1):
        difference = np.abs(x[n:] - x[:-n])
        if wrap:
            difference[:, is_angle] = np.abs(((x[n:, is_angle] - x[:-n, is_angle]) + np.pi) % (2 * np.pi) - np.pi)
        residuals.append(float(np.max(difference / tolerance[:-n])) if rtol > 0 else float(np.max(difference)) / atol)
    fitting = [n for n, r in enumerate(residuals, start=1) if r <= 1]
    period = fitting[0] if fitting else UNCLASSIFIED
    residual = residuals[period - 1] if fitting else min(residuals)
    return Periodicity(period=period, residual=residual, residuals=tuple(residuals))
