"""Fig. 6.4: bang-bang initiation (Eq. 6.5, k = 0.3 at the motor limit) at 2 Hz and 1.6 Hz, p = 0.2.

The thesis shows one trial each (the volts of its shaker are not converted to p; the spec fixes p =
0.2): success at 2 Hz, failure at 1.6 Hz. Here 40 trials from near rest per case give the rates, with
the switch-off after the first full revolution ("immediate") and, as an option, when the state comes
near the period-1 orbit. The figure shows trial 0 of each.
"""

from __future__ import annotations

import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.scenarios.base import Quantity, setup_of
from rigdyn.scenarios._pendulum_trials import (ControllerName, InitiationConfig, initiation_metrics,
                                                  plot_examples, run_initiation)
from rigdyn.scenarios.registry import register


class BangBangConfig(InitiationConfig):
    """Fig. 6.4 setup: bang-bang with both switch-off rules at 2 Hz and 1.6 Hz, p = 0.2."""

    controllers: tuple[ControllerName, ...] = pydantic.Field(("bang_bang", "bang_bang_orbit"), min_length=1)
    frequencies_hz: tuple[pydantic.PositiveFloat, ...] = pydantic.Field((2.0, 1.6), min_length=1)
    p_values: tuple[pydantic.PositiveFloat, ...] = pydantic.Field((0.2,), min_length=1)
    save_interval_s: pydantic.PositiveFloat = 0.01


@register
class BangBangInitiation:
    id = "fig6.4"
    title = "Bang-bang initiation of rotation at 2 Hz (works) and 1.6 Hz (fails), p = 0.2"
    Config = BangBangConfig

    def quick_config(self) -> BangBangConfig:
        return BangBangConfig(trials=8, duration_s=20.0, save_interval_s=0.02)

    def run(self, config: BangBangConfig, *, workers: int) -> xr.Dataset:
        return run_initiation(config, workers=workers, examples=True)

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        return initiation_metrics(ds)

    def plot(self, ds: xr.Dataset) -> Figure:
        return plot_examples(ds, setup_of(self, ds).title("Fig. 6.4", "bang-bang initiation (trial 0 of each case)"))
