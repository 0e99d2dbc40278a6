"""Fig. 6.9: keeping the rotation while the forcing frequency is ramped 2.5 -> 1.4 -> 2.5 Hz.

The shaker displacement A stays constant, so p = A Omega^2 / g falls with the frequency squared (from
0.25 to 0.079 at A = 1 cm). Schedule (spec): 15 s at 2.5 Hz, 22.5 s down, 22.5 s up, 5 s at 2.5 Hz;
"rapid change": 5 s ramps. Every run starts on the anticlockwise period-1 orbit at 2.5 Hz; it keeps the
rotation when theta' never changes sign. TDF's lag follows the current forcing period. The spec's
claims: with A = 1 cm the uncontrolled pendulum loses the rotation and TDF keeps it; with A = 1.5 cm
the uncontrolled one survives the slow ramp and loses the fast one.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config, distinct, distinct_names
from rigdyn.pendulum import presets
from rigdyn.core.system import Params
from rigdyn.pendulum.control import SAMPLE_PERIOD, RotationControlParams
from rigdyn.pendulum.model import FORCING, OMEGA, RIG_LENGTH, THETA, HarmonicForcing, PendulumParams
from rigdyn.pendulum.orbits import find_rotating_orbit
from rigdyn.pendulum.trials import kept_rotation, mean_abs_u, motor_command, run_trials
from rigdyn.scenarios._pendulum_trials import whole_steps
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register

__all__ = ["MaintenanceConfig", "Ramp", "TdfMaintenance", "maintenance_dataset", "plot_cases"]


class Ramp(Config):
    """One frequency schedule: hold, ramp down, ramp up, hold [s]."""

    name: str  # name of the schedule
    hold_s: pydantic.NonNegativeFloat = 15.0  # hold at the high frequency before the ramp down
    down_s: pydantic.PositiveFloat = 22.5  # linear ramp from the high to the low frequency
    up_s: pydantic.PositiveFloat = 22.5  # linear ramp back to the high frequency
    end_hold_s: pydantic.NonNegativeFloat = 5.0  # final hold at the high frequency, where the end effort is measured

    @property
    def duration(self) -> float:
        return self.hold_s + self.down_s + self.up_s + self.end_hold_s


class MaintenanceConfig(Config):
    """Fig. 6.9 setup (SI): the pendulum (``length_m`` [m], ``gamma``), the controller (``motor_limit``, ``hold_s``
    [s], gain, lag, noise) and the forcing schedules."""

    length_m: pydantic.PositiveFloat = RIG_LENGTH  # pendulum length l [m], thesis section 6.2
    gamma: pydantic.NonNegativeFloat = 0.03  # nondimensional damping gamma = c / (m w_n) [1]
    motor_limit: pydantic.PositiveFloat = 0.3  # largest |u|, u = motor torque / m g l [1]
    hold_s: pydantic.PositiveFloat = SAMPLE_PERIOD  # the controller's zero-order hold [s] (1 ms on the rig)
    tdf_gain: pydantic.NonNegativeFloat = 0.1  # gain k of the TDF controller, Eq. 6.10 [1]
    tdf_lag: Literal["current", "fixed"] = "current"  # TDF delay Gamma: the current forcing period, or fixed_lag_s
    fixed_lag_s: pydantic.PositiveFloat = 0.4  # TDF delay when tdf_lag = "fixed"
    high_frequency_hz: pydantic.PositiveFloat = 2.5  # forcing frequency at the start and end of each schedule
    low_frequency_hz: pydantic.PositiveFloat = 1.4  # lowest forcing frequency of each schedule
    amplitudes_m: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (0.01, 0.015), min_length=1)  # shaker displacement amplitudes A
    ramps: tuple[Ramp, ...] = pydantic.Field((Ramp(name="slow"), Ramp(name="fast", down_s=5.0, up_s=5.0)),
                                             min_length=1)
    controllers: tuple[Literal["none", "tdf", "tdf_literal"], ...] = pydantic.Field(
        ("none", "tdf"), min_length=1)  # the controllers run on every case
    control_noise: pydantic.NonNegativeFloat = 0.0  # half-width of uniform noise on u [1]
    excitation_noise: pydantic.NonNegativeFloat = 0.0  # half-width of uniform noise on Y_tt / g [1]
    realisations: int = pydantic.Field(1, ge=1, le=10_000)  # noise realisations per case
    save_interval_s: pydantic.PositiveFloat = 0.01  # sampling of the stored histories, a multiple of the 1 ms step
    seed: int = pydantic.Field(20240609, ge=0)  # case (amplitude a, ramp b) runs with seed + 1000 (a n_ramps + b)

    @pydantic.field_validator("amplitudes_m", "controllers")
    @classmethod
    def _distinct(cls, values: tuple, info: pydantic.ValidationInfo) -> tuple:
        what = {"amplitudes_m": "an amplitude > 0 [m]", "controllers": "a controller"}[info.field_name]
        return distinct(values, what)  # each item is one coordinate of the Dataset

    @pydantic.field_validator("ramps")
    @classmethod
    def _distinct_names(cls, ramps: tuple[Ramp, ...]) -> tuple[Ramp, ...]:
        return distinct_names(ramps, "ramp")

    @pydantic.field_validator("save_interval_s", "hold_s")
    @classmethod
    def _whole_steps(cls, value: float) -> float:
        return whole_steps(value)

    def pendulum(self) -> PendulumParams:
        return presets.rig(self.gamma, self.length_m)

    def forcing(self, amplitude: float, ramp: Ramp) -> HarmonicForcing:
        """The shaker motion of one case: amplitude [m] at the high frequency, ramped by ``ramp``."""
        return HarmonicForcing(amplitude=amplitude, frequency=self.high_frequency_hz, hold=ramp.hold_s,
                               ramp_down=ramp.down_s, low_frequency=self.low_frequency_hz, ramp_up=ramp.up_s)

    def controller(self, name: str, natural_frequency: float) -> RotationControlParams:
        return presets.controller(name, gain=self.tdf_gain if name != "none" else None, limit=self.motor_limit,
                                  lag=self.tdf_lag, fixed_lag=self.fixed_lag_s, control_noise=self.control_noise,
                                  excitation_noise=self.excitation_noise, natural_frequency=natural_frequency)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the runs: the pendulum, the forcing of the first case and each controller."""
        pendulum = self.pendulum()
        out: dict[str, Params] = {"pendulum": pendulum, "forcing": self.forcing(self.amplitudes_m[0], self.ramps[0])}
        for name in self.controllers:
            out[f"controller_{name}"] = self.controller(name, pendulum.natural_frequency)
        return out


