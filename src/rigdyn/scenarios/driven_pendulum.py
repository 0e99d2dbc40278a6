"""Example scenario: the damped driven pendulum on both integrators.

Not a thesis figure: it checks the engine end to end. An ensemble of members from seeded random
initial states runs on the fixed-step engine and again, member by member, on the event-accurate
integrator; in the small-amplitude limit the steady response must match the linear closed form
a / sqrt((g/l - w^2)^2 + (c w)^2).
"""

from __future__ import annotations

import json

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config
from rigdyn.core.random import member_keys, uniforms
from rigdyn.examples.driven_pendulum import DrivenPendulumParams, driven_pendulum
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.solve import solve
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.registry import register

PositiveFloat = pydantic.PositiveFloat


class DrivenPendulumConfig(Config):
    """Configuration of the driven-pendulum example (SI units)."""

    members: int = pydantic.Field(100, ge=1, le=1_000_000)  # ensemble members, each from a random initial state
    # the default drive is chaotic: any two correct integrators drift apart over long runs, so the
    # comparison uses a short horizon
    duration_s: PositiveFloat = 20.0  # simulated time of each member
    step_s: PositiveFloat = 1e-3  # fixed step of the ensemble engine
    damping_per_s: float = pydantic.Field(0.2, ge=0.0)  # viscous damping per unit inertia c
    stiffness_per_s2: PositiveFloat = 1.0  # g / l [1/s^2]
    drive_amplitude_rad_s2: float = pydantic.Field(1.2, ge=0.0)  # forcing amplitude a
    drive_frequency_rad_s: PositiveFloat = 2.0 / 3.0  # forcing angular frequency w
    linear_drive_amplitude_rad_s2: PositiveFloat = 1e-4  # small forcing amplitude of the linear-response check
    rtol: PositiveFloat = 1e-11  # relative tolerance of the reference runs (absolute: rtol / 10) [1]
    seed: int = 0  # seed of the members' initial states

    @pydantic.model_validator(mode="after")
    def _step_fits(self):
        self.require_order("step_s", "duration_s", unit="s")  # at least one step
        return self

    def model_parameters(self) -> dict[str, DrivenPendulumParams]:
        """The parameter set of the ensemble and of its reference runs."""
        return {"pendulum": DrivenPendulumParams(self.damping_per_s, self.stiffness_per_s2,
                                                 self.drive_amplitude_rad_s2, self.drive_frequency_rad_s)}


@register
class DrivenPendulum:
    id = "driven_pendulum"
    title = "Example: damped driven pendulum, ensemble engine against the event-accurate integrator"
    Config = DrivenPendulumConfig

    def quick_config(self) -> DrivenPendulumConfig:
        return DrivenPendulumConfig(members=20)

    def run(self, config: DrivenPendulumConfig, *, workers: int) -> xr.Dataset:
        params = DrivenPendulumParams(config.damping_per_s, config.stiffness_per_s2,
                                      config.drive_amplitude_rad_s2, config.drive_frequency_rad_s)
        system = driven_pendulum(params)
        keys = member_keys(config.seed, config.members)
        x0 = np.column_stack([uniforms(keys, 0, 0, -np.pi, np.pi), uniforms(keys, 1, 0, -1.0, 1.0)])
        n_steps = int(round(config.duration_s / config.step_s))
        ens = simulate_ensemble(system, x0, (0.0, config.duration_s), config.step_s, save_every=n_steps,
                                workers=workers, seed=config.seed)
        reference = np.array([solve(system, x, (0.0, config.duration_s), save_at=[config.duration_s],
                                    rtol=config.rtol, atol=config.rtol * 0.1).x[-1] for x in x0])
        # small-amplitude limit: amplitude of theta over the last five drive periods
        linear = driven_pendulum(params.replace(drive_amplitude=config.linear_drive_amplitude_rad_s2))
        period = 2 * np.pi / config.drive_frequency_rad_s
        t_end = 60.0 / max(config.damping_per_s, 1e-2)  # transient decays as exp(-c t / 2): e^-30
        window = np.linspace(t_end - 5 * period, t_end, 2001)
        small = solve(linear, [0.0, 0.0], (0.0, t_end), save_at=window, rtol=1e-11, atol=1e-14)

        ds = ens.to_xarray().drop_vars(["theta", "omega"])
        ds["theta_event_accurate"] = ("member", reference[:, 0], {"units": "rad", "long_name": "final angle, DP5(4)"})
        ds["omega_event_accurate"] = ("member", reference[:, 1],
                                      {"units": "rad/s", "long_name": "final angular velocity, DP5(4)"})
        ds["theta_small"] = xr.DataArray(small["theta"], dims="time_small",
                                         attrs={"units": "rad", "long_name": "angle, small drive"})
        ds = ds.assign_coords(time_small=("time_small", window, {"units": "s", "long_name": "time, small drive"}))
        ds.attrs.update(provenance(config, seed=config.seed))
        ds.attrs["linear_drive_amplitude"] = config.linear_drive_amplitude_rad_s2
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        p = DrivenPendulumParams(**json.loads(ds.attrs["parameters"]))
        a, w = ds.attrs["linear_drive_amplitude"], p.drive_frequency
        closed_form = a / np.hypot(p.stiffness - w ** 2, p.damping * w)
        t, theta = ds["time_small"].values, ds["theta_small"].values
        basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
        cos_part, sin_part, _ = np.linalg.lstsq(basis, theta, rcond=None)[0]
        amplitude = float(np.hypot(cos_part, sin_part))
        gap = float(np.max(np.abs(ds["theta_final"] - ds["theta_event_accurate"])))
        return {
            "ensemble_vs_event_accurate_max_rad": Quantity(
                None, gap, "rad", None, claim="RK4 at the configured step matches DP5(4) within 1e-6 rad (short horizon: the drive is chaotic)",
                ok=gap < 1e-6),
            "linear_amplitude_relative_error": Quantity(
                None, abs(amplitude / closed_form - 1.0), "1", None, ok=abs(amplitude / closed_form - 1.0) <= 1e-6,
                claim="at small amplitude the steady response is the linear oscillator's closed form to 1e-6"),
        }

    def plot(self, ds: xr.Dataset) -> Figure:
        fig = Figure(figsize=(9, 3.5))
        left, right = fig.subplots(1, 2)
        left.plot(ds["theta_event_accurate"], ds["theta_final"], ".")
        left.set(xlabel="final angle, DP5(4) [rad]", ylabel="final angle, RK4 ensemble [rad]")
        right.plot(ds["time_small"], ds["theta_small"])
        right.set(xlabel="time [s]", ylabel="angle [rad]",
                  title=f"small drive ({float(ds.attrs['linear_drive_amplitude']):g}): steady response")
        fig.tight_layout()
        return fig

