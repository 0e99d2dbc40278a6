"""Per-member summaries computed inside the compiled ensemble engine, with no trajectory stored.

A study of 10^5 members over minutes of rig time cannot keep every state of every member; what it
analyses is a few numbers per member. A reducer is such a number, updated by the engine while it
integrates (``simulate_ensemble(reducers=[...])``); the result holds the summaries, not the
trajectory (unless ``save_every`` asks for one too).

Reducers read a variable (a state or an input, by name, in its SI unit) at the grid points
``t0 + n h`` with ``n`` a multiple of ``every`` inside their window ``[start, end]`` [s], the very
points a trajectory saved with ``save_every = every`` holds, so the summaries equal post-processing
of that trajectory (min and max to the bit; sums, hence mean, RMS and DFT, to rounding):

======================  ======================================================================
``Window``              minimum, maximum, mean and RMS of a variable over the window
``Last``                the last ``count`` samples (stroboscopic when ``every`` steps are a period)
``Spectrum``            amplitudes of the DFT at given angular frequencies [rad/s] of the
                        variable less its window mean, and the dominant one of them
``EventCounts``         located crossings of each guard within the window (exact times)
``ModeTimes``           time [s] spent in each mode within the window (exact, from event times)
``Custom``              a compiled kernel of one's own, ``kernel(t, x, u, z, p, mode, acc)``
======================  ======================================================================

A member that stops early (a status other than SUCCESS) is summarised over the points it reached.

Inside the engine every reducer is a row of an integer table (kind, variable, every, first and last
step, offset, size, offset of its frequencies) over one float accumulator row per member, so a new
choice of reducers runs on the same compiled code; a ``Custom`` kernel is compiled into the
system's module (once per kernel, cached on disk like the model's own kernels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numba
import numpy as np
import xarray as xr

from rigdyn.core.system import System
from rigdyn.errors import ConfigError
from rigdyn.integrate.numerics import (REDUCE_CUSTOM, REDUCE_EVENTS, REDUCE_LAST, REDUCE_MODE_TIME,
                                       REDUCE_SPECTRUM, REDUCE_WINDOW)

__all__ = ["Custom", "EventCounts", "Last", "ModeTimes", "Spectrum", "Window"]

TABLE_COLUMNS = 8  # kind, variable, every, first step, last step, offset, size, frequency offset


@numba.njit(cache=True, inline="always")
def no_reducer(t, x, u, z, p, mode, acc):
    pass


@dataclass(frozen=True)
class _Grid:
    """The engine's grid: t = t0 + n h for n = 0 ... n_steps."""

    t0: float
    h: float
    n_steps: int

    def steps(self, start: float | None, end: float | None, field: str) -> tuple[int, int]:
        """First and last step inside [start, end] [s] (the whole span where None)."""
        first = 0 if start is None else max(0, math.ceil((start - self.t0) / self.h - 1e-9))
        last = self.n_steps if end is None else min(self.n_steps, math.floor((end - self.t0) / self.h + 1e-9))
        if first > last:
            raise ConfigError(field, (start, end),
                              f"a window [start, end] inside [{self.t0}, {self.t0 + self.n_steps * self.h}] s "
                              "holding a grid point")
        return first, last


def _variable(system: System, name: str, field: str) -> tuple[int, str, str]:
    """Index of a state or input in the engine's (x, u) numbering, its unit and long name."""
    variables = list(system.states) + list(system.inputs)
    names = [v.name for v in variables]
    if name not in names:
        raise ConfigError(field, name, "a state or input: " + ", ".join(names))
    v = variables[names.index(name)]
    return names.index(name), v.unit, v.long_name or v.name


def _every(value: int, field: str) -> int:
    if isinstance(value, bool) or int(value) != value or value < 1:
        raise ConfigError(field, value, "an integer >= 1 [steps]")
    return int(value)


def _window_text(start, end) -> str:
    return f"over [{'t0' if start is None else start}, {'end' if end is None else end}] s"


