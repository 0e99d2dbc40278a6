"""Stability chart of the delayed PI speed loop of the drill-string, simulated and from its characteristic roots.

Over a grid of actuator delays tau [s] and proportional gains k_p [N m s/rad], the 2-DOF model under
the PI loop of :class:`~rigdyn.drillstring.control.PISpeedParams` is started at steady drilling with
the bit a little fast, and the growth rate of the bit-speed deviation is measured between the two
halves of a window (RMS ratio). Drawn over it: the stability boundary of the linearised loop
(:mod:`rigdyn.drillstring.linear`), from the rightmost characteristic roots computed by Chebyshev
collocation (:mod:`rigdyn.analysis.delay_roots`), located along tau in every gain row. Where the
linearisation is stable the simulated decay rate is the rightmost root's real part; where it is
not, the deviation grows into stick-slip, whose peak-to-peak bit speed and frequency the chart shows
too. The grid points are the members of an execute job (resumable, Dask-ready).
"""

from __future__ import annotations

import json
import math

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr

from rigdyn.analysis.delay_roots import rightmost_root, stability_crossing
from rigdyn.config import Config, FieldError, TimeWindow
from rigdyn.core.system import Params, Variable
from rigdyn.drillstring import measures
from rigdyn.drillstring.control import (PISpeedParams, drill_loop, loop_initial_discrete, loop_initial_state,
                                        window_fields)
from rigdyn.drillstring.linear import pi_loop_linearisation, steady_drilling
from rigdyn.drillstring.models import STICK
from rigdyn.drillstring.presets import ACTUATOR_FLOOR
from rigdyn.execute import Axis, Execution, map_dataset, parameter_map_job
from rigdyn.integrate.solve import solve
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.drill_common import PlantConfig
from rigdyn.scenarios.registry import register

__all__ = ["DelayChart", "DelayChartConfig", "linear_chart", "run_points"]

Positive = pydantic.PositiveFloat
VARIABLES = (
    Variable("growth_rate", "1/s", "growth rate of the bit-speed deviation between the window's halves"),
    Variable("deviation_rms", "rad/s", "RMS deviation of the bit speed from the set speed over the window's second half"),
    Variable("bit_speed_range", "rad/s", "peak-to-peak bit speed over the window's second half"),
    Variable("frequency", "Hz", "dominant frequency of the bit speed over the window's second half"),
    Variable("stuck", "1", "1 if the bit stuck in the window"),
    Variable("status", "1", "integrator status of the run (0: reached its end)"),
)


