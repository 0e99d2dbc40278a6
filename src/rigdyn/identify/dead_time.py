"""Dead time and time constant of an actuator from its command and response (thesis section 4.6, Fig. 4.16).

The thesis compares the torque requested from the frequency converter, T_c [%], with the converter's
estimate of the torque it delivers, T_hat [%], and finds T_hat about 0.40 s behind. Here the response
y is modelled as first order plus dead time (FOPDT),

    tau y'(t) + y(t) = K u(t - L) + b,    y(t[0]) = y_0,

with dead time L [s], time constant tau [s], static gain K [unit of y per unit of u] and offset b
[unit of y] (the two linear maps of Eq. 4.11 make T_hat an affine function of T_c at steady state). The
command is read as linear between its samples (held at its first value before it starts) and the
response is computed exactly for such an input over each sample step, so the model is exact for a
piecewise-linear command. The command before its first sample is not known, so the response is
fitted only from t_command[0] + L_max on (L_max the bound of the dead time, a quarter of the record
unless given), with y_0 the response there. L and tau enter nonlinearly: a grid over (L, tau), with the linear
parameters (K, b, y_0) solved by linear least squares at each node, gives the start of a nonlinear
least-squares fit of all five (:func:`rigdyn.identify.fit.fit_least_squares`), with L bounded to
[0, L_max].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike
from scipy.signal import lfilter

from rigdyn.errors import ConfigError
from rigdyn.identify.fit import FitResult, check_fit, fit_least_squares

__all__ = ["fopdt_response", "fit_dead_time", "identify_delay"]

_NAMES = ("dead_time_s", "time_constant_s", "gain", "offset", "initial_response")


def fopdt_response(t: np.ndarray, t_command: np.ndarray, command: np.ndarray, dead_time: float,
                   time_constant: float, gain: float, offset: float, initial: float) -> np.ndarray:
    """y at the uniformly spaced times ``t`` [s] of tau y' + y = K u(t - L) + b from y(t[0]) = ``initial``.

    Parameters
    ----------
    t : array (n,)
        Uniformly spaced times of the response [s].
    t_command, command : arrays (m,)
        The command's times [s] (increasing) and values (read linearly between samples, held before the
        first and after the last).
    dead_time, time_constant : float
        L >= 0 and tau > 0 [s].
    gain, offset, initial : float
        K, b and y(t[0]), in the response's unit (K per command unit).
    """
    h = t[1] - t[0]
    v = gain * np.interp(t - dead_time, t_command, command) + offset
    a = math.exp(-h / time_constant)
    ramp = 1.0 - time_constant * (1.0 - a) / h  # weight of the input's change over a step (exact, linear input)
    f = (1.0 - a) * v[:-1] + ramp * (v[1:] - v[:-1])
    y = np.empty_like(t)
    y[0] = initial
    y[1:] = lfilter([1.0], [1.0, -a], f, zi=[a * initial])[0]
    return y


def _linear_part(y, u_basis, fixed) -> tuple[np.ndarray, float]:
    """(K, b, y_0) by linear least squares given the unit responses, and the residual sum of squares."""
    basis = np.column_stack([u_basis, fixed])
    coef, _, rank, _ = np.linalg.lstsq(basis, y, rcond=None)
    rss = float(np.sum((basis @ coef - y) ** 2))
    return coef, rss if rank == 3 else math.inf


def fit_dead_time(t: ArrayLike, response: ArrayLike, t_command: ArrayLike, command: ArrayLike, *,
                  sigma: float | None = None, max_dead_time: float | None = None) -> FitResult:
    """Fit L, tau, K, b, y_0 of the first-order-plus-dead-time model to a response record.

    Parameters
    ----------
    t : array_like (n,)
        Uniformly spaced, increasing times of the response [s].
    response : array_like (n,)
        The response y (any unit).
    t_command, command : array_like (m,)
        The command's times [s] and values (any unit; they may be the response's times).
    sigma : float, optional
        Response noise [unit of y]: absolute covariance; otherwise scaled by the residual scatter.
    max_dead_time : float, optional
        Upper bound L_max of L [s] (default: a quarter of the response record). The response is fitted
        from ``t_command[0] + L_max`` on, where the delayed command is known.

    Returns
    -------
    FitResult
        ``dead_time_s`` [s], ``time_constant_s`` [s], ``gain`` [y per u], ``offset`` and
        ``initial_response`` [y].
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(response, dtype=float)
    tc = np.asarray(t_command, dtype=float)
    u = np.asarray(command, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 8:
        raise ConfigError("response", f"{y.size} samples", "at least 8 samples, one per time")
    step = np.diff(t)
    if np.any(step <= 0) or np.ptp(step) > 1e-3 * np.mean(step):
        raise ConfigError("response time", f"steps from {step.min():g} to {step.max():g} s",
                          "uniformly spaced, increasing times")
    if tc.shape != u.shape or tc.size < 2 or np.any(np.diff(tc) <= 0):
        raise ConfigError("command", f"{u.size} samples", "at least 2 samples at increasing times")
    duration = t[-1] - t[0]
    h = step.mean()
    l_max = 0.25 * duration if max_dead_time is None else float(max_dead_time)
    if not (math.isfinite(l_max) and 0 < l_max < duration):
        raise ConfigError("--max-dead-time", max_dead_time, f"a time in (0, {duration:g}) s, the record's length")
    known = t >= tc[0] + l_max - 1e-9 * h  # where u(t - L) is known for every allowed L
    if np.count_nonzero(known) < 8:
        raise ConfigError("--max-dead-time", l_max, f"a bound that leaves 8 samples after the command's start "
                                                     f"{tc[0]:g} s + the bound, in a response ending at {t[-1]:g} s")
    t, y = t[known], y[known]
    best = (math.inf, 0.0, h, None)
    zero = np.zeros_like(u)
    for tau in np.geomspace(h, max(duration / 4, 2 * h), 12):
        # the responses to the offset and to the initial value do not depend on L
        fixed = np.column_stack([fopdt_response(t, tc, zero, 0.0, tau, 0.0, 1.0, 0.0),
                                 fopdt_response(t, tc, zero, 0.0, tau, 0.0, 0.0, 1.0)])
        for lag in np.linspace(0.0, l_max, 41):
            coef, rss = _linear_part(y, fopdt_response(t, tc, u, lag, tau, 1.0, 0.0, 0.0), fixed)
            if rss < best[0]:
                best = (rss, lag, tau, coef)
    _, lag, tau, coef = best
    if coef is None:
        raise ConfigError("command", "a constant command", "a command that moves (steps or a varying signal)")
    # refine the grid's best node in L before the nonlinear fit
    fixed = np.column_stack([fopdt_response(t, tc, zero, 0.0, tau, 0.0, 1.0, 0.0),
                             fopdt_response(t, tc, zero, 0.0, tau, 0.0, 0.0, 1.0)])
    for lag_fine in np.linspace(max(lag - l_max / 40, 0.0), min(lag + l_max / 40, l_max), 21):
        c, rss = _linear_part(y, fopdt_response(t, tc, u, lag_fine, tau, 1.0, 0.0, 0.0), fixed)
        if rss < best[0]:
            best = (rss, lag_fine, tau, c)
    _, lag, tau, coef = best

    def model(tt, dead_time, time_constant, gain, offset, initial):
        return fopdt_response(tt, tc, u, dead_time, time_constant, gain, offset, initial)

    return fit_least_squares(model, t, y, [lag, tau, *coef], names=_NAMES,
                             units=("s", "s", "1", "1", "1"), sigma=sigma, absolute_sigma=sigma is not None,
                             bounds=([0.0, 1e-6 * h, -np.inf, -np.inf, -np.inf], [l_max, np.inf, np.inf, np.inf, np.inf]))


def identify_delay(records: xr.Dataset | Sequence[xr.Dataset], *, window_s=None, response_sigma: float | None = None,
                   max_dead_time: float | None = None, command: str = "command", response: str = "response"):
    """Actuator dead time and time constant from command and response records (Fig. 4.16).

    Parameters
    ----------
    records : xarray.Dataset or sequence of them
        Time series (coordinate ``time`` [s]): one with both ``command`` and ``response``, or two, the
        first with ``command`` and the second with ``response`` (each on its own times). Command and
        response in units of one quantity (both %, both N m) or of two (the gain then carries both).
    window_s : (float, float), optional
        The part of the response fitted [s].
    response_sigma : float, optional
        Response noise [SI unit of the response]: absolute covariance.
    max_dead_time : float, optional
        Upper bound of the dead time [s] (default: a quarter of the window); the response is fitted from
        the command's start plus this bound on.
    command, response : str
        Names of the two variables.

    Returns
    -------
    rigdyn.identify.result.Identification
        ``dead_time_s``, ``time_constant_s`` [s], ``gain``, ``offset``, ``initial_response``; the config is a
        ``fig4.18`` snippet with the actuator's delay (its actuator has no lag: tau is reported only).
    """
    from rigdyn.identify.records import cut_window, require
    from rigdyn.identify.result import Identification, estimate_warnings

    records = [records] if isinstance(records, xr.Dataset) else list(records)
    if len(records) == 1:
        require(records[0], {}, minimum=8, time_series=True)
        for name in (command, response):
            if name not in records[0].data_vars:
                raise ConfigError(f"{records[0].attrs.get('file', 'record')}: column {name}", "missing",
                                  f"a column '{name} [unit]' (or the command and the response in two files)")
        source_c = source_r = records[0]
    elif len(records) == 2:
        source_c, source_r = records
        for record, name in ((source_c, command), (source_r, response)):
            require(record, {}, minimum=2 if name == command else 8, time_series=True)
            if name not in record.data_vars:
                raise ConfigError(f"{record.attrs.get('file', 'record')}: column {name}", "missing",
                                  f"a column '{name} [unit]' (the first file holds the command, the second "
                                  "the response)")
    else:
        raise ConfigError("FILE", f"{len(records)} files", "one file with command and response, or two")
    cut = cut_window(source_r[[response]], window_s, 8)
    t, y = cut["time"].values, cut[response].values
    tc, u = source_c["time"].values, source_c[command].values
    if response_sigma is not None and not (math.isfinite(response_sigma) and response_sigma > 0):
        raise ConfigError("--response-sigma", response_sigma, "a standard deviation > 0")
    fit = fit_dead_time(t, y, tc, u, sigma=response_sigma, max_dead_time=max_dead_time)
    check_fit(fit, what="the dead-time fit", remedy="a window in which the command moves (--window), or a tighter "
                                                    "bound on the dead time (--max-dead-time)")
    u_unit, y_unit = source_c[command].attrs["units"], source_r[response].attrs["units"]
    gain_unit = "1" if u_unit == y_unit else f"{y_unit}/{u_unit}"
    units = ("s", "s", gain_unit, y_unit, y_unit)
    l_max = 0.25 * (t[-1] - t[0]) if max_dead_time is None else float(max_dead_time)
    t, y = t[t >= tc[0] + l_max - 1e-9 * (t[1] - t[0])], y[t >= tc[0] + l_max - 1e-9 * (t[1] - t[0])]
    warnings_ = estimate_warnings(_NAMES[:2], fit.values[:2], fit.stderr[:2],
                                  (np.array([0.0, 0.0]), np.array([l_max, np.inf])))
    warnings_ += estimate_warnings(_NAMES[2:3], fit.values[2:3], fit.stderr[2:3])
    model = y - fit.residuals
    overlay = xr.Dataset(
        {"measured": ("time", y, {"units": y_unit, "long_name": f"measured {response}"}),
         "model": ("time", model, {"units": y_unit, "long_name": "tau y' + y = K u(t - L) + b"}),
         "residual": ("time", fit.residuals, {"units": y_unit, "long_name": "measured - model"}),
         "command": ("time", np.interp(t, tc, u), {"units": u_unit, "long_name": f"{command} (not delayed)"})},
        coords={"time": ("time", t, {"units": "s", "long_name": "time"})})
    settings = {"window_s": [float(t[0]), float(t[-1])], "samples": int(t.size), "command": command,
                "response": response, "dead_time_bounds_s": [0.0, l_max], "response_sigma": response_sigma,
                "covariance": ("absolute (response_sigma)" if response_sigma is not None
                               else "scaled by the residual scatter (white noise assumed)"),
                "method": "first order plus dead time; command linear between samples; grid over (L, tau) with "
                          "(K, b, y_0) by linear least squares, then trust-region reflective least squares"}
    config = {"scenario": "fig4.18", "actuator": {"delay_s": float(fit["dead_time_s"])},
              "note": f"the scenario's actuator is a pure delay: the time constant {fit['time_constant_s']:.4g} s "
                      "has no field there"}
    return Identification(kind="delay", names=_NAMES, values=fit.values.copy(), stderr=fit.stderr.copy(),
                          covariance=fit.covariance.copy(), units=units, fit=fit, settings=settings, overlay=overlay,
                          config=config, warnings=warnings_, fits=(fit,))
