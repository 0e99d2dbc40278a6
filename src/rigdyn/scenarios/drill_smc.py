"""Figs 4.11, 4.12, 4.18, 4.19 and 4.21: sliding-mode control of the 2-DOF drill-string (thesis 4.4-4.6).

The rig of Fig. 4.8 (2-DOF, W_b = 1.76 kN, inferred J = 1.13 kg m^2) starts from rest under the
open-loop torque 39.57 N m, develops stick-slip, and the sliding-mode controller of Eqs 4.22-4.27
switches on at t = 30 s (Fig. 4.21: on in [60.6, 110.46] and [150.4, 210.2] s), its internal states
restarting at each switch-on.

* Figs 4.11 / 4.12 (cases 1 and 2), ideal actuator: the bit reaches w_d and the torque settles at
  c_t w_d + T_dr(w_d), the plant's steady-drilling torque.
* Figs 4.18 / 4.19, the motor's 0.4 s delay and its 22.62 N m floor (section 4.6): no convergence,
  a limit cycle without sticking; two more runs, the floor alone and the delay alone, show which of
  the two causes it.
* Fig. 4.21: controller windows; stick-slip while off, the limit cycle while on.

Limit-cycle measures use the last 20 s of each run. Thesis figures give only axes (applied torque
20-110 N m in Fig. 4.18, 20-140 N m in Fig. 4.19); those are the claims checked.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config, FieldError
from rigdyn.core.system import Params
from rigdyn.drillstring import measures
from rigdyn.drillstring.control import MAX_WINDOWS
from rigdyn.drillstring.presets import FIG_4_21_WINDOWS
from rigdyn.drillstring.torque import slip_torque
from rigdyn.scenarios.base import Quantity, Setup, provenance, setup_of
from rigdyn.scenarios.drill_common import (CASE_2, SAVE_STEP_S, ActuatorConfig, PlantConfig, SlidingModeConfig,
                                           simulate_loop, stack_runs)
from rigdyn.scenarios.registry import register

Positive = pydantic.PositiveFloat
CONVERGED_RAD_S = 1e-3  # final |w_b - w_d| below which a run counts as converged (issue acceptance)
TORQUE_MATCH_NM = 0.01  # final torque against c_t w_d + T_dr(w_d) (issue acceptance)
LIMIT_CYCLE_RAD_S = 0.1  # peak-to-peak bit speed above which a run has not converged


class SlidingModeRunConfig(Config):
    """One sliding-mode scenario: plant, controller, actuator, windows and measurement (SI)."""

    duration_s: Positive = 90.0  # simulated time from rest
    windows_s: tuple[tuple[float, float | None], ...] = ((30.0, None),)  # controller (on, off) times; "none": stays on
    measure_last_s: Positive = 20.0  # length of the run's end on which the limit cycle is measured
    save_step_s: Positive = SAVE_STEP_S  # sampling step of the stored histories
    plant: PlantConfig = PlantConfig()  # the 2-DOF rig
    controller: SlidingModeConfig = SlidingModeConfig()  # the sliding-mode controller
    actuator: ActuatorConfig = ActuatorConfig(delay_s=0.0, floor_nm=None)  # the motor as an actuator (ideal here)
    variants: bool = False  # also run with the floor alone and with the delay alone
    rtol: Positive = 1e-10  # relative tolerance of the integrator (absolute: rtol / 100) [1]

    @pydantic.field_validator("windows_s")
    @classmethod
    def _windows_in_order(cls, windows: tuple[tuple[float, float | None], ...]):
        # the controller's parameter layout holds MAX_WINDOWS (on, off) pairs in increasing order
        if not 1 <= len(windows) <= MAX_WINDOWS:
            raise FieldError((), windows, f"a list of 1 to {MAX_WINDOWS} windows [on, off] [s]")
        end = 0.0
        for i, (on, off) in enumerate(windows):
            if not (on >= end and (off is None or off > on)) or (off is None and i < len(windows) - 1):
                raise FieldError((i,), (on, off), f'a window [on, off] with {end:g} <= on < off [s] (after the one '
                                 'before; off "none", staying on, only for the last)')
            end = on if off is None else off
        return windows

    @pydantic.model_validator(mode="after")
    def _windows_inside(self):
        on, duration = self.windows_s[0][0], self.duration_s
        self.require(on < duration, {"windows_s": f"windows whose first starts before duration_s = {duration} [s]",
                                     "duration_s": f"a duration > the first switch-on {on} [s]"})
        self.require(self.measure_last_s < duration, {
            "measure_last_s": f"a duration < duration_s = {duration} [s]",
            "duration_s": f"a duration > measure_last_s = {self.measure_last_s} [s]"})
        self.require_order("save_step_s", "duration_s", unit="s")
        return self


    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the run "as configured" (the variants change only the actuator)."""
        return {"plant": self.plant.params(), "controller": self.controller.params(self.windows_s, self.actuator),
                "actuator": self.actuator.params()}