class DelayChartConfig(Config):
    """The grid (delays [s] x proportional gains [N m s/rad]) and each run of the PI loop on the rig in ``plant``."""

    plant: PlantConfig = PlantConfig()
    target_speed_rad_s: Positive = 3.1  # set speed w_d of the PI loop, the steady-drilling speed
    integral_gain_nm_per_rad: float = pydantic.Field(20.0, ge=0.0)  # k_i
    proportional_gains_nms_per_rad: tuple[Positive, ...] = pydantic.Field(
        (2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 75.0, 100.0), min_length=1)  # k_p of the rows
    delays_s: tuple[float, float, float] = (0.0, 0.8, 0.025)  # first, last, step of the actuator delay
    perturbation_rad_s: Positive = 0.02  # initial bit speed above steady drilling
    floor_nm: float = ACTUATOR_FLOOR  # smallest motor torque, section 4.6
    # largest motor torque as a multiple of the steady-drilling torque: not in the thesis; it keeps the
    # unstable runs bounded (stick-slip, not a runaway) and lies far from the small deviations of the chart
    ceiling_factor: float = pydantic.Field(2.5, gt=1.0)  # largest motor torque / steady-drilling torque [1]
    duration_s: Positive = 130.0  # length of each run
    window_s: TimeWindow = (30.0, 130.0)  # growth between its halves, range and frequency over the second
    save_step_s: Positive = 0.01  # sampling of each run
    rtol: Positive = 1e-9  # relative tolerance of the event-accurate integrator
    # Chebyshev intervals of the root finder: the collocation only seeds Newton on the characteristic
    # equation, and 16 finds the same rightmost roots as 40 (to 1e-15) on this loop at a tenth of the cost
    root_nodes: int = pydantic.Field(16, ge=4)  # Chebyshev collocation intervals of the characteristic-root finder

    @pydantic.field_validator("delays_s")
    @classmethod
    def _a_grid(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        first, last, step = value
        if not (0 <= first < last and 0 < step <= last - first):
            raise FieldError((), value, "[first, last, step] with 0 <= first < last and 0 < step <= last - first [s]")
        return value

    @pydantic.model_validator(mode="after")
    def _window_in_run(self):
        self.require(self.window_s[1] <= self.duration_s, {
            "window_s": f"a window ending by duration_s = {self.duration_s} [s]",
            "duration_s": f"a duration >= the window's end {self.window_s[1]} [s]"})
        _, torque = steady_drilling(self.plant.params(), self.target_speed_rad_s)
        self.require(self.floor_nm < torque, {
            "floor_nm": f"a torque below the steady-drilling torque {torque:.6g} [N m]",
            "target_speed_rad_s": f"a speed whose steady-drilling torque exceeds floor_nm = {self.floor_nm} [N m]"})
        return self

    def delays(self) -> np.ndarray:
        """The actuator delays of the grid [s], ascending."""
        first, last, step = self.delays_s
        return np.round(np.arange(first, last + 0.5 * step, step), 9)

    def controller(self, proportional_gain: float) -> PISpeedParams:
        """The PI loop of one row, on from t = 0, with the steady-drilling torque as its open-loop torque."""
        _, torque = steady_drilling(self.plant.params(), self.target_speed_rad_s)
        return PISpeedParams(**window_fields([(0.0, math.inf)]), open_loop_torque=torque,
                             target_speed=self.target_speed_rad_s, proportional_gain=float(proportional_gain),
                             integral_gain=self.integral_gain_nm_per_rad, floor=self.floor_nm,
                             ceiling=self.ceiling_factor * torque)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the run: the rig and the first row's controller (the grid sets k_p, tau)."""
        return {"plant": self.plant.params(), "controller": self.controller(self.proportional_gains_nms_per_rad[0])}


def run_points(config: DelayChartConfig, values: dict[str, np.ndarray], members: np.ndarray,
               seed: int) -> dict[str, np.ndarray]:
    """Simulate the grid points ``members`` (delay, proportional gain in ``values``) from steady drilling."""
    plant = config.plant.params()
    state, _ = steady_drilling(plant, config.target_speed_rad_s)
    out = {v.name: np.empty(len(members)) for v in VARIABLES}
    t = np.round(np.arange(0.0, config.duration_s + 0.5 * config.save_step_s, config.save_step_s), 12)
    start, end = config.window_s
    middle = 0.5 * (start + end)
    for i, (delay, gain) in enumerate(zip(values["delay"], values["proportional_gain"])):
        controller = config.controller(gain)
        loop = drill_loop(plant, controller, delay=float(delay))
        x0 = loop_initial_state(loop, state + np.array([0.0, 0.0, config.perturbation_rad_s]))
        sol = solve(loop, x0, (0.0, float(t[-1])), save_at=t, rtol=config.rtol, atol=config.rtol * 1e-2,
                    mode0="slip", z0=loop_initial_discrete(controller), tstops=[float(delay)] if delay > 0 else [])
        ts, wb = sol.t, sol.x[:, 2]
        out["status"][i] = float(sol.status)
        deviation = wb - config.target_speed_rad_s
        first = (ts >= start) & (ts < middle)
        second = (ts >= middle) & (ts <= end)
        complete = ts[-1] >= end - 1e-9
        out["growth_rate"][i] = (math.log(_rms(deviation[second]) / _rms(deviation[first])) / (middle - start)
                                 if complete else math.nan)
        out["deviation_rms"][i] = _rms(deviation[second]) if complete else math.nan
        out["bit_speed_range"][i] = float(np.ptp(wb[second])) if complete else math.nan
        try:
            out["frequency"][i] = measures.bit_speed_frequency(ts, wb, middle, end) if complete else math.nan
        except ValueError:  # no oscillation left to measure
            out["frequency"][i] = math.nan
        out["stuck"][i] = float(np.any(sol.mode[ts >= start] == STICK))
    return out


def simulated_growth(ds: xr.Dataset) -> np.ndarray:
    """Where the simulated deviation from steady drilling grows: a positive growth rate, or an RMS over
    the window's second half above the initial offset (a run that has already grown into a limit cycle,
    whose growth rate is then about zero)."""
    offset = json.loads(ds.attrs["config"])["perturbation_rad_s"] if "config" in ds.attrs else 0.02
    return (ds["growth_rate"].values > 0) | (ds["deviation_rms"].values > offset)


def _rms(values: np.ndarray) -> float:
    return max(float(np.sqrt(np.mean(values ** 2))), 1e-300)


def linear_chart(config: DelayChartConfig) -> tuple[np.ndarray, np.ndarray, list[list[float]]]:
    """The rightmost root (real part [1/s], frequency [Hz]) on the grid, and each row's located crossings
    of the imaginary axis along the delay [s]."""
    plant, delays = config.plant.params(), config.delays()
    gains = config.proportional_gains_nms_per_rad
    real = np.empty((len(gains), delays.size))
    frequency = np.empty_like(real)
    crossings: list[list[float]] = []
    for r, gain in enumerate(gains):
        controller = config.controller(gain)
        family = lambda delay, c=controller: pi_loop_linearisation(plant, c, delay)  # noqa: E731
        for j, delay in enumerate(delays):
            root = rightmost_root(family(float(delay)), nodes=config.root_nodes)
            real[r, j], frequency[r, j] = root.real, abs(root.imag) / (2 * math.pi)
        changes = np.flatnonzero(np.diff(np.sign(real[r])) != 0)
        crossings.append([stability_crossing(family, float(delays[j]), float(delays[j + 1]), nodes=config.root_nodes,
                                             xtol=1e-10) for j in changes])
    return real, frequency, crossings


@register
class DelayChart:
    id = "map.drill_delay"
    title = "Stability chart of the delayed PI speed loop: simulated growth against the characteristic roots"
    Config = DelayChartConfig

    def quick_config(self) -> DelayChartConfig:
        return DelayChartConfig(proportional_gains_nms_per_rad=(5.0, 20.0, 50.0), delays_s=(0.0, 0.8, 0.1),
                                duration_s=90.0, window_s=(20.0, 90.0))

    def run(self, config: DelayChartConfig, *, workers: int, execution: Execution | None = None) -> xr.Dataset:
        execution = execution or Execution.local(workers)
        delay = Axis(name="delay", values=tuple(config.delays().tolist()), unit="s", long_name="actuator delay")
        gain = Axis(name="proportional_gain", values=config.proportional_gains_nms_per_rad, unit="N m s/rad",
                    long_name="proportional gain k_p")
        job = parameter_map_job("pi_delay_chart", config, delay, gain, members_per_point=1, seed=0,
                                run_members=run_points, variables=VARIABLES)
        ds = map_dataset(execution.run(job)).isel(replica=0, drop=True)
        real, frequency, crossings = linear_chart(config)
        dims = ("proportional_gain", "delay")
        ds["root_real"] = xr.Variable(dims, real, {"units": "1/s", "long_name": "real part of the rightmost root"})
        ds["root_frequency"] = xr.Variable(dims, frequency, {"units": "Hz",
                                                              "long_name": "frequency of the rightmost root"})
        width = max((len(c) for c in crossings), default=0)
        table = np.full((len(crossings), max(width, 1)), np.nan)
        for r, row in enumerate(crossings):
            table[r, :len(row)] = row
        ds["critical_delay"] = xr.Variable(("proportional_gain", "crossing"), table, {
            "units": "s", "long_name": "delays at which the rightmost root crosses the imaginary axis (NaN: none)"})
        return ds.assign_attrs(provenance(config))

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        delays = ds["delay"].values
        step = float(np.max(np.diff(delays)))
        growth, real = ds["growth_rate"].values, ds["root_real"].values
        grows = simulated_growth(ds)
        stable = (real < 0) & np.isfinite(growth)
        error = np.abs(growth - real)[stable]
        allowed = (0.1 * np.abs(real) + 2e-3)[stable]
        rows_ok = []
        for r in range(real.shape[0]):
            crossings = ds["critical_delay"].values[r]
            crossings = crossings[np.isfinite(crossings)]
            differ = grows[r] != (real[r] > 0)
            near = [bool(np.any(np.abs(crossings - d) <= step)) for d in delays[differ]]
            rows_ok.append(all(near))
        return {
            "decay_rate_matches_rightmost_root": Quantity(
                None, float(np.max(error / allowed)) if error.size else math.nan, "1", None, basis="claim",
                claim="where the linearised loop is stable, the simulated decay rate of the bit-speed deviation "
                      "equals the rightmost characteristic root's real part within 10 % + 2e-3 1/s (reproduced: "
                      "the largest error in units of that allowance)",
                ok=bool(error.size and np.all(error <= allowed))),
            "onset_within_one_step_of_boundary_rows": Quantity(
                None, float(np.mean(rows_ok)), "1", None, basis="claim",
                claim=f"in every gain row, a grid delay where the simulation (growing, or grown past the initial "
                      f"offset into a limit cycle) and the linearisation disagree on stability lies within one "
                      f"grid step ({step:g} s) of a computed crossing of the imaginary axis",
                ok=bool(all(rows_ok))),
            "stable_points_fraction": Quantity(
                None, float(np.mean(real < 0)), "1", None, basis="reported",
                explanation="share of the grid where the linearised loop is stable"),
        }

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        from matplotlib.colors import TwoSlopeNorm

        figure = matplotlib.figure.Figure(figsize=(11, 4.4), layout="constrained")
        delays, gains = ds["delay"].values, ds["proportional_gain"].values
        real = ds["root_real"].values
        limit = max(float(np.nanmax(np.abs(real))), 1e-6)
        ax = figure.add_subplot(1, 2, 1)
        mesh = ax.pcolormesh(delays, gains, real, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -limit, limit),
                             shading="nearest")
        figure.colorbar(mesh, ax=ax, label="real part of the rightmost characteristic root [1/s]")
        d, g = np.meshgrid(delays, gains)
        grows = simulated_growth(ds)
        ax.plot(d[grows], g[grows], "x", color="0.15", ms=3.5, label="simulation grows")
        self._boundary(ax, ds)
        ax.set(xlabel="actuator delay [s]", ylabel="proportional gain k_p [N m s/rad]", yscale="log",
               title="PI loop at steady drilling: linear stability and simulation")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncols=2, fontsize=8)
        ax = figure.add_subplot(1, 2, 2)
        mesh = ax.pcolormesh(delays, gains, ds["bit_speed_range"].values, cmap="viridis", shading="nearest")
        figure.colorbar(mesh, ax=ax, label="peak-to-peak bit speed [rad/s]")
        self._boundary(ax, ds)
        ax.set(xlabel="actuator delay [s]", ylabel="proportional gain k_p [N m s/rad]", yscale="log",
               title="simulated peak-to-peak bit speed, end of the window")
        return figure

    @staticmethod
    def _boundary(ax, ds: xr.Dataset) -> None:
        # markers, not a line: a row may cross twice (into and out of stability), rows do not join up
        gains = np.broadcast_to(ds["proportional_gain"].values[:, None], ds["critical_delay"].shape)
        delays = ds["critical_delay"].values
        ok = np.isfinite(delays)
        ax.plot(delays[ok], gains[ok], "o", mfc="none", mec="k", mew=1.5, ms=6,
                label="stability boundary (characteristic roots)")
