"""Stability charts of the delayed drill-string loops, simulated and from their characteristic roots.

Over a grid of actuator delays tau [s] and controller gains, the 2-DOF model under a top-drive
controller is started at steady drilling with the bit a little fast, and the growth rate of the speed
deviation (top and bit speed from the set speed: a fast top-drive mode barely reaches the bit) is
measured between the two halves of a window (RMS ratio). Three loops, each a
chart: the PI speed loop over k_p [N m s/rad], the soft-torque loop over its k_p, and the sliding-mode
law over its surface gain lambda [1/s] (all of :mod:`rigdyn.drillstring.control`). For the two linear
loops the chart carries the stability boundary of the linearised loop (:mod:`rigdyn.drillstring.linear`),
from the rightmost characteristic roots computed by Chebyshev collocation
(:mod:`rigdyn.analysis.delay_roots`), located along tau in every gain row: where it is stable the
simulated decay rate is the rightmost root's real part; where not, the deviation grows into
stick-slip or a limit cycle, whose peak-to-peak bit speed and frequency the charts show. The sliding
mode law has no linearisation: its chart is the simulation alone. The grid points are the members of
execute jobs (resumable, Dask-ready).
"""

from __future__ import annotations

import json
import math
from typing import Literal

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr

from rigdyn.analysis.delay_roots import rightmost_root, stability_crossing
from rigdyn.config import Config, FieldError, TimeWindow, distinct
from rigdyn.core.system import Params, Variable
from rigdyn.drillstring import measures
from rigdyn.drillstring.control import (PISpeedParams, SoftTorqueParams, TopDriveParams, drill_loop,
                                        loop_initial_discrete, loop_initial_state, window_fields)
from rigdyn.drillstring.linear import loop_linearisation, steady_drilling
from rigdyn.drillstring.models import STICK
from rigdyn.drillstring.presets import ACTUATOR_FLOOR
from rigdyn.execute import Axis, Execution, map_dataset, parameter_map_job
from rigdyn.integrate.solve import solve
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.drill_common import ActuatorConfig, PlantConfig, SlidingModeConfig
from rigdyn.scenarios.drill_control_comparison import SoftTorqueConfig
from rigdyn.scenarios.registry import register

__all__ = ["LAWS", "DelayChart", "DelayChartConfig", "linear_chart", "run_points"]

Positive = pydantic.PositiveFloat
Law = Literal["pi", "soft_torque", "sliding_mode"]
LAWS: tuple[Law, ...] = ("pi", "soft_torque", "sliding_mode")
LINEARISED = ("pi", "soft_torque")  # the loops with a linearisation (the sliding mode law switches)
GAINS = {"pi": ("proportional gain k_p of the PI loop", "N m s/rad"),
         "soft_torque": ("proportional gain k_p of the soft-torque loop", "N m s/rad"),
         "sliding_mode": ("sliding-surface gain lambda", "1/s")}
SYMBOLS = {"pi": "k_p", "soft_torque": "k_p", "sliding_mode": "lambda"}  # axis labels
TITLES = {"pi": "PI speed loop", "soft_torque": "soft-torque loop", "sliding_mode": "sliding-mode law"}
VARIABLES = (
    Variable("growth_rate", "1/s", "growth rate of the speed deviation (top and bit) between the window's halves"),
    Variable("deviation_rms", "rad/s", "RMS deviation of the top and bit speeds from the set speed, window's second half"),
    Variable("bit_speed_range", "rad/s", "peak-to-peak bit speed over the window's second half"),
    Variable("frequency", "Hz", "dominant frequency of the bit speed over the window's second half"),
    Variable("stuck", "1", "1 if the bit stuck in the window"),
    Variable("status", "1", "integrator status of the run (0: reached its end)"),
)


