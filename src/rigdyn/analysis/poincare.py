"""Poincaré sections of a sampled trajectory: stroboscopic samples and section crossings.

Both samplers work on a trajectory already stored on a time grid (an integrator's output) and
interpolate between the stored samples rather than integrating again.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from rigdyn.errors import ConfigError

Method = Literal["linear", "cubic", "hermite"]

# Fraction of a period by which a sample time may lie outside the record and still be kept, so that
# a grid t0 + k*T computed in floating point keeps a point that falls on the record's end.
_END_SLACK = 1e-9


def _increasing_times(t: ArrayLike, field: str = "t") -> NDArray[np.float64]:
    """Return times [s] as a float array after checking they are 1-D, finite and increasing."""
    times = np.asarray(t, dtype=float)
    if times.ndim != 1 or times.size < 2:
        raise ConfigError(field, f"shape {times.shape}", "a 1-D array of at least 2 times [s]")
    if not np.all(np.isfinite(times)):
        raise ConfigError(field, "non-finite values", "finite times [s]")
    steps = np.diff(times)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        given = f"t[{i}]={times[i]!r}, t[{i + 1}]={times[i + 1]!r}"
        raise ConfigError(field, given, "strictly increasing times [s]")
    return times


def _states(x: ArrayLike, n: int, field: str = "x") -> NDArray[np.float64]:
    """Return a state array with time on axis 0 after checking it has ``n`` finite samples."""
    states = np.asarray(x, dtype=float)
    if states.ndim == 0 or states.shape[0] != n:
        raise ConfigError(field, f"shape {states.shape}", f"time on axis 0 with {n} samples")
    if not np.all(np.isfinite(states)):
        raise ConfigError(field, "non-finite values", "finite states")
    return states


def _sample_times(
    times: NDArray[np.float64], period: float, t0: float, transient: float
) -> NDArray[np.float64]:
    """Return the times t0 + k*period [s] inside the record after the transient."""
    if not (np.isfinite(period) and period > 0):
        raise ConfigError("period", period, "a finite number > 0 [s]")
    if not (np.isfinite(transient) and transient >= 0):
        raise ConfigError("transient", transient, "a finite number >= 0 [s]")
    if not np.isfinite(t0):
        raise ConfigError("t0", t0, "a finite time [s]")
    k_first = np.ceil((times[0] + transient - t0) / period - _END_SLACK)
    k_last = np.floor((times[-1] - t0) / period + _END_SLACK)
    k = np.arange(k_first, k_last + 1)
    return np.clip(t0 + k * period, times[0], times[-1])


def _interpolate(
    times: NDArray[np.float64],
    x: ArrayLike,
    dxdt: ArrayLike | None,
    at: NDArray[np.float64],
    method: Method | None,
) -> NDArray[np.float64]:
    """Interpolate states stored at ``times`` to the times ``at`` along axis 0."""
    states = _states(x, times.size)
    kind = method if method is not None else ("hermite" if dxdt is not None else "linear")
    if kind not in ("linear", "cubic", "hermite"):
        raise ConfigError("method", method, "one of 'linear', 'cubic', 'hermite', or None")
    if kind == "hermite" and dxdt is None:
        raise ConfigError("dxdt", None, "state derivatives (shape of x) with method 'hermite'")
    if kind != "hermite" and dxdt is not None:
        # Derivatives that would be silently ignored usually mean the wrong method was asked for.
        raise ConfigError("method", kind, "'hermite' or None when dxdt is given")
    from scipy import interpolate  # here: scipy.interpolate costs 40 MB to import

    if kind == "hermite":
        slopes = _states(dxdt, times.size, "dxdt")
        if slopes.shape != states.shape:
            raise ConfigError("dxdt", f"shape {slopes.shape}", f"the shape of x, {states.shape}")
        spline = interpolate.CubicHermiteSpline(times, states, slopes, axis=0)
    elif kind == "cubic":
        spline = interpolate.CubicSpline(times, states, axis=0)
    else:
        spline = interpolate.make_interp_spline(times, states, k=1, axis=0)
    return np.asarray(spline(at), dtype=float).reshape(at.size, *states.shape[1:])


def _stroboscopic_xarray(
    x: xr.DataArray | xr.Dataset,
    period: float,
    t0: float,
    transient: float,
    dxdt: xr.DataArray | xr.Dataset | None,
    method: Method | None,
) -> xr.DataArray | xr.Dataset:
    """Stroboscopic samples of every variable of ``x`` that has a ``time`` dimension."""
    if "time" not in x.dims or "time" not in x.coords:
        raise ConfigError("x", "no 'time' dimension with a coordinate", "an xarray object with one")
    if not np.issubdtype(x["time"].dtype, np.number):
        raise ConfigError("x.time", f"dtype {x['time'].dtype}", "numeric times [s]")
    times = _increasing_times(x["time"].values, "x.time")
    at = _sample_times(times, period, t0, transient)
    time = xr.Variable("time", at, attrs=x["time"].attrs)

    def sample(da: xr.DataArray, slopes: xr.DataArray | None) -> xr.DataArray:
        ordered = da.transpose("time", ...)
        values = _interpolate(
            times,
            ordered.values,
            None if slopes is None else slopes.transpose(*ordered.dims).values,
            at,
            method,
        )
        coords = {name: c for name, c in ordered.coords.items() if "time" not in c.dims}
        sampled = xr.DataArray(
            values, dims=ordered.dims, coords={**coords, "time": time}, name=da.name, attrs=da.attrs
        )
        return sampled.transpose(*da.dims)

    if isinstance(x, xr.DataArray):
        return sample(x, dxdt)
    variables = {}
    for name, da in x.data_vars.items():
        if "time" not in da.dims:
            variables[name] = da
            continue
        if dxdt is not None and name not in dxdt:
            raise ConfigError("dxdt", f"no variable {name!r}", "a Dataset with the variables of x")
        variables[name] = sample(da, None if dxdt is None else dxdt[name])
    return xr.Dataset(variables, attrs=x.attrs)


def stroboscopic(
    t: ArrayLike | None,
    x: ArrayLike | xr.DataArray | xr.Dataset,
    period: float,
    *,
    t0: float = 0.0,
    transient: float = 0.0,
    dxdt: ArrayLike | xr.DataArray | xr.Dataset | None = None,
    method: Method | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | xr.DataArray | xr.Dataset:
    """Sample a trajectory once per forcing period (stroboscopic Poincaré map).

    Parameters
    ----------
    t : array_like, shape (n,), or None
        Strictly increasing sample times [s]. None when `x` is an xarray object, whose ``time``
        coordinate [s] then gives the times.
    x : array_like, shape (n, ...), or xarray.DataArray or xarray.Dataset
        States with time on axis 0, or an xarray object with a ``time`` dimension. Variables of a
        Dataset without a ``time`` dimension are passed through unchanged.
    period : float
        Forcing period T [s], > 0.
    t0 : float, optional
        Phase offset [s]: the samples are taken at t0 + k*T for every integer k (negative included)
        that falls inside the record. A forcing phase phi [rad] corresponds to t0 = phi*T/(2*pi).
    transient : float, optional
        Duration [s], >= 0, skipped from the start of the record (samples before t[0] + transient
        are dropped).
    dxdt : array_like or xarray object, optional
        Time derivatives of `x` (same shape and type, units of x per second). When given, the
        interpolation is cubic Hermite.
    method : {'linear', 'cubic', 'hermite'}, optional
        Interpolation between stored samples: linear, cubic spline (not-a-knot) or cubic Hermite
        (needs `dxdt`). Default: 'hermite' when `dxdt` is given, else 'linear'.

    Returns
    -------
    (t_k, x_k) : tuple of ndarray
        For array input: sample times [s], shape (m,), and states, shape (m, ...). Empty (m = 0)
        when the record holds no sample time after the transient.
    sampled : xarray.DataArray or xarray.Dataset
        For xarray input: the same kind of object with ``time`` replaced by the sample times [s].

    Notes
    -----
    Stroboscopic sampling at the forcing period turns a periodically forced flow into a discrete
    map (Guckenheimer & Holmes, *Nonlinear Oscillations*, 1983, sec. 1.5): a period-n response
    gives n distinct points. The interpolation error is O(h^2) for linear and O(h^4) for cubic
    spline and cubic Hermite interpolation, h being the largest stored step. Sample times within
    1e-9*T of the record's ends are kept and moved onto the ends.
    """
    if isinstance(x, (xr.DataArray, xr.Dataset)):
        if t is not None:
            raise ConfigError("t", "an array with an xarray x", "None (times come from x.time)")
        return _stroboscopic_xarray(x, period, t0, transient, dxdt, method)
    if t is None:
        raise ConfigError("t", None, "sample times [s] when x is an array")
    times = _increasing_times(t)
    at = _sample_times(times, period, t0, transient)
    return at, _interpolate(times, x, dxdt, at, method)


def section_crossings(
    t: ArrayLike,
    x: ArrayLike,
    section: Callable[[NDArray[np.float64]], ArrayLike],
    *,
    level: float = 0.0,
    direction: int = 0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Find where a scalar function of the state crosses a level (Poincaré section).

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing sample times [s].
    x : array_like, shape (n, ...)
        States with time on axis 0.
    section : callable
        Vectorised function of the whole state array, returning one value per sample, shape (n,),
        e.g. ``lambda x: x[:, 0]`` for the first component.
    level : float, optional
        Level of the section, in the unit of `section`'s value.
    direction : {-1, 0, 1}, optional
        +1: upward crossings only (value increasing through the level), -1: downward only,
        0: both.

    Returns
    -------
    t_c : ndarray, shape (m,)
        Crossing times [s], increasing.
    x_c : ndarray, shape (m, ...)
        States at the crossings.

    Notes
    -----
    A crossing lies between two consecutive samples whose values are on opposite sides of the
    level; its time and state are found by linear interpolation between those samples (inverse
    linear interpolation, i.e. one secant step), with error O(h^2) in the step h. A sample exactly
    on the level counts as above it, so a pass through the level at a stored sample is found once,
    and a touch from below counts as an upward and a downward crossing at the same time.
    """
    times = _increasing_times(t)
    states = _states(x, times.size)
    if direction not in (-1, 0, 1):
        raise ConfigError("direction", direction, "-1 (downward), 0 (both) or 1 (upward)")
    values = np.asarray(section(states), dtype=float) - level
    if values.shape != times.shape:
        raise ConfigError("section", f"values of shape {values.shape}", f"shape {times.shape}")
    if not np.all(np.isfinite(values)):
        raise ConfigError("section", "non-finite values", "finite values")
    above = values >= 0
    upward = ~above[:-1] & above[1:]
    downward = above[:-1] & ~above[1:]
    chosen = {1: upward, -1: downward, 0: upward | downward}[direction]
    i = np.flatnonzero(chosen)
    fraction = values[i] / (values[i] - values[i + 1])
    t_c = times[i] + fraction * (times[i + 1] - times[i])
    weight = fraction.reshape(-1, *([1] * (states.ndim - 1)))
    return t_c, states[i] + weight * (states[i + 1] - states[i])
