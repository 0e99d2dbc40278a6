"""Stiffness and damping of a mass-spring-damper from a recorded free decay (thesis section 5.5, Fig. 5.13).

A body of known inertia J released from a displacement oscillates as J x'' + c x' + k x = 0, i.e.

    x(t) = x_0 + exp(-sigma tau) (a cos(omega_d tau) + b sin(omega_d tau)),   tau = t - t[0],

with decay rate sigma = c / (2 J) [1/s] and damped frequency omega_d = sqrt(k/J - sigma^2) [rad/s]. The
record is fitted by least squares (:func:`rigdyn.identify.fit.fit_least_squares`) for (x_0, a, b, sigma,
omega_d), so the signal may be in any unit (a displacement sensor's volts): only times matter for k and
c. Then k = J (omega_d^2 + sigma^2) and c = 2 J sigma, with standard errors propagated to first order
from the fit's covariance and from the uncertainty of J. The same procedure identifies the snubber
ring support (10.17 kg mass, section 5.5) and the torsional stiffness of the drill-string's flexible
shaft (section 3.3.1), where J is a moment of inertia.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rigdyn.analysis.peaks import find_peaks
from rigdyn.analysis.spectral import dominant_frequency
from rigdyn.errors import ConfigError
from rigdyn.identify.fit import FitResult, fit_least_squares

__all__ = ["FreeDecayResult", "identify_free_decay"]

_UNITS = {
    "translational": ("kg", "N/m", "N s/m"),
    "torsional": ("kg m^2", "N m/rad", "N m s/rad"),
}


@dataclass(frozen=True)
class FreeDecayResult:
    """Identified stiffness and damping with their standard errors.

    Attributes
    ----------
    stiffness, stiffness_stderr : float
        k and its standard error [N/m, or N m/rad for a torsional decay].
    damping, damping_stderr : float
        c and its standard error [N s/m, or N m s/rad].
    covariance : array (2, 2)
        Covariance of (k, c).
    natural_frequency : float
        omega_n = sqrt(k / J) [rad/s].
    damping_ratio : float
        zeta = c / (2 sqrt(k J)) [1].
    inertia : float
        J used [kg or kg m^2].
    units : tuple of str
        Units of (J, k, c).
    fit : FitResult
        The underlying fit of (x_0, a, b, sigma [1/s], omega_d [rad/s]).
    """

    stiffness: float
    stiffness_stderr: float
    damping: float
    damping_stderr: float
    covariance: np.ndarray
    natural_frequency: float
    damping_ratio: float
    inertia: float
    units: tuple[str, str, str]
    fit: FitResult


def _decay(t: np.ndarray, x0: float, a: float, b: float, sigma: float, omega_d: float) -> np.ndarray:
    tau = t - t[0]
    return x0 + np.exp(-sigma * tau) * (a * np.cos(omega_d * tau) + b * np.sin(omega_d * tau))


def _start(t: np.ndarray, x: np.ndarray) -> list[float]:
    """Starting values: spectral peak for omega_d, log decrement of the peaks for sigma, then the
    linear parameters (x_0, a, b) by linear least squares given those two."""
    centred = x - np.mean(x)
    omega_d = 2 * math.pi * dominant_frequency(t, centred)
    peaks = find_peaks(t, centred, distance=0.5 * 2 * math.pi / omega_d)
    positive = peaks.value > 0
    sigma = 0.0
    if np.count_nonzero(positive) >= 2:
        slope = np.polyfit(peaks.time[positive], np.log(peaks.value[positive]), 1)[0]
        sigma = max(-slope, 0.0)
    tau = t - t[0]
    e = np.exp(-sigma * tau)
    basis = np.stack([np.ones_like(t), e * np.cos(omega_d * tau), e * np.sin(omega_d * tau)], axis=1)
    x0, a, b = np.linalg.lstsq(basis, x, rcond=None)[0]
    return [float(x0), float(a), float(b), sigma, omega_d]


def identify_free_decay(
    t: ArrayLike,
    x: ArrayLike,
    inertia: float,
    *,
    inertia_stderr: float = 0.0,
    kind: str = "translational",
    signal_unit: str = "m",
) -> FreeDecayResult:
    """Identify k and c of J x'' + c x' + k x = 0 from a free decay record.

    Parameters
    ----------
    t : array_like (n,)
        Uniformly spaced, increasing times [s] (the spectral starting value needs a uniform grid).
    x : array_like (n,)
        The recorded decay, in ``signal_unit`` (any unit: only its time structure is used).
    inertia : float
        Mass [kg] (translational) or moment of inertia [kg m^2] (torsional) of the moving body, > 0.
    inertia_stderr : float
        Standard error of ``inertia``, propagated into k and c.
    kind : {'translational', 'torsional'}
        Sets the units of the results.
    signal_unit : str
        Unit of ``x``, for the fit's amplitude parameters.

    Returns
    -------
    FreeDecayResult
        k and c with standard errors (from the residual scatter of the fit, i.e. noise that is white
        and Gaussian; correlated noise makes them optimistic).
    """
    if kind not in _UNITS:
        raise ConfigError("kind", kind, "one of " + ", ".join(_UNITS))
    if not (math.isfinite(inertia) and inertia > 0):
        raise ConfigError("inertia", inertia, "a finite number > 0 [kg or kg m^2]")
    if not (math.isfinite(inertia_stderr) and inertia_stderr >= 0):
        raise ConfigError("inertia_stderr", inertia_stderr, "a finite number >= 0")
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.shape != x.shape or t.size < 16:
        raise ConfigError("t, x", (t.shape, x.shape), "two 1-D arrays of one length >= 16")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x)) and np.all(np.diff(t) > 0)):
        raise ConfigError("t, x", "non-finite or non-increasing values", "finite x at increasing times t")
    j_unit, k_unit, c_unit = _UNITS[kind]
    fit = fit_least_squares(_decay, t, x, _start(t, x), names=("x0", "a", "b", "sigma", "omega_d"),
                            units=(signal_unit, signal_unit, signal_unit, "1/s", "rad/s"))
    sigma, omega_d = fit["sigma"], abs(fit["omega_d"])
    cov_sw = fit.covariance[3:, 3:]
    k = inertia * (omega_d ** 2 + sigma ** 2)
    c = 2 * inertia * sigma
    # first-order propagation: d(k, c)/d(sigma, omega_d, J)
    grad = np.array([[2 * inertia * sigma, 2 * inertia * omega_d, omega_d ** 2 + sigma ** 2],
                     [2 * inertia, 0.0, 2 * sigma]])
    cov_in = np.zeros((3, 3))
    cov_in[:2, :2] = cov_sw
    cov_in[2, 2] = inertia_stderr ** 2
    cov = grad @ cov_in @ grad.T
    return FreeDecayResult(
        stiffness=float(k), stiffness_stderr=float(math.sqrt(cov[0, 0])), damping=float(c),
        damping_stderr=float(math.sqrt(cov[1, 1])), covariance=cov, natural_frequency=math.sqrt(k / inertia),
        damping_ratio=c / (2 * math.sqrt(k * inertia)), inertia=float(inertia), units=(j_unit, k_unit, c_unit),
        fit=fit)
