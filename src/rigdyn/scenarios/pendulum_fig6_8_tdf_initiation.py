"""Fig. 6.8: initiation by time-delayed feedback with multi-switching (Eqs. 6.9-6.10) at 2.5 and 2 Hz.

The default is the symmetric law u = k sgn(theta') (2 pi - |theta(t) - theta(t - T)|), k = 0.1, T the
current forcing period; Eq. 6.10 as printed, u = k sgn(theta') (theta(t - T) - theta(t) + 2 pi), runs
beside it: it regulates only anticlockwise rotation (on a clockwise rotation the bracket is 4 pi and
the motor pushes on without bound). History before t = 0: the start continued at its initial velocity.
"""

from __future__ import annotations

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.scenarios.base import Quantity, setup_of
from rigdyn.scenarios._pendulum_trials import (ControllerName, InitiationConfig, initiation_metrics,
                                                  plot_examples, run_initiation)
from rigdyn.scenarios.registry import register


class TdfInitiationConfig(InitiationConfig):
    """Fig. 6.8 setup: TDF (symmetric and as printed) at 2.5 Hz and 2 Hz, p = 0.2."""

    controllers: tuple[ControllerName, ...] = pydantic.Field(("tdf", "tdf_literal"), min_length=1)
    frequencies_hz: tuple[pydantic.PositiveFloat, ...] = pydantic.Field((2.5, 2.0), min_length=1)
    p_values: tuple[pydantic.PositiveFloat, ...] = pydantic.Field((0.2,), min_length=1)
    save_interval_s: pydantic.PositiveFloat = 0.01


@register
class TdfInitiation:
    id = "fig6.8"
    title = "Time-delayed feedback initiates rotation at 2.5 Hz and 2 Hz (symmetric law; Eq. 6.10 as printed)"
    Config = TdfInitiationConfig

    def quick_config(self) -> TdfInitiationConfig:
        return TdfInitiationConfig(trials=8, duration_s=20.0, save_interval_s=0.02)

    def run(self, config: TdfInitiationConfig, *, workers: int) -> xr.Dataset:
        return run_initiation(config, workers=workers, examples=True)

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        out = initiation_metrics(ds)
        if "tdf_literal" in ds["controller"].values:
            direction = ds["direction"].sel(controller="tdf_literal").values
            clockwise = int(np.sum(direction < 0))
            anticlockwise = int(np.sum(direction > 0))
            out["tdf_literal_clockwise_successes"] = Quantity(
                None, clockwise, "1", None,
                claim="Eq. 6.10 as printed regulates only anticlockwise rotation: no trial ends in a clockwise "
                      "period-1 rotation, while some end anticlockwise (spec)", ok=clockwise == 0 and anticlockwise > 0)
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        return plot_examples(ds, setup_of(self, ds).title("Fig. 6.8", "TDF initiation (trial 0 of each case)"))