@dataclass(frozen=True)
class Window:
    """Minimum, maximum, mean and RMS of ``variable`` over [start, end] [s], sampled every ``every``
    steps. Outputs ``<name>_min``, ``_max``, ``_mean``, ``_rms`` (the variable's unit)."""

    variable: str
    start: float | None = None
    end: float | None = None
    every: int = 1
    name: str | None = None

    def initial(self, system: System, grid: _Grid) -> list[float]:
        return [math.inf, -math.inf, 0.0, 0.0, 0.0]  # min, max, sum, sum of squares, count

    def row(self, system: System, grid: _Grid) -> tuple[list[int], list[float]]:
        var, _, _ = _variable(system, self.variable, "reducer.Window.variable")
        first, last = grid.steps(self.start, self.end, "reducer.Window")
        return [REDUCE_WINDOW, var, _every(self.every, "reducer.Window.every"), first, last, 0, 0, 0], []

    def finish(self, system: System, grid: _Grid, block: np.ndarray) -> dict:
        _, unit, long_name = _variable(system, self.variable, "reducer.Window.variable")
        count = block[:, 4]
        reached = count > 0
        with np.errstate(invalid="ignore", divide="ignore"):
            values = {"min": np.where(reached, block[:, 0], np.nan), "max": np.where(reached, block[:, 1], np.nan),
                      "mean": block[:, 2] / count, "rms": np.sqrt(block[:, 3] / count)}
        name = self.name or self.variable
        return {f"{name}_{k}": xr.Variable(("member",), v, {"units": unit,
                                                            "long_name": f"{k} of {long_name} "
                                                            + _window_text(self.start, self.end)})
                for k, v in values.items()}


@dataclass(frozen=True)
class Last:
    """The last ``count`` samples of ``variable`` taken every ``every`` steps in [start, end] [s],
    oldest first (NaN where a member reached fewer). Output ``<name>_last`` (member, sample)."""

    variable: str
    count: int
    every: int = 1
    start: float | None = None
    end: float | None = None
    name: str | None = None

    def initial(self, system: System, grid: _Grid) -> list[float]:
        return [0.0] + [math.nan] * self.count  # samples taken, then the ring of the last count

    def row(self, system: System, grid: _Grid) -> tuple[list[int], list[float]]:
        var, _, _ = _variable(system, self.variable, "reducer.Last.variable")
        _every(self.count, "reducer.Last.count")
        first, last = grid.steps(self.start, self.end, "reducer.Last")
        return [REDUCE_LAST, var, _every(self.every, "reducer.Last.every"), first, last, 0, self.count, 0], []

    def finish(self, system: System, grid: _Grid, block: np.ndarray) -> dict:
        _, unit, long_name = _variable(system, self.variable, "reducer.Last.variable")
        taken = block[:, 0].astype(np.int64)
        ring = block[:, 1:]
        k = np.arange(self.count)
        # sample k of the output is the (taken - count + k)-th one taken, at ring slot of that index
        index = taken[:, None] - self.count + k[None, :]
        values = np.take_along_axis(ring, np.mod(index, self.count), axis=1)
        values = np.where(index >= 0, values, np.nan)
        return {f"{self.name or self.variable}_last": xr.Variable(
            ("member", "sample"), values,
            {"units": unit, "long_name": f"last {self.count} samples of {long_name}, every {self.every} steps "
             + _window_text(self.start, self.end) + ", oldest first"})}


