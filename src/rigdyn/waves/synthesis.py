"""Random-phase (Shinozuka) synthesis of sea waves, thesis Eq. 6.13.

Y(t) = sum_k a_k cos(w_k t + phi_k), with phi_k ~ U[0, 2 pi) independent. Each realisation's phases
are a pure function of (seed, realisation index, component index) through rigdyn's counter-based
generator, so a realisation is the same whatever else is drawn, and compiled loops can draw them with
:func:`component_phase`. Dimensional waves are in m and s (w in rad/s); a wave scaled to a rig
(:mod:`rigdyn.waves.scaling`) uses the same code with units "1" (y = Y / l on tau = w_n t).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, Literal

import numba
import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from rigdyn.analysis.spectral import power_spectral_density
from rigdyn.core.random import member_keys, uniform
from rigdyn.errors import ConfigError
from rigdyn.waves.discretise import Discretisation
from rigdyn.waves.spectra import Spectrum

__all__ = ["PHASE_STREAM", "AmplitudeRule", "WaveComponents", "component_phase", "elevation",
           "periodogram_peak", "random_phases", "record_times", "synthesise", "wave_components"]

PHASE_STREAM = 6013
"""Stream number of the wave phases in :mod:`rigdyn.core.random` (other draws of a member must use
other streams, so that its initial state is independent of its wave)."""

AmplitudeRule = Literal["upper_edge", "midpoint", "band_energy"]


@dataclasses.dataclass(frozen=True, eq=False)
class WaveComponents:
    """Amplitudes and frequencies of a multi-sine wave (the phases belong to a realisation).

    Parameters
    ----------
    amplitude : ndarray, shape (r,)
        a_k, in ``length_unit`` (m for a sea wave, "1" for y = Y / l).
    frequency : ndarray, shape (r,)
        w_k, in rad per ``time_unit`` (rad/s; on the tau axis, "1").
    length_unit, time_unit : str, optional
        Units of the elevation and of time.
    attrs : Mapping, optional
        Provenance: spectrum, rules, target height (NetCDF-storable values).
    """

    amplitude: NDArray[np.float64]
    frequency: NDArray[np.float64]
    length_unit: str = "m"
    time_unit: str = "s"
    attrs: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        a, w = (np.ascontiguousarray(x, dtype=float) for x in (self.amplitude, self.frequency))
        if a.ndim != 1 or a.shape != w.shape or a.size == 0:
            raise ConfigError("amplitude", f"shape {a.shape} with frequency {w.shape}",
                              "two 1-D arrays of the same length >= 1")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(w)) and np.all(a >= 0)):
            raise ConfigError("amplitude", "negative or non-finite values", "finite a_k >= 0, w_k")
        object.__setattr__(self, "amplitude", a)
        object.__setattr__(self, "frequency", w)

    @property
    def components(self) -> int:
        """Number of components r."""
        return self.amplitude.size

    @property
    def variance(self) -> float:
        """Ensemble variance of the elevation, sum a_k^2 / 2 [length_unit^2]."""
        return float(np.sum(self.amplitude**2) / 2)

    @property
    def significant_height(self) -> float:
        """Realised significant height 4 sqrt(sum a_k^2 / 2) [length_unit]."""
        return 4.0 * math.sqrt(self.variance)

    @property
    def dominant_frequency(self) -> float:
        """Frequency of the largest amplitude [rad/time_unit]; near-ties (1e-9) go to the lowest."""
        near_max = np.flatnonzero(self.amplitude >= self.amplitude.max() * (1 - 1e-9))
        return float(self.frequency[near_max[np.argmin(self.frequency[near_max])]])

    def to_xarray(self) -> xr.Dataset:
        """Amplitudes and frequencies along a ``component`` dimension, with units."""
        ds = xr.Dataset(
            {"amplitude": ("component", self.amplitude,
                           {"units": self.length_unit, "long_name": "component amplitude a_k"}),
             "frequency": ("component", self.frequency,
                           {"units": _rate_unit(self.time_unit), "long_name": "component frequency w_k"})},
            coords={"component": ("component", np.arange(1, self.components + 1),
                                  {"units": "1", "long_name": "component index k"})},
            attrs=dict(self.attrs))
        return ds


def _rate_unit(time_unit: str) -> str:
    return "1" if time_unit == "1" else f"rad/{time_unit}"


def wave_components(
    spectrum: Spectrum, discretisation: Discretisation, *, amplitude_rule: AmplitudeRule = "upper_edge"
) -> WaveComponents:
    """Amplitudes of the components of a discretised spectrum (thesis Eq. 6.13).

    Parameters
    ----------
    spectrum : PiersonMoskowitz or Jonswap
        S(w) [m^2 s/rad].
    discretisation : Discretisation
        Bands [w_{k-1}, w_k] [rad/s]; the components sit at w_k.
    amplitude_rule : {'upper_edge', 'midpoint', 'band_energy'}, optional
        a_k = sqrt(2 S(w_k) dw_k) as printed in the thesis (S at the upper edge); S at the band
        centre instead; or a_k = sqrt(2 (F(w_k) - F(w_{k-1}))), which gives each component exactly the
        energy of its band, so sum a_k^2 / 2 = F(w_r).

    Returns
    -------
    WaveComponents
        a_k [m], w_k [rad/s]; attrs hold ``realised_to_nominal_hs`` = 4 sqrt(sum a_k^2/2) / Hs and
        ``realised_to_spectral_hs`` = the same over 4 sqrt(m0), plus the rules used.

    Notes
    -----
    The upper-edge rule over-weights the first band [0, w_1], whose width includes frequencies where
    S is nearly zero: for Hs = 0.95 m, w_r = 5 rad/s, r = 5 the realised height is 1.35 Hs.
    """
    w, dw = discretisation.frequency, discretisation.width
    if amplitude_rule == "upper_edge":
        energy = spectrum.density(w) * dw
    elif amplitude_rule == "midpoint":
        energy = spectrum.density(discretisation.midpoint) * dw
    elif amplitude_rule == "band_energy":
        energy = np.diff(spectrum.cumulative(discretisation.edges))
    else:
        raise ConfigError("amplitude_rule", amplitude_rule, "'upper_edge', 'midpoint' or 'band_energy'")
    amplitude = np.sqrt(2 * np.maximum(energy, 0.0))
    realised = 4.0 * math.sqrt(float(np.sum(amplitude**2)) / 2)
    attrs = {
        "spectrum": repr(spectrum),
        "discretisation": discretisation.method,
        "amplitude_rule": amplitude_rule,
        "cutoff_rad_s": float(discretisation.edges[-1]),
        "target_significant_height_m": float(spectrum.significant_height),
        "realised_significant_height_m": realised,
        "realised_to_nominal_hs": realised / spectrum.significant_height,
        "realised_to_spectral_hs": realised / spectrum.spectral_significant_height,
    }
    return WaveComponents(amplitude, w.copy(), "m", "s", attrs)


@numba.njit(cache=True)
def component_phase(key, k):
    """Phase phi_k [rad] in [0, 2 pi) of component ``k`` (0-based) of the realisation with ``key``.

    Callable inside numba; ``key`` comes from ``rigdyn.core.random.member_keys(seed, index)``.
    """
    return 2.0 * np.pi * uniform(key, PHASE_STREAM, k)


@numba.njit(cache=True)
def _phases(keys, components, out):
    for i in range(keys.shape[0]):
        for k in range(components):
            out[i, k] = component_phase(keys[i], k)


def random_phases(seed: int, realisations: int | ArrayLike, components: int) -> NDArray[np.float64]:
    """Phases of realisations, each a function of (seed, realisation index) alone.

    Parameters
    ----------
    seed : int
        Master seed.
    realisations : int or array_like of int
        How many (indices 0..n-1), or which realisation indices.
    components : int
        r, phases per realisation.

    Returns
    -------
    ndarray, shape (n, r)
        phi_k [rad] in [0, 2 pi), uniform and independent.
    """
    if not (isinstance(components, (int, np.integer)) and components >= 1):
        raise ConfigError("components", components, "an integer >= 1")
    keys = member_keys(seed, _indices(realisations))
    out = np.empty((keys.size, int(components)))
    _phases(keys, int(components), out)
    return out


def _indices(realisations: int | ArrayLike) -> NDArray[np.int64]:
    if np.isscalar(realisations):
        if not (isinstance(realisations, (int, np.integer)) and realisations >= 1):
            raise ConfigError("realisations", realisations, "an integer >= 1 or an array of indices")
        return np.arange(int(realisations))
    index = np.asarray(realisations)
    if index.ndim != 1 or index.size == 0 or index.dtype.kind not in "iu" or np.any(index < 0):
        raise ConfigError("realisations", realisations, "an integer >= 1 or an array of indices >= 0")
    return index.astype(np.int64)


def elevation(
    components: WaveComponents, phases: ArrayLike, time: ArrayLike, *, derivative: int = 0
) -> NDArray[np.float64]:
    """Evaluate the wave or its time derivative directly (one cos per component and time).

    Parameters
    ----------
    components : WaveComponents
        a_k, w_k.
    phases : array_like, shape (r,) or (n, r)
        phi_k [rad] of one or n realisations.
    time : array_like, shape (m,)
        Times [time_unit], any grid.
    derivative : {0, 1, 2}, optional
        Y, Y' or Y''.

    Returns
    -------
    ndarray, shape (m,) or (n, m)
        In length_unit / time_unit^derivative.
    """
    if derivative not in (0, 1, 2):
        raise ConfigError("derivative", derivative, "0, 1 or 2")
    phi = np.asarray(phases, dtype=float)
    t = np.asarray(time, dtype=float)
    if phi.shape[-1:] != (components.components,) or phi.ndim > 2:
        raise ConfigError("phases", f"shape {phi.shape}", f"(r,) or (n, r) with r = {components.components}")
    single = phi.ndim == 1
    phi = np.atleast_2d(phi)
    out = np.zeros((phi.shape[0], t.size))
    # d^n/dt^n cos(x) = w^n cos(x + n pi/2); loop over components to keep memory at (n, m).
    for a, w, p in zip(components.amplitude * components.frequency**derivative, components.frequency,
                       phi.T):
        out += a * np.cos(p[:, None] + w * t[None, :] + derivative * np.pi / 2)
    return out[0] if single else out


def record_times(duration: float, step: float, *, include_endpoint: bool = True) -> NDArray[np.float64]:
    """Uniform times k * step [time unit] from 0 to ``duration``.

    Parameters
    ----------
    duration, step : float
        Record length and sampling interval, > 0.
    include_endpoint : bool, optional
        Include t = duration (MATLAB's ``0:step:duration``, round(duration/step) + 1 samples) or stop
        one step before it.
    """
    if not (np.isfinite(step) and step > 0 and np.isfinite(duration) and duration >= step):
        raise ConfigError("step", step, f"a number in (0, duration = {duration}]")
    n = int(round(duration / step)) + (1 if include_endpoint else 0)
    return np.arange(n) * step


def synthesise(
    components: WaveComponents, time: ArrayLike, *, seed: int, realisations: int | ArrayLike = 1
) -> xr.Dataset:
    """Realisations of the wave and its first two derivatives on a time grid.

    Parameters
    ----------
    components : WaveComponents
        a_k, w_k.
    time : array_like, shape (m,)
        Times [time_unit].
    seed : int
        Master seed of the phases.
    realisations : int or array_like of int, optional
        How many, or which indices (see :func:`random_phases`).

    Returns
    -------
    xarray.Dataset
        ``elevation``, ``elevation_velocity``, ``elevation_acceleration`` (realisation, time);
        ``phase`` (realisation, component); ``amplitude``, ``frequency`` (component); units on all.
    """
    index = _indices(realisations)
    phases = random_phases(seed, index, components.components)
    t = np.asarray(time, dtype=float)
    length, tu = components.length_unit, components.time_unit
    per = {0: length, 1: length if tu == "1" else f"{length}/{tu}",
           2: length if tu == "1" else f"{length}/{tu}^2"}
    names = {0: ("elevation", "wave elevation"), 1: ("elevation_velocity", "wave elevation rate"),
             2: ("elevation_acceleration", "wave elevation acceleration")}
    ds = components.to_xarray()
    for d, (name, long_name) in names.items():
        ds[name] = (("realisation", "time"), elevation(components, phases, t, derivative=d),
                    {"units": per[d], "long_name": long_name})
    ds["phase"] = (("realisation", "component"), phases, {"units": "rad", "long_name": "phase phi_k"})
    time_name = "time" if tu == "s" else "non-dimensional time tau"
    index_attrs = {"units": "1", "long_name": "realisation index"}
    ds = ds.assign_coords(time=("time", t, {"units": tu, "long_name": time_name}),
                          realisation=("realisation", index, index_attrs))
    ds.attrs["seed"] = int(seed) if -(2**63) <= int(seed) < 2**63 else str(int(seed))
    ds.attrs["phase_stream"] = PHASE_STREAM
    return ds


def periodogram_peak(
    time: ArrayLike, values: ArrayLike, *, window: Literal["rectangular", "hann"] = "rectangular"
) -> float:
    """Angular frequency of the largest bin of a record's periodogram, no interpolation.

    Parameters
    ----------
    time : array_like, shape (m,)
        Uniform times [s] (or tau).
    values : array_like, shape (m,)
        The record.
    window : {'rectangular', 'hann'}, optional
        Taper (MATLAB's ``periodogram`` default is rectangular).

    Returns
    -------
    float
        2 pi f_peak [rad/s] (or rad per unit of tau): the bin 2 pi k / (m dt) that holds the most power.
    """
    spectrum = power_spectral_density(time, values, method="periodogram", window=window)
    return float(2 * np.pi * spectrum.frequency[np.argmax(spectrum.density)])
