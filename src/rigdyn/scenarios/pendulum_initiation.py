"""Initiation table: success rate and mean |u| per controller x forcing frequency x p (spec).

Every controller starts every trial from theta0 ~ U(-0.05, 0.05) rad, theta'0 = 0, at a random forcing
phase (the same draws for every controller); a trial succeeds when its last ``window_s`` seconds are a
period-1 rotation. Success rates come with 95 % Wilson intervals, mean |u| (time average of |u|, u =
motor torque / m g l) with t intervals. Velocity comparison runs with the latest-passage rule (default)
and with the spec's halves rule (see :mod:`rigdyn.scenarios._pendulum_trials`).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.plots import pendulum as plots
from rigdyn.scenarios._pendulum_trials import InitiationConfig, initiation_metrics, run_initiation
from rigdyn.scenarios.base import Quantity
from rigdyn.scenarios.registry import register


@register
class InitiationTable:
    id = "pendulum_initiation"
    title = "Initiation of rotation from near rest: success rate and mean |u| per controller, frequency and p"
    Config = InitiationConfig

    def quick_config(self) -> InitiationConfig:
        return InitiationConfig(trials=4, duration_s=15.0, p_values=(0.2,), save_interval_s=0.1)

    def run(self, config: InitiationConfig, *, workers: int) -> xr.Dataset:
        return run_initiation(config, workers=workers, examples=False)

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        return initiation_metrics(ds)

    def plot(self, ds: xr.Dataset) -> Figure:
        controllers = [str(c) for c in ds["controller"].values]
        fig = Figure(figsize=(3.2 * min(len(controllers), 3), 2.6 * ((len(controllers) + 2) // 3) + 0.4))
        axes = np.atleast_1d(fig.subplots((len(controllers) + 2) // 3, min(len(controllers), 3))).ravel()
        rows = [f"{f:g} Hz" for f in ds["frequency"].values]
        cols = [f"p = {p:g}" for p in ds["p"].values]
        for ax, c in zip(axes, controllers):
            sel = ds.sel(controller=c)
            u = float(np.nanmean(sel["mean_abs_u_mean"].values))
            plots.success_table(ax, sel["success_rate"].values, sel["success_low"].values,
                                sel["success_high"].values, rows, cols, title=f"{c} (mean |u| {u:.3f})")
        for ax in axes[len(controllers):]:
            ax.set_axis_off()
        fig.suptitle(f"Initiation from rest, {ds.sizes['trial']} trials per cell", fontsize=10)
        fig.tight_layout()
        return fig