def _attrs(units, long_name):
    return {"units": units, "long_name": long_name}


def maintenance_dataset(config: MaintenanceConfig, *, workers: int) -> xr.Dataset:
    """Run every amplitude x ramp x controller x realisation from the period-1 orbit at the high frequency."""
    pendulum = config.pendulum()
    n_real = config.realisations
    shape = (len(config.amplitudes_m), len(config.ramps), len(config.controllers), n_real)
    kept, effort, effort_end, lost_at = (np.full(shape, np.nan) for _ in range(4))
    series: dict[str, list] = {"theta": [], "u": [], "frequency": [], "acceleration": []}
    times = None
    duration = max(r.duration for r in config.ramps)
    for a, amplitude in enumerate(config.amplitudes_m):
        start = HarmonicForcing(amplitude=amplitude, frequency=config.high_frequency_hz)
        orbit = find_rotating_orbit(pendulum, start)
        for b, ramp in enumerate(config.ramps):
            forcing = config.forcing(amplitude, ramp)
            laws = [config.controller(c, pendulum.natural_frequency) for c in config.controllers for _ in range(n_real)]
            n = len(laws)
            # every case runs to the longest schedule (the last hold is longer for short ramps),
            # so all time series share one time axis
            result = run_trials(pendulum, [forcing] * n, laws, np.tile([orbit.theta0, orbit.omega0], (n, 1)),
                                duration, seed=config.seed + 1000 * (a * len(config.ramps) + b),
                                save_interval=config.save_interval_s, workers=workers, hold=config.hold_s)
            times = result.t
            end = times >= ramp.duration - ramp.end_hold_s
            omega = result.x[:, :, OMEGA]
            kept[a, b] = kept_rotation(result, 1).reshape(shape[2:])
            lost = np.argmax(omega <= 0, axis=0).astype(float)
            lost[np.all(omega > 0, axis=0)] = np.nan
            lost_at[a, b] = np.where(np.isnan(lost), np.nan, times[np.nan_to_num(lost).astype(int)]).reshape(shape[2:])
            effort[a, b] = mean_abs_u(result).reshape(shape[2:])
            u = motor_command(result)
            effort_end[a, b] = np.abs(u[end[1:]]).mean(axis=0).reshape(shape[2:])
            series["theta"].append(result.x[:, :, THETA].T.reshape(shape[2:] + (-1,)))
            series["u"].append(u.T.reshape(shape[2:] + (-1,)))
            xf = result.x[:, 0, FORCING:]
            series["frequency"].append(xf[:, 1] / (2 * np.pi))
            series["acceleration"].append(-amplitude * (xf[:, 1] ** 2 * np.cos(xf[:, 0]) + xf[:, 2] * np.sin(xf[:, 0])))
    dims = ("amplitude", "ramp", "controller", "realisation")
    theta = np.array(series["theta"]).reshape(shape + (-1,))
    u = np.array(series["u"]).reshape(shape + (-1,))
    ds = xr.Dataset(
        {
            "kept_rotation": (dims, kept, _attrs("1", "1: theta' never changed sign (rotation kept)")),
            "lost_at": (dims, lost_at, _attrs("s", "first time theta' <= 0 (NaN: never)")),
            "mean_abs_u": (dims, effort, _attrs("1", "time average of |u| over the run")),
            "mean_abs_u_final_hold": (dims, effort_end, _attrs("1", "time average of |u| over the final hold")),
            "theta": (dims + ("time",), theta, _attrs("rad", "pendulum angle")),
            "u": (dims + ("time_u",), u, _attrs("1", "u = motor torque / (m g l), averaged per save interval")),
            "forcing_frequency": (("amplitude", "ramp", "time"),
                                  np.array(series["frequency"]).reshape(shape[:2] + (-1,)),
                                  _attrs("Hz", "forcing frequency")),
            "base_acceleration": (("amplitude", "ramp", "time"),
                                  np.array(series["acceleration"]).reshape(shape[:2] + (-1,)),
                                  _attrs("m/s^2", "pivot acceleration Y_tt")),
            "ramp_end": (("ramp",), [r.duration for r in config.ramps], _attrs("s", "end of each schedule")),
            "motor_limit": ((), config.motor_limit, _attrs("1", "motor limit |u| <= limit")),
        },
        coords={
            "amplitude": ("amplitude", list(config.amplitudes_m), _attrs("m", "shaker displacement amplitude A")),
            "ramp": ("ramp", [r.name for r in config.ramps], _attrs("1", "frequency schedule")),
            "controller": ("controller", list(config.controllers), _attrs("1", "controller")),
            "realisation": ("realisation", np.arange(n_real), _attrs("1", "noise realisation")),
            "time": ("time", times, _attrs("s", "time")),
            "time_u": ("time_u", 0.5 * (times[1:] + times[:-1]), _attrs("s", "middle of a save interval")),
        },
    )
    return ds.assign_attrs(provenance(config, seed=config.seed))