def _run_variants(config: SlidingModeRunConfig) -> dict[str, xr.Dataset]:
    plant = config.plant.params()
    variants = {"as configured": config.actuator}
    if config.variants:
        variants["floor only"] = config.actuator.model_copy(update={"delay_s": 0.0})
        variants["delay only"] = config.actuator.model_copy(update={"floor_nm": None, "ceiling_nm": None})
    return {name: simulate_loop(plant, config.controller.params(config.windows_s, act), config.duration_s,
                                delay=act.delay_s, save_step=config.save_step_s, rtol=config.rtol)
            for name, act in variants.items()}


def _run(config: SlidingModeRunConfig) -> xr.Dataset:
    ds = stack_runs(_run_variants(config))
    ds.attrs.update(provenance(config))
    return ds


def _config(ds: xr.Dataset) -> SlidingModeRunConfig:
    """The run's config, of the scenario's own Config class (named in the provenance)."""
    module, _, name = ds.attrs["config_type"].rpartition(".")
    cls = getattr(importlib.import_module(module), name, SlidingModeRunConfig)
    return cls.model_validate_json(ds.attrs["config"])


def _expected_torque(config: SlidingModeRunConfig) -> float:
    """c_t w_d + T_dr(w_d) [N m]: the only torque that holds the plant at w_t = w_b = w_d."""
    plant = config.plant.params()
    w_d = config.controller.target_speed_rad_s
    return plant.motor_damping * w_d + float(slip_torque(w_d, plant.law))


def _series(ds: xr.Dataset, run: str, name: str) -> np.ndarray:
    return ds[name].sel(run=run).values


def _ideal_quantities(ds: xr.Dataset, figure_axis: float) -> dict[str, Quantity]:
    config = _config(ds)
    t = ds["time"].values
    run = "as configured"
    wb, torque = _series(ds, run, "bit_speed"), _series(ds, run, "motor_torque")
    w_d, t0 = config.controller.target_speed_rad_s, config.windows_s[0][0]
    expected = _expected_torque(config)
    error = abs(wb[-1] - w_d)
    settle = measures.settling_time(t, wb, w_d, t0)
    stick = measures.stick_stats(t, _series(ds, run, "stuck") > 0.5, t0 + config.actuator.delay_s)
    low, high = measures.signal_range(t, torque, t0)
    return {
        "final_bit_speed_error_rad_s": Quantity(None, error, "rad/s", None, ok=bool(error < CONVERGED_RAD_S),
                                                claim=f"the bit reaches w_d = {w_d} rad/s (|error| < 1e-3 at the end)"),
        "final_torque_nm": Quantity(None, float(torque[-1]), "N m", None,
                                    ok=bool(abs(torque[-1] - expected) <= TORQUE_MATCH_NM),
                                    claim=f"equals c_t w_d + T_dr(w_d) = {expected:.4f} N m to 0.01 N m"),
        "settling_time_s": Quantity(None, settle, "s", None, ok=bool(np.isfinite(settle)),
                                    claim="bit speed within 2 % of w_d from switch-on until the end"),
        "stick_fraction_controlled": Quantity(None, stick.fraction, "1", None, ok=bool(stick.fraction == 0.0),
                                              claim="no sticking once the controller acts"),
        "torque_min_nm": Quantity(None, low, "N m", None, ok=bool(low >= 0.0),
                                  claim="the control torque after switch-on stays positive (figure axis from 0)"),
        "torque_max_nm": Quantity(None, high, "N m", None, ok=bool(high <= figure_axis),
                                  claim=f"the control torque after switch-on stays below the figure's axis top "
                                        f"{figure_axis:g} N m",
                                  explanation=None if high <= figure_axis else (
                                      "a model limit: the peak is the transient at switch-on, set by the stick-slip "
                                      "phase at that instant, which depends on the inferred J (not printed) and on "
                                      "the switch-on time")),
    }


