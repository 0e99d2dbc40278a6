"""Fig. 6.7: velocity-comparison initiation (Eqs. 6.6-6.7) at 2 Hz and 1.6 Hz, p = 0.2.

The references are the velocities of the computed period-1 orbit at theta = 0 and pi (not typed in).
The orbit at 2 Hz, p = 0.2, gamma = 0.03 is also the check of the model against the rig: the thesis
measured |theta'| = 16.12 rad/s at theta = 0 and 10.3 rad/s at theta = pi (section 6.5.2); the
tolerance is 5 % of each (the acceptance bound: the rig's p and damping are not known better). The
spec's model values (15.72, 9.96) are checked too. The law as printed (Eq. 6.7) brakes; the working
law pumps (spec): both run.
"""

from __future__ import annotations

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.scenarios.base import Quantity, setup_of
from rigdyn.scenarios._pendulum_trials import (ControllerName, InitiationConfig, initiation_metrics,
                                                  plot_examples, run_initiation, success_name)
from rigdyn.scenarios.registry import register

THESIS_VELOCITY = {"bottom": 16.12, "top": 10.3}  # rad/s, rig at 2 Hz (thesis section 6.5.2)
SPEC_MODEL_VELOCITY = {"bottom": 15.72, "top": 9.96}  # rad/s, the model (spec), printed to 0.01


class VelocityComparisonConfig(InitiationConfig):
    """Fig. 6.7 setup: velocity comparison (working and printed sign) at 2 Hz and 1.6 Hz, p = 0.2."""

    controllers: tuple[ControllerName, ...] = pydantic.Field(
        ("velocity_comparison", "velocity_comparison_literal"), min_length=1)
    frequencies_hz: tuple[pydantic.PositiveFloat, ...] = pydantic.Field((2.0, 1.6), min_length=1)
    p_values: tuple[pydantic.PositiveFloat, ...] = pydantic.Field((0.2,), min_length=1)
    save_interval_s: pydantic.PositiveFloat = 0.01


@register
class VelocityComparisonInitiation:
    id = "fig6.7"
    title = "Velocity-comparison initiation at 2 Hz and 1.6 Hz with references from the period-1 orbit"
    Config = VelocityComparisonConfig

    def quick_config(self) -> VelocityComparisonConfig:
        return VelocityComparisonConfig(trials=8, duration_s=20.0, save_interval_s=0.02)

    def run(self, config: VelocityComparisonConfig, *, workers: int) -> xr.Dataset:
        return run_initiation(config, workers=workers, examples=True)

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        out = initiation_metrics(ds)
        freqs, ps = ds["frequency"].values, ds["p"].values
        if np.isclose(freqs, 2.0).any() and np.isclose(ps, 0.2).any() and np.isclose(float(ds["gamma"]), 0.03):
            at = dict(frequency=int(np.argmin(np.abs(freqs - 2.0))), p=int(np.argmin(np.abs(ps - 0.2))))
            for where in ("bottom", "top"):
                v = float(ds[f"orbit_velocity_{where}"].isel(at))
                out[f"velocity_at_{where}_rad_s"] = Quantity(
                    THESIS_VELOCITY[where], v, "rad/s", 0.05 * THESIS_VELOCITY[where], basis="predicted",
                    claim="measured on the rig (section 6.5.2)",
                    tolerance_reason="5 % of the measured value: the rig's p and damping are not known better")
                out[f"velocity_at_{where}_model_rad_s"] = Quantity(
                    None, v, "rad/s", None, claim=f"the model's period-1 rotation passes theta = "
                    f"{'0' if where == 'bottom' else 'pi'} at {SPEC_MODEL_VELOCITY[where]} rad/s (spec)",
                    ok=abs(v - SPEC_MODEL_VELOCITY[where]) <= 0.005)
        controllers = list(ds["controller"].values)
        if {"velocity_comparison", "velocity_comparison_literal"} <= set(controllers):
            for f in freqs:
                for p in ps:
                    working = out[success_name("velocity_comparison", float(f), float(p))].reproduced
                    printed = out[success_name("velocity_comparison_literal", float(f), float(p))].reproduced
                    out[f"velocity_comparison_printed_minus_working_f{f:.1f}_p{p:g}"] = Quantity(
                        None, printed - working, "1", None,
                        claim="Eq. 6.7 as printed brakes: it initiates less often than the pumping sign (spec)",
                        ok=printed < working)
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        return plot_examples(ds, setup_of(self, ds).title("Fig. 6.7",
                                                          "velocity-comparison initiation (trial 0 of each case)"))