def plot_cases(cases: list[tuple[str, xr.Dataset]], title: str) -> Figure:
    """Base acceleration, theta and u (realisation 0) per case, the controllers overlaid.

    Each case is a Dataset with ``time``, ``time_u``, ``base_acceleration`` (time) and ``theta``,
    ``u``, ``kept_rotation`` over (controller, realisation, ...)."""
    fig = Figure(figsize=(4.0 * len(cases), 7.0))
    axes = np.array(fig.subplots(3, len(cases), sharex="col", squeeze=False))
    for j, (label, sel) in enumerate(cases):
        sel = sel.isel(realisation=0)
        t, tu = sel["time"].values, sel["time_u"].values
        axes[0, j].plot(t, sel["base_acceleration"].values, color="tab:green", lw=0.4)
        axes[0, j].set_title(label, fontsize=9)
        for c, colour in zip(sel["controller"].values, ("k", "tab:red", "tab:purple")):
            s = sel.sel(controller=c)
            kept = "kept" if s["kept_rotation"] == 1 else "lost"
            axes[1, j].plot(t, s["theta"].values, color=colour, lw=0.8, label=f"{c}: {kept}")
            axes[2, j].plot(tu, s["u"].values, color=colour, lw=0.4, label=c)
        axes[1, j].legend(fontsize=7)
        axes[0, j].set_ylabel("Y'' [m/s^2]")
        axes[1, j].set_ylabel(r"$\theta$ [rad] (unwrapped)")
        for ax in axes[:2, j]:
            ax.set_xlabel("t [s]")
        axes[2, j].set_ylabel("u [1]")
        axes[2, j].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def _case(ds, amplitude, ramp, controller):
    a = int(np.argmin(np.abs(ds["amplitude"].values - amplitude)))
    if not np.isclose(ds["amplitude"].values[a], amplitude) or ramp not in ds["ramp"].values \
            or controller not in ds["controller"].values:
        return None
    return ds.isel(amplitude=a).sel(ramp=ramp, controller=controller)


