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


# ---- the free-decay identification of `rigdyn fit free-decay` -----------------------------------------

_SCENARIO_FIELDS = {  # where a torsional decay's k, c and J go in a scenario's config
    "fig4.8": ("plant", "string_stiffness_nm_per_rad", "string_damping_nms_per_rad", "bha_inertia_kgm2"),
    "fig4.3": (None, "string_stiffness_nm_per_rad", "string_damping_nms_per_rad", "bha_inertia_kgm2"),
}


def identify_free_decay_record(record, *, inertia: float | None = None, mass: float | None = None,
                               inertia_stderr: float = 0.0, signal: str | None = None, window_s=None,
                               scenario: str = "fig4.8"):
    """Natural frequency, damping ratio, k and c from a recorded free decay (Figs 3.15, 5.13).

    Parameters
    ----------
    record : xarray.Dataset
        A time series (coordinate ``time`` [s], uniformly sampled) with one signal: a displacement, an
        angle, a speed or a sensor voltage (only its time structure is used).
    inertia, mass : float
        Exactly one: the moment of inertia [kg m^2] of a torsional decay (the BHA on the shaft, Fig.
        3.15) or the mass [kg] of a translational one (the snubber ring, Fig. 5.13).
    inertia_stderr : float
        Standard error of the inertia or mass, propagated into k and c.
    signal : str, optional
        The record's variable to fit (needed when it has several).
    window_s : (float, float), optional
        The part of the record fitted [s]: from the release to where the decay sinks into the noise.
    scenario : {'fig4.8', 'fig4.3'}
        The scenario of the snippet of a torsional decay (the string's k, c and the BHA inertia).

    Returns
    -------
    rigdyn.identify.result.Identification
        ``natural_frequency_rad_s`` [rad/s], ``damping_ratio`` [1], the stiffness [N m/rad or N/m] and
        damping [N m s/rad or N s/m], with the covariance propagated to first order from the fitted decay
        rate and damped frequency (and the inertia's error).
    """
    import xarray as xr

    from rigdyn.identify.fit import check_fit
    from rigdyn.identify.records import cut_window, require
    from rigdyn.identify.result import Identification, estimate_warnings

    if (inertia is None) == (mass is None):
        raise ConfigError("--inertia/--mass", "both" if inertia is not None else "neither",
                          "exactly one: --inertia [kg m^2] for a torsional decay or --mass [kg] for a translational one")
    kind = "torsional" if inertia is not None else "translational"
    body = float(inertia if inertia is not None else mass)
    name = record.attrs.get("file", "record")
    signals = [str(v) for v in record.data_vars]
    if signal is None:
        if len(signals) != 1:
            raise ConfigError("--signal", "not given", f"the variable to fit, one of {', '.join(signals) or 'none'}")
        signal = signals[0]
    if signal not in signals:
        raise ConfigError("--signal", signal, f"a variable of {name}: {', '.join(signals)}")
    require(record, {}, minimum=16, time_series=True)
    if kind == "torsional" and scenario not in _SCENARIO_FIELDS:
        raise ConfigError("--scenario", scenario, f"one of {', '.join(_SCENARIO_FIELDS)}")
    record = cut_window(record, window_s, 16)
    t = record["time"].values
    x = record[signal].values
    step = np.diff(t)
    if np.ptp(step) > 1e-3 * np.mean(step):
        raise ConfigError(f"{name}: column time", f"steps from {step.min():g} to {step.max():g} s",
                          "a uniformly sampled record (the spectral start value needs a uniform grid)")
    unit = record[signal].attrs["units"]
    try:
        result = identify_free_decay(t, x, body, inertia_stderr=inertia_stderr, kind=kind, signal_unit=unit)
    except np.linalg.LinAlgError:
        raise ConfigError(f"{name}: column {signal}", "no oscillation", "a decaying oscillation") from None
    fit = check_fit(result.fit, what="the free-decay fit",
                    remedy="a window from the release to where the decay sinks into the noise (--window)")
    sigma, omega_d = fit["sigma"], abs(fit["omega_d"])
    omega_n = math.hypot(omega_d, sigma)
    zeta = sigma / omega_n
    k, c = result.stiffness, result.damping
    # first-order propagation of (sigma, omega_d, J) into (omega_n, zeta, k, c)
    grad = np.array([[sigma / omega_n, omega_d / omega_n, 0.0],
                     [omega_d ** 2 / omega_n ** 3, -sigma * omega_d / omega_n ** 3, 0.0],
                     [2 * body * sigma, 2 * body * omega_d, omega_n ** 2],
                     [2 * body, 0.0, 2 * sigma]])
    cov_in = np.zeros((3, 3))
    cov_in[:2, :2] = fit.covariance[3:, 3:]
    cov_in[2, 2] = inertia_stderr ** 2
    covariance = grad @ cov_in @ grad.T
    j_unit, k_unit, c_unit = result.units
    prefix = "string_" if kind == "torsional" else ""
    names = ("natural_frequency_rad_s", "damping_ratio",
             f"{prefix}stiffness_{'nm_per_rad' if kind == 'torsional' else 'n_per_m'}",
             f"{prefix}damping_{'nms_per_rad' if kind == 'torsional' else 'ns_per_m'}")
    values = np.array([omega_n, zeta, k, c])
    stderr = np.sqrt(np.diag(covariance))
    warnings_ = list(estimate_warnings(names, values, stderr))
    if sigma <= 0:
        warnings_.append(f"the record does not decay (decay rate {sigma:.3g} 1/s): not a free decay of a damped body")
    model = x - fit.residuals
    overlay = xr.Dataset(
        {"measured": ("time", x, {"units": unit, "long_name": f"measured {signal}"}),
         "model": ("time", model, {"units": unit, "long_name": "x0 + exp(-sigma t) (a cos w_d t + b sin w_d t)"}),
         "residual": ("time", fit.residuals, {"units": unit, "long_name": "measured - model"})},
        coords={"time": ("time", t, {"units": "s", "long_name": "time"})})
    settings = {"window_s": [float(t[0]), float(t[-1])], "samples": int(t.size), "signal": signal, "kind": kind,
                ("inertia_kgm2" if kind == "torsional" else "mass_kg"): body, "inertia_stderr": inertia_stderr,
                "decay_rate_per_s": sigma, "decay_rate_stderr": fit.error("sigma"),
                "damped_frequency_rad_s": omega_d, "damped_frequency_stderr": fit.error("omega_d"),
                "natural_frequency_hz": omega_n / (2 * math.pi),
                "covariance": "scaled by the residual scatter (white noise assumed)",
                "method": "least squares of x0 + exp(-sigma t)(a cos w_d t + b sin w_d t); k = J (w_d^2 + sigma^2), "
                          "c = 2 J sigma"}
    if kind == "torsional":
        table, k_field, c_field, j_field = _SCENARIO_FIELDS[scenario]
        fields = {k_field: float(k), c_field: float(c), j_field: body}
        config = {"scenario": scenario, **({table: fields} if table else fields)}
    else:
        config = {"note": "no scenario takes a translational support's k and c as config fields (the rotor "
                          "scenarios use Table 5.2)", "stiffness_n_per_m": float(k), "damping_ns_per_m": float(c)}
    return Identification(kind="free-decay", names=names, values=values, stderr=stderr, covariance=covariance,
                          units=("rad/s", "1", k_unit, c_unit), fit=fit, settings=settings, overlay=overlay,
                          config=config, warnings=tuple(warnings_), fits=(fit,))
