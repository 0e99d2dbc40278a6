"""Fig. 6.10: TDF keeps the rotation with noise on the control or on the excitation.

The forcing frequency goes 2.2 -> 1.4 -> 2.2 Hz (the thesis' left panel spans 26 s; the schedule below
is a reading: 5 s hold, 8 s down, 8 s up, 5 s hold) at A = 1 cm (the thesis gives 0.420 V, not in
metres). Uniform noise of half-width 10 % of the motor limit (0.03) is added to u, or to the pivot
acceleration Y_tt / g, refreshed every 1 ms (the controller's hold) from the member's seeded stream.
Ten realisations of each; the uncontrolled pendulum under the same noise is shown for comparison.
"""

from __future__ import annotations

from typing import Literal

import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config, distinct
from rigdyn.core.system import Params
from rigdyn.pendulum.control import SAMPLE_PERIOD
from rigdyn.pendulum.model import RIG_LENGTH
from rigdyn.scenarios._pendulum_trials import whole_steps
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.pendulum_fig6_9_tdf_maintenance import MaintenanceConfig, Ramp, maintenance_dataset, plot_cases
from rigdyn.scenarios.registry import register


class NoiseConfig(Config):
    """Fig. 6.10 setup (SI; noise as a fraction of the motor limit; pendulum ``length_m`` [m], ``gamma``; the
    controller's ``motor_limit`` and zero-order hold ``hold_s`` [s])."""

    length_m: pydantic.PositiveFloat = RIG_LENGTH  # pendulum length l [m]
    gamma: pydantic.NonNegativeFloat = 0.03  # nondimensional damping gamma = c / (m w_n) [1]
    motor_limit: pydantic.PositiveFloat = 0.3  # largest |u|, u = motor torque / m g l [1]
    hold_s: pydantic.PositiveFloat = SAMPLE_PERIOD  # the controller's zero-order hold [s] (1 ms on the rig)
    tdf_gain: pydantic.NonNegativeFloat = 0.1  # gain k of the TDF controller, Eq. 6.10 [1]
    amplitude_m: pydantic.PositiveFloat = 0.01  # shaker displacement amplitude A
    high_frequency_hz: pydantic.PositiveFloat = 2.2  # forcing frequency at the start and end of the schedule
    low_frequency_hz: pydantic.PositiveFloat = 1.4  # lowest forcing frequency of the schedule
    ramp: Ramp = Ramp(name="noise", hold_s=5.0, down_s=8.0, up_s=8.0, end_hold_s=5.0)  # the frequency schedule
    noise_fraction: pydantic.NonNegativeFloat = 0.1  # half-width / motor limit
    noise_on: tuple[Literal["control", "excitation"], ...] = pydantic.Field(
        ("control", "excitation"), min_length=1)  # where the noise acts: on the control u, or on the excitation
    controllers: tuple[Literal["none", "tdf"], ...] = pydantic.Field(
        ("none", "tdf"), min_length=1)  # the controllers run
    realisations: int = pydantic.Field(10, ge=1, le=10_000)  # noise realisations per controller and noise place
    save_interval_s: pydantic.PositiveFloat = 0.01  # sampling of the stored histories, a multiple of the 1 ms step
    seed: int = pydantic.Field(20240610, ge=0)  # seed of the noise (+1 for the excitation noise)

    @pydantic.field_validator("noise_on", "controllers")
    @classmethod
    def _distinct(cls, values: tuple, info: pydantic.ValidationInfo) -> tuple:
        what = {"noise_on": "where the noise goes", "controllers": "a controller"}[info.field_name]
        return distinct(values, what)  # each item is one coordinate of the Dataset

    @pydantic.field_validator("save_interval_s", "hold_s")
    @classmethod
    def _whole_steps(cls, value: float) -> float:
        return whole_steps(value)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the runs with noise on ``noise_on[0]``."""
        return _maintenance(self, self.noise_on[0]).model_parameters()


def _maintenance(config: NoiseConfig, where: str) -> MaintenanceConfig:
    half_width = config.noise_fraction * config.motor_limit
    return MaintenanceConfig(
        length_m=config.length_m, gamma=config.gamma, motor_limit=config.motor_limit, hold_s=config.hold_s,
        tdf_gain=config.tdf_gain,
        high_frequency_hz=config.high_frequency_hz, low_frequency_hz=config.low_frequency_hz,
        amplitudes_m=(config.amplitude_m,), ramps=(config.ramp,), controllers=config.controllers,
        control_noise=half_width if where == "control" else 0.0,
        excitation_noise=half_width if where == "excitation" else 0.0,
        realisations=config.realisations, save_interval_s=config.save_interval_s,
        seed=config.seed + (0 if where == "control" else 1))


@register
class TdfNoise:
    id = "fig6.10"
    title = "TDF keeps the rotation under 2.2 -> 1.4 -> 2.2 Hz with 10 % noise on the control or the excitation"
    Config = NoiseConfig

    def quick_config(self) -> NoiseConfig:
        return NoiseConfig(realisations=4, save_interval_s=0.02)

    def run(self, config: NoiseConfig, *, workers: int) -> xr.Dataset:
        parts = [maintenance_dataset(_maintenance(config, where), workers=workers).squeeze(["amplitude", "ramp"])
                 for where in config.noise_on]
        ds = xr.concat(parts, dim="noise_on", combine_attrs="drop_conflicts", coords="minimal",
                       data_vars="all", compat="override")
        ds = ds.assign_coords(noise_on=("noise_on", list(config.noise_on),
                                        {"units": "1", "long_name": "where the noise is added"}))
        ds["noise_half_width"] = ((), config.noise_fraction * config.motor_limit,
                                  {"units": "1", "long_name": "half-width of the uniform noise"})
        return ds.assign_attrs(provenance(config, seed=config.seed))

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        out: dict[str, Quantity] = {}
        for where in ds["noise_on"].values:
            for c in ds["controller"].values:
                sel = ds.sel(noise_on=where, controller=c)
                kept = int(sel["kept_rotation"].sum())
                n = int(sel.sizes["realisation"])
                name = f"kept_rotation_{c}_noise_on_{where}"
                if c == "tdf":
                    out[name] = Quantity(None, kept / n, "1", None,
                                         claim=f"with 10 % noise on the {where} TDF keeps the rotation in at least "
                                               "9 of 10 realisations", ok=kept >= 0.9 * n)
                    out[f"tdf_mean_abs_u_noise_on_{where}"] = Quantity(
                        None, float(sel["mean_abs_u"].mean()), "1", None, basis="reported",
                        explanation="mean |u| of TDF with noise; the thesis prints none (the motor limit bounds it)")
                else:
                    out[name] = Quantity(None, kept / n, "1", None, basis="reported",
                                         explanation=f"uncontrolled with noise on the {where}: the share that keeps "
                                                     "rotating, beside the controlled one; no thesis statement")
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        cases = [(f"noise on the {w}", ds.sel(noise_on=w)) for w in ds["noise_on"].values]
        setup = setup_of(self, ds)
        c = setup.config
        ramp = f"{c.high_frequency_hz:g} -> {c.low_frequency_hz:g} -> {c.high_frequency_hz:g} Hz"
        runs = " vs ".join("uncontrolled" if name == "none" else str(name) for name in ds["controller"].values)
        return plot_cases(cases, setup.title("Fig. 6.10", f"rotation with {100 * c.noise_fraction:g} % noise, {ramp}, "
                                             f"A = {100 * c.amplitude_m:g} cm (realisation 0; "
                                             f"{runs})"))