def _limit_cycle_quantities(ds: xr.Dataset, torque_axis: tuple[float, float]) -> dict[str, Quantity]:
    config = _config(ds)
    t = ds["time"].values
    start = t[-1] - config.measure_last_s
    run = "as configured"
    wb, torque = _series(ds, run, "bit_speed"), _series(ds, run, "motor_torque")
    t0 = config.windows_s[0][0] + config.actuator.delay_s
    cycle = measures.limit_cycle(t, wb, start)
    stick = measures.stick_stats(t, _series(ds, run, "stuck") > 0.5, t0)
    t_low, t_high = measures.signal_range(t, torque, start)
    ptp = cycle.maximum - cycle.minimum
    half = 0.5 * config.measure_last_s
    late, early = (measures.peak_to_peak(t, wb, a, a + half) for a in (t[-1] - half, t[-1] - 2 * half))
    out = {
        "stick_fraction_controlled": Quantity(None, stick.fraction, "1", None, ok=bool(stick.fraction == 0.0),
                                              claim="no sticking once the controller acts (from switch-on + delay)"),
        "limit_cycle_bit_speed_min_rad_s": Quantity(None, cycle.minimum, "rad/s", None, ok=bool(cycle.minimum > 0),
                                                    claim="limit cycle: the bit keeps turning (min > 0)"),
        "limit_cycle_bit_speed_max_rad_s": Quantity(
            None, cycle.maximum, "rad/s", None, ok=bool(ptp > LIMIT_CYCLE_RAD_S and abs(late - early) <= 0.01 * late),
            claim="no convergence: a limit cycle with peak-to-peak bit speed > 0.1 rad/s, the same within 1 % "
                  "in the two halves of the measuring window"),
        "limit_cycle_frequency_hz": Quantity(None, cycle.frequency, "Hz", None, basis="reported",
                                             explanation="dominant frequency of the bit speed on the limit cycle; "
                                                         "the thesis prints none"),
        "applied_torque_min_nm": Quantity(None, t_low, "N m", None, ok=bool(t_low >= torque_axis[0]),
                                          claim=f"applied torque within the thesis axis {torque_axis} N m"),
        "applied_torque_max_nm": Quantity(None, t_high, "N m", None, ok=bool(t_high <= torque_axis[1]),
                                          claim=f"applied torque within the thesis axis {torque_axis} N m"),
    }
    if "floor only" in ds["run"].values:
        err = abs(_series(ds, "floor only", "bit_speed")[-1] - config.controller.target_speed_rad_s)
        out["floor_only_final_bit_speed_error_rad_s"] = Quantity(
            None, err, "rad/s", None, ok=bool(err < CONVERGED_RAD_S),
            claim="with the floor alone (no delay) the bit converges to w_d")
        delay_ptp = measures.peak_to_peak(t, _series(ds, "delay only", "bit_speed"), start)
        out["delay_only_bit_speed_peak_to_peak_rad_s"] = Quantity(
            None, delay_ptp, "rad/s", None, ok=bool(delay_ptp > LIMIT_CYCLE_RAD_S and err < CONVERGED_RAD_S),
            claim="with the delay alone (no floor) the limit cycle remains: the delay causes it")
    return out