@register
class TdfMaintenance:
    id = "fig6.9"
    title = "TDF keeps the rotation while the forcing frequency is ramped 2.5 -> 1.4 -> 2.5 Hz"
    Config = MaintenanceConfig

    def quick_config(self) -> MaintenanceConfig:
        return MaintenanceConfig(save_interval_s=0.02)

    def run(self, config: MaintenanceConfig, *, workers: int) -> xr.Dataset:
        return maintenance_dataset(config, workers=workers)

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        out: dict[str, Quantity] = {}
        claims = [  # (A [m], ramp, controller, expected kept, statement)
            (0.01, "slow", "none", False, "with A = 1 cm the uncontrolled pendulum loses the rotation (slow ramp)"),
            (0.01, "slow", "tdf", True, "with A = 1 cm TDF keeps the rotation (slow ramp)"),
            (0.01, "fast", "tdf", True, "TDF keeps the rotation under the rapid change too (thesis: it adjusts "
                                        "to changes of frequency)"),
            (0.015, "slow", "none", True, "with A = 1.5 cm the uncontrolled pendulum survives the slow ramp"),
            (0.015, "fast", "none", False, "with A = 1.5 cm the uncontrolled pendulum loses the fast ramp"),
        ]
        for amplitude, ramp, controller, expected, statement in claims:
            sel = _case(ds, amplitude, ramp, controller)
            if sel is None:
                continue
            share = float(sel["kept_rotation"].mean())
            name = f"kept_rotation_{controller}_A{100 * amplitude:g}cm_{ramp}"
            out[name] = Quantity(None, share, "1", None, claim=statement, ok=(share == 1.0) if expected else share == 0.0)
        for amplitude in ds["amplitude"].values:
            for ramp in ds["ramp"].values:
                sel = _case(ds, float(amplitude), str(ramp), "tdf")
                if sel is None:
                    continue
                tag = f"A{100 * float(amplitude):g}cm_{ramp}"
                out[f"tdf_mean_abs_u_{tag}"] = Quantity(
                    None, float(sel["mean_abs_u"].mean()), "1", None, basis="reported",
                    explanation="mean |u| of TDF over the run; the thesis prints none (the motor limit bounds it)")
                out[f"tdf_mean_abs_u_final_hold_{tag}"] = Quantity(
                    None, float(sel["mean_abs_u_final_hold"].mean()), "1", None,
                    claim="TDF is zero on the period-1 orbit: back at 2.5 Hz the mean |u| is below 0.01",
                    ok=float(sel["mean_abs_u_final_hold"].mean()) < 0.01)
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        cases = [(f"A = {100 * float(a):g} cm, {r} ramp", ds.sel(amplitude=a, ramp=r))
                 for a in ds["amplitude"].values for r in ds["ramp"].values]
        setup = setup_of(self, ds)
        c = setup.config
        ramp = f"{c.high_frequency_hz:g} -> {c.low_frequency_hz:g} -> {c.high_frequency_hz:g} Hz"
        runs = " vs ".join("uncontrolled" if name == "none" else str(name) for name in ds["controller"].values)
        return plot_cases(cases, setup.title("Fig. 6.9", f"rotation under the frequency ramp {ramp} "
                                             f"({runs})"))