class DelayChartConfig(Config):
    """The charts (delays [s] x gains) of the loops in ``laws`` on the rig in ``plant``, and each run."""

    plant: PlantConfig = PlantConfig()
    laws: tuple[Law, ...] = pydantic.Field(LAWS, min_length=1)  # the loops charted
    target_speed_rad_s: Positive = 3.1  # set speed w_d of every loop, the steady-drilling speed
    integral_gain_nm_per_rad: float = pydantic.Field(20.0, ge=0.0)  # k_i of the PI loop
    proportional_gains_nms_per_rad: tuple[Positive, ...] = pydantic.Field(
        (2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 50.0, 75.0, 100.0), min_length=1)  # k_p of the PI rows
    soft_torque_gains_nms_per_rad: tuple[Positive, ...] = pydantic.Field(
        (5.0, 10.0, 20.0, 50.0, 100.0, 200.0), min_length=1)  # k_p of the soft-torque rows
    surface_gains_per_s: tuple[Positive, ...] = pydantic.Field(
        (0.2, 0.4, 0.8, 1.2, 1.6, 2.4), min_length=1)  # lambda of the sliding-mode rows
    soft_torque: SoftTorqueConfig = SoftTorqueConfig()  # the soft-torque loop's other settings
    sliding_mode: SlidingModeConfig = SlidingModeConfig()  # the sliding-mode law's estimates and bounds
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
    # equation, and 16 finds the same rightmost roots as 40 (to 1e-15) on these loops at a tenth of the cost
    root_nodes: int = pydantic.Field(16, ge=4)  # Chebyshev collocation intervals of the characteristic-root finder

    @pydantic.field_validator("delays_s")
    @classmethod
    def _a_grid(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        first, last, step = value
        if not (0 <= first < last and 0 < step <= last - first):
            raise FieldError((), value, "[first, last, step] with 0 <= first < last and 0 < step <= last - first [s]")
        return value

    @pydantic.field_validator("laws")
    @classmethod
    def _distinct(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        return distinct(value, "a loop: pi, soft_torque or sliding_mode")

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

    def notices(self) -> list[str]:
        """Settings of the nested loop tables that the charts replace (see :meth:`Config.notices`)."""
        out = []
        replaced = {("soft_torque", "proportional_gain"): "soft_torque_gains_nms_per_rad",
                    ("sliding_mode", "surface_gain_per_s"): "surface_gains_per_s",
                    ("sliding_mode", "target_speed_rad_s"): "target_speed_rad_s",
                    ("sliding_mode", "open_loop_torque_nm"): "the steady-drilling torque"}
        for (table, name), by in replaced.items():
            value = getattr(getattr(self, table), name)
            if value != type(getattr(self, table)).model_fields[name].default:
                out.append(f"{table}.{name}: {value} has no effect: the chart sets it from {by}")
        return out

    def delays(self) -> np.ndarray:
        """The actuator delays of the grid [s], ascending."""
        first, last, step = self.delays_s
        return np.round(np.arange(first, last + 0.5 * step, step), 9)

    def gains(self, law: str) -> tuple[float, ...]:
        """The gains of ``law``'s rows (see :data:`GAINS` for what and in which unit)."""
        return {"pi": self.proportional_gains_nms_per_rad, "soft_torque": self.soft_torque_gains_nms_per_rad,
                "sliding_mode": self.surface_gains_per_s}[law]

    def controller(self, law: str, gain: float) -> TopDriveParams:
        """The loop of one row, on from t = 0, with the steady-drilling torque as its open-loop torque."""
        _, torque = steady_drilling(self.plant.params(), self.target_speed_rad_s)
        common = dict(**window_fields([(0.0, math.inf)]), open_loop_torque=torque, target_speed=self.target_speed_rad_s,
                      floor=self.floor_nm, ceiling=self.ceiling_factor * torque)
        if law == "pi":
            return PISpeedParams(**common, proportional_gain=float(gain), integral_gain=self.integral_gain_nm_per_rad)
        if law == "soft_torque":
            return SoftTorqueParams(**common, **(self.soft_torque.gains() | {"proportional_gain": float(gain)}))
        actuator = ActuatorConfig(floor_nm=self.floor_nm, ceiling_nm=self.ceiling_factor * torque)
        return self.sliding_mode.params([(0.0, None)], actuator).replace(
            open_loop_torque=torque, target_speed=self.target_speed_rad_s, surface_gain=float(gain))

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the run: the rig and each loop at its first row (the grid sets gain, tau)."""
        return {"plant": self.plant.params(), **{law: self.controller(law, self.gains(law)[0]) for law in LAWS}}


def run_points(config: DelayChartConfig, values: dict[str, np.ndarray], members: np.ndarray,
               seed: int) -> dict[str, np.ndarray]:
    """Simulate the grid points ``members`` (delay and the gain ``gain_<law>`` in ``values``) from steady drilling."""
    (key,) = [k for k in values if k.startswith("gain_")]
    law = key.removeprefix("gain_")
    plant = config.plant.params()
    state, _ = steady_drilling(plant, config.target_speed_rad_s)
    out = {v.name: np.empty(len(members)) for v in VARIABLES}
    t = np.round(np.arange(0.0, config.duration_s + 0.5 * config.save_step_s, config.save_step_s), 12)
    start, end = config.window_s
    middle = 0.5 * (start + end)
    for i, (delay, gain) in enumerate(zip(values["delay"], values[key])):
        controller = config.controller(law, gain)
        loop = drill_loop(plant, controller, delay=float(delay))
        x0 = loop_initial_state(loop, state + np.array([0.0, 0.0, config.perturbation_rad_s]))
        sol = solve(loop, x0, (0.0, float(t[-1])), save_at=t, rtol=config.rtol, atol=config.rtol * 1e-2,
                    mode0="slip", z0=loop_initial_discrete(controller), tstops=[float(delay)] if delay > 0 else [])
        ts, wb = sol.t, sol.x[:, 2]
        out["status"][i] = float(sol.status)
        # top and bit speed together: a top-drive mode (fast, stiff loops) barely reaches the bit
        deviation = np.hypot(sol.x[:, 0] - config.target_speed_rad_s, wb - config.target_speed_rad_s)
        complete = ts[-1] >= end - 1e-9
        out["growth_rate"][i], out["deviation_rms"][i] = (measures.deviation_growth(ts, deviation, start, end)
                                                          if complete else (math.nan, math.nan))
        out["bit_speed_range"][i] = measures.peak_to_peak(ts, wb, middle, end) if complete else math.nan
        try:
            out["frequency"][i] = measures.bit_speed_frequency(ts, wb, middle, end) if complete else math.nan
        except ValueError:  # no oscillation left to measure
            out["frequency"][i] = math.nan
        out["stuck"][i] = float(np.any(sol.mode[ts >= start] == STICK))
    return out


SETTLING_RATE = 1e-3  # [1/s]: a deviation decaying faster than this is returning to steady drilling
LIMIT_CYCLE_RMS = 5.0  # [offsets]: a deviation this many initial offsets large is a grown oscillation


def simulated_growth(ds: xr.Dataset, law: str) -> np.ndarray:
    """Where the simulated run under ``law`` does not return to steady drilling: its speed deviation
    does not decay faster than :data:`SETTLING_RATE`, or it has grown past :data:`LIMIT_CYCLE_RMS` initial
    offsets into a limit cycle (whose RMS then stays put), or the run did not reach its end."""
    offset = json.loads(ds.attrs["config"])["perturbation_rad_s"] if "config" in ds.attrs else 0.02
    growth, rms = ds[f"growth_rate_{law}"].values, ds[f"deviation_rms_{law}"].values
    settles = (growth < -SETTLING_RATE) & (rms < LIMIT_CYCLE_RMS * offset) | (rms < 1e-9)
    return ~settles | (ds[f"status_{law}"].values != 0)


def linear_chart(config: DelayChartConfig, law: str) -> tuple[np.ndarray, np.ndarray, list[list[float]]]:
    """The rightmost root of ``law``'s linearised loop (real part [1/s], frequency [Hz]) on the grid, and
    each row's located crossings of the imaginary axis along the delay [s]."""
    plant, delays = config.plant.params(), config.delays()
    gains = config.gains(law)
    real = np.empty((len(gains), delays.size))
    frequency = np.empty_like(real)
    crossings: list[list[float]] = []
    for r, gain in enumerate(gains):
        controller = config.controller(law, gain)
        family = lambda delay, c=controller: loop_linearisation(plant, c, delay)  # noqa: E731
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
    title = "Stability charts of the delayed drill-string loops: simulated growth against the characteristic roots"
    Config = DelayChartConfig

    def quick_config(self) -> DelayChartConfig:
        return DelayChartConfig(proportional_gains_nms_per_rad=(5.0, 20.0, 50.0), soft_torque_gains_nms_per_rad=(
            10.0, 100.0), surface_gains_per_s=(0.4, 1.2), delays_s=(0.0, 0.8, 0.1), duration_s=90.0,
            window_s=(20.0, 90.0))

    def run(self, config: DelayChartConfig, *, workers: int, execution: Execution | None = None) -> xr.Dataset:
        execution = execution or Execution.local(workers)
        delay = Axis(name="delay", values=tuple(config.delays().tolist()), unit="s", long_name="actuator delay")
        parts = []
        for law in config.laws:
            long_name, unit = GAINS[law]
            gain = Axis(name=f"gain_{law}", values=config.gains(law), unit=unit, long_name=long_name)
            job = parameter_map_job(f"delay_chart_{law}", config, delay, gain, members_per_point=1, seed=0,
                                    run_members=run_points, variables=VARIABLES)
            part = map_dataset(execution.run(job)).isel(replica=0, drop=True)
            part = part.rename({v.name: f"{v.name}_{law}" for v in VARIABLES})
            if law in LINEARISED:
                part = part.merge(self._linear(config, law))
            part.attrs = {}  # the job's provenance: the scenario's replaces it below
            parts.append(part)
        return xr.merge(parts).assign_attrs(provenance(config))

    @staticmethod
    def _linear(config: DelayChartConfig, law: str) -> xr.Dataset:
        real, frequency, crossings = linear_chart(config, law)
        dims = (f"gain_{law}", "delay")
        width = max([len(c) for c in crossings] + [1])
        table = np.full((len(crossings), width), np.nan)
        for r, row in enumerate(crossings):
            table[r, :len(row)] = row
        return xr.Dataset({
            f"root_real_{law}": xr.Variable(dims, real, {"units": "1/s",
                                                          "long_name": "real part of the rightmost root"}),
            f"root_frequency_{law}": xr.Variable(dims, frequency, {"units": "Hz",
                                                                    "long_name": "frequency of the rightmost root"}),
            f"critical_delay_{law}": xr.Variable((f"gain_{law}", f"crossing_{law}"), table, {
                "units": "s", "long_name": "delays at which the rightmost root crosses the imaginary axis (NaN: none)"}),
        })

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        delays = ds["delay"].values
        step = float(np.max(np.diff(delays)))
        laws = [law for law in LAWS if f"growth_rate_{law}" in ds]
        q: dict[str, Quantity] = {}
        for law in laws:
            if law not in LINEARISED:
                continue
            growth, real = ds[f"growth_rate_{law}"].values, ds[f"root_real_{law}"].values
            grows = simulated_growth(ds, law)
            # a real rightmost root is a slow drift of the controller's integral or filter that a bit-speed
            # offset barely excites: the window then sees the oscillatory pair, so those points are not compared
            oscillatory = ds[f"root_frequency_{law}"].values > 0.05
            stable = (real < 0) & np.isfinite(growth) & oscillatory
            error = np.abs(growth - real)[stable]
            allowed = (0.1 * np.abs(real) + 2e-3)[stable]
            rows_ok = []
            for r in range(real.shape[0]):
                crossings = ds[f"critical_delay_{law}"].values[r]
                crossings = crossings[np.isfinite(crossings)]
                near = [bool(np.any(np.abs(crossings - d) <= step)) for d in delays[grows[r] != (real[r] > 0)]]
                rows_ok.append(all(near))
            q[f"{law}_decay_rate_matches_rightmost_root"] = Quantity(
                None, float(np.max(error / allowed)) if error.size else math.nan, "1", None, basis="claim",
                claim=f"{TITLES[law]}: where the linearised loop is stable and its rightmost root an oscillating "
                      "pair, the simulated decay rate of the speed deviation equals that root's real part "
                      "within 10 % + 2e-3 1/s (reproduced: the largest error in units of that allowance)",
                ok=bool(error.size and np.all(error <= allowed)))
            q[f"{law}_onset_within_one_step_of_boundary_rows"] = Quantity(
                None, float(np.mean(rows_ok)), "1", None, basis="claim",
                claim=f"{TITLES[law]}: in every gain row, a grid delay where the simulation (not decaying faster than "
                      f"{SETTLING_RATE:g} 1/s: growing, or in a limit cycle) and the linearisation disagree on "
                      f"stability lies within one grid step ({step:g} s) of a computed crossing of the imaginary axis",
                ok=bool(all(rows_ok)))
            q[f"{law}_stable_points_fraction"] = Quantity(
                None, float(np.mean(real < 0)), "1", None, basis="reported",
                explanation=f"share of the {TITLES[law]}'s grid where its linearisation is stable")
        for law in laws:
            grows = simulated_growth(ds, law)
            q[f"{law}_simulated_stable_fraction"] = Quantity(
                None, float(np.mean(~grows)), "1", None, basis="reported",
                explanation=f"share of the {TITLES[law]}'s grid where the run returns to steady drilling")
        return q

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        from matplotlib.colors import TwoSlopeNorm

        laws = [law for law in LAWS if f"growth_rate_{law}" in ds]
        figure = matplotlib.figure.Figure(figsize=(11, 3.9 * len(laws) + 0.6), layout="constrained")
        delays = ds["delay"].values
        for row, law in enumerate(laws):
            gains = ds[f"gain_{law}"].values
            unit = GAINS[law][1]
            linear = law in LINEARISED
            shown = ds[f"root_real_{law}"].values if linear else ds[f"growth_rate_{law}"].values
            limit = max(float(np.nanmax(np.abs(shown))), 1e-6)
            ax = figure.add_subplot(len(laws), 2, 2 * row + 1)
            mesh = ax.pcolormesh(delays, gains, shown, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -limit, limit),
                                 shading="nearest")
            figure.colorbar(mesh, ax=ax, label=("real part of the rightmost root" if linear else
                                                "simulated growth rate") + " [1/s]")
            d, g = np.meshgrid(delays, gains)
            grows = simulated_growth(ds, law)
            ax.plot(d[grows], g[grows], "x", color="0.15", ms=3.5, label="simulation grows")
            if linear:
                self._boundary(ax, ds, law)
            ax.set(xlabel="actuator delay [s]", ylabel=f"{SYMBOLS[law]} [{unit}]", yscale="log",
                   title=f"{TITLES[law]}: " + ("linear stability, simulation" if linear
                                               else "simulation (no linearisation)"))
            self._gain_ticks(ax, gains)
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncols=2, fontsize=8)
            ax = figure.add_subplot(len(laws), 2, 2 * row + 2)
            mesh = ax.pcolormesh(delays, gains, ds[f"bit_speed_range_{law}"].values, cmap="viridis",
                                 shading="nearest")
            figure.colorbar(mesh, ax=ax, label="peak-to-peak bit speed [rad/s]")
            if linear:
                self._boundary(ax, ds, law)
            ax.set(xlabel="actuator delay [s]", ylabel=f"{SYMBOLS[law]} [{unit}]", yscale="log",
                   title=f"{TITLES[law]}: peak-to-peak bit speed at the end")
            self._gain_ticks(ax, gains)
        return figure

    @staticmethod
    def _gain_ticks(ax, gains: np.ndarray) -> None:
        from matplotlib.ticker import NullFormatter

        ax.set_yticks(gains, [f"{g:g}" for g in gains])
        ax.yaxis.set_minor_formatter(NullFormatter())

    @staticmethod
    def _boundary(ax, ds: xr.Dataset, law: str) -> None:
        # markers, not a line: a row may cross twice (into and out of stability), rows do not join up
        table = ds[f"critical_delay_{law}"].values
        gains = np.broadcast_to(ds[f"gain_{law}"].values[:, None], table.shape)
        ok = np.isfinite(table)
        ax.plot(table[ok], gains[ok], "o", mfc="none", mec="k", mew=1.5, ms=6,
                label="stability boundary (characteristic roots)")