def _setup_text(config: SlidingModeRunConfig) -> tuple[str, str]:
    """The controller and the actuator of a run, and when the controller is on, in the config's numbers."""
    c, a = config.controller, config.actuator
    law = f"sliding-mode control, w_d = {c.target_speed_rad_s:g} rad/s, lambda = {c.surface_gain_per_s:g} 1/s"
    limits = ([f"{a.delay_s:g} s motor delay"] if a.delay_s > 0 else []) + \
        ([f"{a.floor_nm:g} N m floor"] if a.floor_nm is not None else []) + \
        ([f"{a.ceiling_nm:g} N m ceiling"] if a.ceiling_nm is not None else [])
    on = ", ".join(f"[{w[0]:g}, {w[1]:g}] s" if w[1] is not None else f"from {w[0]:g} s" for w in config.windows_s)
    return law, f"{' and '.join(limits) or 'ideal actuator'}; controller on {on}"


def _plot(ds: xr.Dataset, setup: Setup, figure: str) -> Figure:
    from rigdyn.plots import drillstring as plots

    config = setup.config
    windows = [(on, math.inf if off is None else off) for on, off in config.windows_s]
    runs = list(ds["run"].values)
    fig = Figure(figsize=(10, 6.2))
    axes = fig.subplots(2, 2)
    t = ds["time"].values
    run = "as configured"
    plots.time_history(axes[0, 0], t, _series(ds, run, "top_speed"), _series(ds, run, "bit_speed"), windows=windows)
    law, when = _setup_text(config)
    fig.suptitle(f"{setup.title(figure, law)}\n{when}", fontsize=9)
    on = np.zeros(t.size, dtype=bool)
    for a, b in windows:
        on |= (t >= a + config.actuator.delay_s) & (t < b + config.actuator.delay_s)
    plots.phase_portrait(axes[0, 1], _series(ds, run, "twist"), _series(ds, run, "bit_speed"), controlled=on)
    plots.torque_history(axes[1, 0], t, _series(ds, run, "motor_torque"), label="applied")
    axes[1, 0].legend(fontsize=7, frameon=False)
    if len(runs) > 1:
        for name in runs:
            axes[1, 1].plot(t, _series(ds, name, "bit_speed"), lw=0.7, label=name)
        axes[1, 1].set(xlabel="t [s]", ylabel=r"$\dot\theta_b$ [rad/s]")
        axes[1, 1].set_title("bit speed of each run: which actuator limit causes the cycle", fontsize=9)
        axes[1, 1].legend(fontsize=7, frameon=False)
    else:
        plots.torque_history(axes[1, 1], t, _series(ds, run, "bit_torque"), label=r"$T_b$", ylabel=r"$T_b$ [N m]")
        axes[1, 1].set_title("torque on bit", fontsize=9)
    fig.tight_layout()
    return fig


class _SlidingModeScenario:
    """The protocol shared by the sliding-mode scenarios (runs are cheap: quick = full)."""

    def quick_config(self):
        return self.Config()

    def run(self, config: SlidingModeRunConfig, *, workers: int) -> xr.Dataset:
        return _run(config)

    def plot(self, ds: xr.Dataset) -> Figure:
        return _plot(ds, setup_of(self, ds), self.title.partition(":")[0])


class IdealCase1Config(SlidingModeRunConfig):
    """Fig. 4.11: case 1 (w_d = 3.1 rad/s, lambda = 0.8), ideal actuator, on at 30 s (SI)."""


class IdealCase2Config(SlidingModeRunConfig):
    """Fig. 4.12: case 2 (w_d = 5 rad/s, lambda = 1), ideal actuator, on at 30 s (SI)."""

    controller: SlidingModeConfig = SlidingModeConfig(**CASE_2)


class DelayedCase1Config(SlidingModeRunConfig):
    """Fig. 4.18: case 1 with the 0.4 s delay and the 22.62 N m floor, plus the floor-only and
    delay-only runs (SI)."""

    actuator: ActuatorConfig = ActuatorConfig()
    variants: bool = True


class DelayedCase2Config(DelayedCase1Config):
    """Fig. 4.19: case 2 with the 0.4 s delay and the 22.62 N m floor, plus the two variants (SI)."""

    controller: SlidingModeConfig = SlidingModeConfig(**CASE_2)


