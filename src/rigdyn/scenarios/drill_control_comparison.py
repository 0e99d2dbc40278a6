"""Beyond the thesis: the sliding-mode controller against two industrial-style baselines.

The rig of Fig. 4.8 under three top-drive controllers, each with the motor's 22.62 N m floor, with
and without the 0.4 s delay, switched on at 30 s on the developed stick-slip:

* sliding mode, the thesis' case 1 settings untouched (Eqs 4.22-4.27);
* a PI speed loop ("soft speed" style);
* a PI loop whose set-point yields to the high-passed string torque ("soft torque" style).

The baseline gains are not from the thesis: by default they are the best of a coarse grid on the
delayed rig (``tune_baselines = True`` reruns that grid and uses its winners). So on the delayed
rig the comparison favours the baselines by construction, while the sliding-mode settings were made
for the ideal actuator; the claims below only state what each controller achieves. Measures over
the last 20 s: peak-to-peak bit speed, vibration reduction 1 - A_c / A_un against the settled
open-loop stick-slip, stick fraction after switch-on, severity index, mean speed error, peak torque.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config, TimeWindow
from rigdyn.core.system import Params
from rigdyn.drillstring import measures
from rigdyn.drillstring.control import PISpeedParams, SlidingModeParams, SoftTorqueParams, window_fields
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.drill_common import (SAVE_STEP_S, ActuatorConfig, PlantConfig, SlidingModeConfig, simulate_loop,
                                           stack_runs)
from rigdyn.scenarios.registry import register

Positive = pydantic.PositiveFloat
PI_GRID = {"proportional_gain": (5.0, 10.0, 20.0, 50.0, 100.0), "integral_gain": (1.0, 5.0, 20.0, 50.0)}
SOFT_TORQUE_GRID = {"proportional_gain": (10.0, 20.0, 50.0), "integral_gain": (5.0, 20.0),
                    "torque_gain": (0.03, 0.1, 0.3), "filter_time": (1.0, 3.0)}
CONTROLLERS = ("sliding_mode", "pi_speed", "soft_torque")
ACTUATORS = {"delay_floor": "0.4 s delay and floor", "floor_only": "floor, no delay"}


class PIConfig(Config):
    """PI speed loop gains: proportional k_p [N m s/rad], integral k_i [N m/rad]."""

    proportional_gain: Positive = PISpeedParams.proportional_gain  # proportional gain k_p [N m s/rad]
    integral_gain: float = pydantic.Field(PISpeedParams.integral_gain, ge=0.0)  # integral gain k_i [N m/rad]

    def gains(self) -> dict[str, float]:
        """The law-specific fields of the controller's Params."""
        return {"proportional_gain": self.proportional_gain, "integral_gain": self.integral_gain}


class SoftTorqueConfig(PIConfig):
    """Soft-torque style loop: PI gains, torque gain g_T [rad/(s N m)], filter time tau [s], and the string
    stiffness k^ [N m/rad] and damping c^ [N m s/rad] from which it estimates the string torque."""

    proportional_gain: Positive = SoftTorqueParams.proportional_gain  # proportional gain k_p [N m s/rad]
    integral_gain: float = pydantic.Field(SoftTorqueParams.integral_gain, ge=0.0)  # integral gain k_i [N m/rad]
    torque_gain: float = pydantic.Field(SoftTorqueParams.torque_gain, ge=0.0,
                                        description="set-point drop g_T per N m of high-passed string torque "
                                                    "[rad/(s N m)]")
    filter_time: Positive = SoftTorqueParams.filter_time  # time constant tau of the string-torque high-pass [s]
    k_hat_nm_per_rad: float = pydantic.Field(SoftTorqueParams.k_hat, ge=0.0)  # string stiffness k^ of the estimate
    c_hat_nms_per_rad: float = pydantic.Field(SoftTorqueParams.c_hat, ge=0.0)  # string damping c^ of the estimate

    def gains(self) -> dict[str, float]:
        return super().gains() | {"torque_gain": self.torque_gain, "filter_time": self.filter_time,
                                  "k_hat": self.k_hat_nm_per_rad, "c_hat": self.c_hat_nms_per_rad}