@dataclass(frozen=True)
class Spectrum:
    """DFT amplitudes of ``variable`` less its window mean at the angular ``frequencies`` [rad/s],
    over [start, end] [s] sampled every ``every`` steps: ``<name>_amplitude`` (member, frequency) in
    the variable's unit (``2 |X| / N``: a sinusoid's amplitude at its frequency) and
    ``<name>_dominant_frequency`` [rad/s], the frequency of the largest."""

    variable: str
    frequencies: tuple[float, ...]
    start: float | None = None
    end: float | None = None
    every: int = 1
    name: str | None = None

    def initial(self, system: System, grid: _Grid) -> list[float]:
        # count, sum, then per frequency the sums of v cos, v sin, cos and sin of w t
        return [0.0] * (2 + 4 * len(self.frequencies))

    def row(self, system: System, grid: _Grid) -> tuple[list[int], list[float]]:
        var, _, _ = _variable(system, self.variable, "reducer.Spectrum.variable")
        w = np.asarray(self.frequencies, dtype=np.float64)
        if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w) & (w > 0)):
            raise ConfigError("reducer.Spectrum.frequencies", self.frequencies, "angular frequencies > 0 [rad/s]")
        first, last = grid.steps(self.start, self.end, "reducer.Spectrum")
        return ([REDUCE_SPECTRUM, var, _every(self.every, "reducer.Spectrum.every"), first, last, 0, w.size, 0],
                w.tolist())

    def finish(self, system: System, grid: _Grid, block: np.ndarray) -> dict:
        _, unit, long_name = _variable(system, self.variable, "reducer.Spectrum.variable")
        count, mean = block[:, 0], block[:, 1]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = mean / count
            sums = block[:, 2:].reshape(len(block), -1, 4)
            re = sums[..., 0] - mean[:, None] * sums[..., 2]
            im = sums[..., 1] - mean[:, None] * sums[..., 3]
            amplitude = 2.0 * np.hypot(re, im) / count[:, None]
        w = np.asarray(self.frequencies, dtype=np.float64)
        dominant = np.where(count > 0, w[np.argmax(np.nan_to_num(amplitude, nan=-1.0), axis=1)], np.nan)
        name = self.name or self.variable
        where = _window_text(self.start, self.end)
        return {
            f"{name}_amplitude": xr.Variable(("member", f"{name}_frequency"), amplitude,
                                             {"units": unit, "long_name": f"DFT amplitude of {long_name} {where}"}),
            f"{name}_dominant_frequency": xr.Variable(("member",), dominant, {
                "units": "rad/s", "long_name": f"frequency of the largest DFT amplitude of {long_name} {where}"}),
        }

    def coords(self) -> dict:
        name = self.name or self.variable
        return {f"{name}_frequency": xr.Variable((f"{name}_frequency",), np.asarray(self.frequencies, float),
                                                 {"units": "rad/s", "long_name": "angular frequency"})}


@dataclass(frozen=True)
class EventCounts:
    """Located crossings of each guard in [start, end] [s]: ``<name>`` (member, guard)."""

    start: float | None = None
    end: float | None = None
    name: str = "event_count"

    def initial(self, system: System, grid: _Grid) -> list[float]:
        return [0.0] * len(system.guards)

    def row(self, system: System, grid: _Grid) -> tuple[list[int], list[float]]:
        first, last = grid.steps(self.start, self.end, "reducer.EventCounts")
        return [REDUCE_EVENTS, 0, 1, first, last, 0, len(system.guards), 0], []

    def finish(self, system: System, grid: _Grid, block: np.ndarray) -> dict:
        return {self.name: xr.Variable(("member", "guard"), block.astype(np.int64), {
            "units": "1", "long_name": "located crossings of each guard " + _window_text(self.start, self.end)})}


@dataclass(frozen=True)
class ModeTimes:
    """Time [s] spent in each mode in [start, end] [s], from the located event times: ``<name>``
    (member, mode)."""

    start: float | None = None
    end: float | None = None
    name: str = "mode_time"

    def initial(self, system: System, grid: _Grid) -> list[float]:
        return [grid.t0] + [0.0] * len(system.modes)  # when the current mode began, then time in each

    def row(self, system: System, grid: _Grid) -> tuple[list[int], list[float]]:
        first, last = grid.steps(self.start, self.end, "reducer.ModeTimes")
        return [REDUCE_MODE_TIME, 0, 1, first, last, 0, len(system.modes), 0], []

    def finish(self, system: System, grid: _Grid, block: np.ndarray) -> dict:
        return {self.name: xr.Variable(("member", "mode"), block[:, 1:], {
            "units": "s", "long_name": "time in each mode " + _window_text(self.start, self.end)})}


@dataclass(frozen=True)
class Custom:
    """A reducer of one's own: ``kernel(t, x, u, z, p, mode, acc)``, a numba-compiled function that
    updates the member's accumulator ``acc`` (``size`` floats, starting at ``initial_values``, default zeros) from the time
    [s], state, inputs, discrete state, parameters and mode at every sampled grid point; it allocates
    nothing (see :mod:`rigdyn.core.system`). Output ``<name>`` (member, ``name``_slot): the
    accumulators as left by the last point, in ``unit``. One Custom reducer per ensemble."""

    name: str
    kernel: Callable[..., Any]
    size: int
    initial_values: tuple[float, ...] | None = None
    every: int = 1
    start: float | None = None
    end: float | None = None
    unit: str = "1"
    long_name: str = ""

    def row(self, system: System, grid: _Grid) -> tuple[list[int], list[float]]:
        _every(self.size, "reducer.Custom.size")
        if self.initial_values is not None and len(self.initial_values) != self.size:
            raise ConfigError("reducer.Custom.initial_values", self.initial_values, f"{self.size} values (its size)")
        first, last = grid.steps(self.start, self.end, "reducer.Custom")
        return [REDUCE_CUSTOM, 0, _every(self.every, "reducer.Custom.every"), first, last, 0, self.size, 0], []

    def initial(self, system: System, grid: _Grid) -> list[float]:
        return [0.0] * self.size if self.initial_values is None else [float(v) for v in self.initial_values]

    def finish(self, system: System, grid: _Grid, block: np.ndarray) -> dict:
        return {self.name: xr.Variable(("member", f"{self.name}_slot"), block.copy(),
                                       {"units": self.unit, "long_name": self.long_name or self.name})}