class WindowsConfig(SlidingModeRunConfig):
    """Fig. 4.21: case 1, delay and floor, controller on in two windows, 250 s (SI)."""

    duration_s: Positive = 250.0  # simulated time from rest
    windows_s: tuple[tuple[float, float | None], ...] = FIG_4_21_WINDOWS  # controller (on, off) times, section 4.6
    actuator: ActuatorConfig = ActuatorConfig()
    settle_s: Positive = 10.0  # measures in each window start this long after its switching [s]


@register
class SlidingModeIdealCase1(_SlidingModeScenario):
    id = "fig4.11"
    title = "Fig. 4.11: sliding-mode control, ideal actuator, w_d = 3.1 rad/s, lambda = 0.8"
    Config = IdealCase1Config

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        return _ideal_quantities(ds, 60.0)


@register
class SlidingModeIdealCase2(_SlidingModeScenario):
    id = "fig4.12"
    title = "Fig. 4.12: sliding-mode control, ideal actuator, w_d = 5 rad/s, lambda = 1"
    Config = IdealCase2Config

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        return _ideal_quantities(ds, 120.0)


@register
class SlidingModeDelayedCase1(_SlidingModeScenario):
    id = "fig4.18"
    title = "Fig. 4.18: sliding-mode control with the 0.4 s motor delay and 22.62 N m floor, case 1"
    Config = DelayedCase1Config

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        return _limit_cycle_quantities(ds, (20.0, 110.0))


@register
class SlidingModeDelayedCase2(_SlidingModeScenario):
    id = "fig4.19"
    title = "Fig. 4.19: sliding-mode control with the 0.4 s motor delay and 22.62 N m floor, case 2"
    Config = DelayedCase2Config

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        return _limit_cycle_quantities(ds, (20.0, 140.0))


@register
class SlidingModeWindows(_SlidingModeScenario):
    id = "fig4.21"
    title = "Fig. 4.21: sliding-mode control on in [60.6, 110.46] and [150.4, 210.2] s (delay and floor)"
    Config = WindowsConfig

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        config = _config(ds)
        t = ds["time"].values
        run = "as configured"
        wb, stuck = _series(ds, run, "bit_speed"), _series(ds, run, "stuck") > 0.5
        d, settle = config.actuator.delay_s, config.settle_s
        edges = [0.0] + [v for w in config.windows_s for v in (w[0], config.duration_s if w[1] is None else w[1])]
        edges.append(config.duration_s)
        out = {}
        torque = _series(ds, run, "motor_torque")
        for k in range(len(edges) - 1):
            a, b = edges[k] + (settle if k > 0 else 10.0), edges[k + 1]
            if b - a <= 2.0:
                continue
            stick = measures.stick_stats(t, stuck, a, b).fraction
            if k % 2 == 0:  # controller off
                out[f"off_window_{k // 2 + 1}_stick_fraction"] = Quantity(
                    None, stick, "1", None, ok=bool(stick > 0),
                    claim=f"stick-slip while the controller is off ([{a:g}, {b:g}] s)")
            else:
                ptp = measures.peak_to_peak(t, wb, a + d, b)
                out[f"on_window_{k // 2 + 1}_stick_fraction"] = Quantity(
                    None, stick, "1", None, ok=bool(stick == 0.0),
                    claim=f"no sticking while the controller is on ([{a:g}, {b:g}] s)")
                out[f"on_window_{k // 2 + 1}_bit_speed_peak_to_peak_rad_s"] = Quantity(
                    None, ptp, "rad/s", None, ok=bool(ptp > LIMIT_CYCLE_RAD_S),
                    claim="the limit cycle (no convergence) while the controller is on")
        low, high = measures.signal_range(t, torque)
        out["applied_torque_min_nm"] = Quantity(None, low, "N m", None, ok=bool(low >= 20.0),
                                                claim="applied torque within the Fig. 4.21 axis 20-110 N m")
        out["applied_torque_max_nm"] = Quantity(None, high, "N m", None, ok=bool(high <= 110.0),
                                                claim="applied torque within the Fig. 4.21 axis 20-110 N m")
        return out