class ComparisonConfig(Config):
    """Controller comparison on the Fig. 4.8 rig (SI)."""

    duration_s: Positive = 150.0  # simulated time from rest
    switch_on_s: Positive = 30.0  # time at which each controller switches on
    measure_last_s: Positive = 20.0  # length of the run's end on which the controlled amplitudes are measured
    uncontrolled_window_s: TimeWindow = (100.0, 150.0)  # window of the open-loop run giving the stick-slip amplitude
    save_step_s: Positive = SAVE_STEP_S  # sampling step of the stored histories
    plant: PlantConfig = PlantConfig()
    actuator: ActuatorConfig = ActuatorConfig()
    sliding_mode: SlidingModeConfig = SlidingModeConfig()
    pi_speed: PIConfig = PIConfig()
    soft_torque: SoftTorqueConfig = SoftTorqueConfig()
    tune_baselines: bool = False  # rerun the gain grid on the delayed rig and use its best baseline gains
    rtol: Positive = 1e-9  # relative tolerance of the integrator (absolute: rtol / 100) [1]

    @pydantic.model_validator(mode="after")
    def _window_inside(self):
        end, duration = self.uncontrolled_window_s[1], self.duration_s
        self.require(end <= duration, {
            "uncontrolled_window_s": f"a window [start, end] [s] ending by duration_s = {duration} [s]",
            "duration_s": f"a duration >= the end of uncontrolled_window_s, {end} [s]"})
        self.require_order("save_step_s", "duration_s", unit="s")
        # the stick fraction is measured from 10 s after switch-on, the amplitudes over the last measure_last_s
        on, last = self.switch_on_s, self.measure_last_s
        self.require(on + 10.0 < duration - last, {
            "switch_on_s": f"a time < duration_s - measure_last_s - 10 = {duration - last - 10.0:g} [s]",
            "measure_last_s": f"a duration < duration_s - switch_on_s - 10 = {duration - on - 10.0:g} [s]",
            "duration_s": f"a duration > switch_on_s + measure_last_s + 10 = {on + last + 10.0:g} [s]"})
        return self

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the runs with the delay (the floor-only runs set the delay to 0)."""
        out: dict[str, Params] = {"plant": self.plant.params(), "actuator": self.actuator.params()}
        for name in CONTROLLERS:
            out[name] = _controller(self, name, self.actuator)
        return out


def _common(config: ComparisonConfig, actuator: ActuatorConfig) -> dict:
    return {**window_fields([(config.switch_on_s, math.inf)]), "target_speed": config.sliding_mode.target_speed_rad_s,
            "open_loop_torque": config.sliding_mode.open_loop_torque_nm,
            "floor": -math.inf if actuator.floor_nm is None else actuator.floor_nm,
            "ceiling": math.inf if actuator.ceiling_nm is None else actuator.ceiling_nm}


def _controller(config: ComparisonConfig, name: str, actuator: ActuatorConfig, gains: dict | None = None):
    if name == "sliding_mode":
        return config.sliding_mode.params([(config.switch_on_s, None)], actuator)
    if name == "pi_speed":
        return PISpeedParams(**_common(config, actuator), **(config.pi_speed.gains() | (gains or {})))
    return SoftTorqueParams(**_common(config, actuator), **(config.soft_torque.gains() | (gains or {})))


def _amplitude(ds: xr.Dataset, config: ComparisonConfig) -> float:
    t = ds["time"].values
    return measures.peak_to_peak(t, ds["bit_speed"].values, t[-1] - config.measure_last_s, t[-1])


def tune(config: ComparisonConfig, name: str, grid: dict) -> tuple[dict, np.ndarray]:
    """The grid point with the smallest peak-to-peak bit speed on the delayed rig, and every score."""
    plant = config.plant.params()
    keys = list(grid)
    scores = []
    for values in itertools.product(*(grid[k] for k in keys)):
        gains = dict(zip(keys, values))
        ds = simulate_loop(plant, _controller(config, name, config.actuator, gains), config.duration_s,
                           delay=config.actuator.delay_s, save_step=config.save_step_s, rtol=config.rtol)
        scores.append((_amplitude(ds, config), gains))
    best = min(scores, key=lambda s: s[0])[1]
    return best, np.array([s[0] for s in scores])


@register
class ControllerComparison:
    id = "drill_control_comparison"
    title = "Beyond the thesis: sliding mode against PI speed and soft-torque loops, with and without the delay"
    Config = ComparisonConfig

    def quick_config(self) -> ComparisonConfig:
        return ComparisonConfig(duration_s=90.0, uncontrolled_window_s=(50.0, 90.0))

    def run(self, config: ComparisonConfig, *, workers: int) -> xr.Dataset:
        plant = config.plant.params()
        tuned = {}
        if config.tune_baselines:
            tuned["pi_speed"], _ = tune(config, "pi_speed", PI_GRID)
            tuned["soft_torque"], _ = tune(config, "soft_torque", SOFT_TORQUE_GRID)
        never_on = SlidingModeParams(open_loop_torque=config.sliding_mode.open_loop_torque_nm)
        runs = {"open loop": simulate_loop(plant, never_on, config.duration_s, save_step=config.save_step_s,
                                           rtol=config.rtol)}
        actuators = {"delay_floor": config.actuator, "floor_only": config.actuator.model_copy(update={"delay_s": 0.0})}
        for name in CONTROLLERS:
            for label, actuator in actuators.items():
                controller = _controller(config, name, actuator, tuned.get(name))
                runs[f"{name} {label}"] = simulate_loop(plant, controller, config.duration_s, delay=actuator.delay_s,
                                                        save_step=config.save_step_s, rtol=config.rtol)
        ds = stack_runs(runs)
        ds.attrs.update(provenance(config))
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        config = ComparisonConfig.model_validate_json(ds.attrs["config"])
        t = ds["time"].values
        start = t[-1] - config.measure_last_s
        a_un = measures.peak_to_peak(t, ds["bit_speed"].sel(run="open loop").values, *config.uncontrolled_window_s)
        out = {}
        for name in CONTROLLERS:
            for label, words in ACTUATORS.items():
                run = ds.sel(run=f"{name} {label}")
                wb = run["bit_speed"].values
                a_c = measures.peak_to_peak(t, wb, start)
                reduction = 100 * measures.reduction_from_amplitudes(a_un, a_c)
                stick = measures.stick_stats(t, run["stuck"].values > 0.5, config.switch_on_s + 10.0).fraction
                error = abs(float(np.mean(wb[t >= start])) - config.sliding_mode.target_speed_rad_s)
                peak = float(np.max(run["motor_torque"].values[t >= config.switch_on_s]))
                key = f"{name}_{label}"
                out[f"{key}_vibration_reduction_percent"] = Quantity(
                    None, reduction, "%", None, ok=bool(reduction > 0),
                    claim=f"{name} ({words}) reduces the peak-to-peak bit speed of the open-loop stick-slip")
                out[f"{key}_stick_fraction"] = Quantity(
                    None, stick, "1", None, ok=bool(stick == 0.0),
                    claim=f"{name} ({words}): no sticking from 10 s after switch-on")
                out[f"{key}_mean_speed_error_rad_s"] = Quantity(
                    None, error, "rad/s", None, ok=bool(error < 0.05 * config.sliding_mode.target_speed_rad_s),
                    claim=f"{name} ({words}): mean bit speed within 5 % of w_d over the last 20 s")
                out[f"{key}_peak_torque_nm"] = Quantity(None, peak, "N m", None, basis="reported",
                                                        explanation=f"{name} ({words}): largest torque after "
                                                                    "switch-on; no thesis value")
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        from rigdyn.plots import drillstring as plots

        config = ComparisonConfig.model_validate_json(ds.attrs["config"])
        fig = Figure(figsize=(11, 6.5))
        axes = fig.subplots(2, 3)
        t = ds["time"].values
        act = config.actuator
        limits = "no floor" if act.floor_nm is None else f"{act.floor_nm:g} N m floor"
        words = {"delay_floor": f"{act.delay_s:g} s delay, {limits}", "floor_only": f"{limits}, no delay"}
        for j, name in enumerate(CONTROLLERS):
            for i, label in enumerate(ACTUATORS):
                run = ds.sel(run=f"{name} {label}")
                plots.time_history(axes[i, j], t, run["top_speed"].values, run["bit_speed"].values,
                                   windows=[(config.switch_on_s, math.inf)])
                axes[i, j].set_title(f"{name}, {words[label]}", fontsize=9)
        fig.suptitle(f"controllers on from {config.switch_on_s:g} s, w_d = "
                     f"{config.sliding_mode.target_speed_rad_s:g} rad/s (shaded: on)", fontsize=10)
        fig.tight_layout()
        return fig