Reducer = Window | Last | Spectrum | EventCounts | ModeTimes | Custom


@dataclass(frozen=True)
class Plan:
    """The reducers of one run laid out for the engine: ``table`` (rows of TABLE_COLUMNS integers),
    ``frequencies`` [rad/s], the initial accumulator rows and the Custom kernel (or ``no_reducer``)."""

    reducers: tuple
    table: np.ndarray
    frequencies: np.ndarray
    initial: np.ndarray
    custom_initial: np.ndarray
    custom_kernel: Callable[..., Any]
    spans: tuple[tuple[int, int], ...]  # each reducer's columns of the accumulator
    grid: _Grid

    def accumulators(self, members: int) -> tuple[np.ndarray, np.ndarray]:
        return (np.repeat(self.initial[None, :], members, axis=0),
                np.repeat(self.custom_initial[None, :], members, axis=0))

    def finish(self, system: System, acc: np.ndarray, custom_acc: np.ndarray) -> tuple[dict, dict]:
        """Summaries (name -> xr.Variable with dims ("member", ...)) and their coordinates."""
        out, coords = {}, {}
        for r, (a, b) in zip(self.reducers, self.spans):
            block = custom_acc if isinstance(r, Custom) else acc[:, a:b]
            found = r.finish(system, self.grid, block)
            clash = set(found) & set(out)
            if clash:
                raise ConfigError("reducer.name", sorted(clash)[0], "a name no other reducer gives")
            out |= found
            coords |= r.coords() if isinstance(r, Spectrum) else {}
        if any(isinstance(r, EventCounts) for r in self.reducers):
            coords["guard"] = xr.Variable(("guard",), [g.name for g in system.guards], {"long_name": "guard"})
        if any(isinstance(r, ModeTimes) for r in self.reducers):
            coords["mode"] = xr.Variable(("mode",), list(system.mode_names), {"long_name": "mode"})
        return out, coords


def plan(system: System, reducers, t0: float, h: float, n_steps: int) -> Plan:
    """Lay out ``reducers`` for ``system`` on the grid t0 + n h, n = 0 ... n_steps.

    Raises
    ------
    ConfigError
        For an unknown variable, an empty window, a bad ``every`` or frequency, or two Custom reducers.
    """
    reducers = tuple(reducers or ())
    grid = _Grid(float(t0), float(h), int(n_steps))
    rows, freqs, initial, spans = [], [], [], []
    custom = [r for r in reducers if isinstance(r, Custom)]
    if len(custom) > 1:
        raise ConfigError("reducers", f"{len(custom)} Custom reducers", "at most one Custom reducer")
    for r in reducers:
        if not isinstance(r, Reducer):
            raise ConfigError("reducers", type(r).__name__, ", ".join(__all__) + " (rigdyn.integrate.reducers)")
        row, w = r.row(system, grid)
        if isinstance(r, Custom):
            spans.append((0, r.size))
        else:
            values = r.initial(system, grid)
            row[5], row[7] = len(initial), len(freqs)
            spans.append((len(initial), len(initial) + len(values)))
            initial += values
        freqs += w
        rows.append(row)
    return Plan(
        reducers=reducers, table=np.array(rows, dtype=np.int64).reshape(-1, TABLE_COLUMNS),
        frequencies=np.array(freqs, dtype=np.float64), initial=np.array(initial, dtype=np.float64),
        custom_initial=np.array(custom[0].initial(system, grid) if custom else [], dtype=np.float64),
        custom_kernel=custom[0].kernel if custom else no_reducer, spans=tuple(spans), grid=grid)
