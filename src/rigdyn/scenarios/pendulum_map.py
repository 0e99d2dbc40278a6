"""Where the parametric pendulum can rotate: the share of rotating initial states over (p, w), and the fold.

At every point of a grid of forcing amplitudes p and frequencies w (nondimensional, Eq. 6.3) a grid of
initial states (theta, theta' / w_n) is run on the lane engine and classified as in Fig. 6.3; the map is
the share that ends in a period-1 rotation (either sense). Drawn over it: the fold of the period-1
rotation, where the stable rotation is born, found at every w by pseudo-arclength continuation in p
(:func:`rigdyn.pendulum.orbits.rotation_fold`, on the general hybrid-orbit continuation). Below the
fold no period-1 rotation exists, so no initial state can end in one. Both the map's points and the
folds are members of execute jobs.
"""

from __future__ import annotations

import math

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr

from rigdyn.config import Config, distinct
from rigdyn.core.system import Params, Variable
from rigdyn.execute import Axis, Execution, map_dataset, parameter_map_job
from rigdyn.execute.job import Job
from rigdyn.pendulum import presets
from rigdyn.pendulum.basins import cell_centres, pendulum_basins
from rigdyn.pendulum.model import PendulumParams, harmonic_forcing
from rigdyn.pendulum.orbits import FOLD_STEP, rotation_fold
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.registry import register

__all__ = ["RotationMap", "RotationMapConfig"]

ROTATING = (0, 1)  # basin labels of the clockwise and anticlockwise period-1 rotations (Fig. 6.3 classifier)
MAP_VARIABLES = (Variable("rotating_fraction", "1", "share of the initial-state grid that ends in a period-1 rotation"),
                 Variable("unclassified_fraction", "1", "share of the grid the classifier could not label"))
FOLD_VARIABLES = (Variable("fold_p", "1", "p at the fold of the period-1 rotation (NaN: no rotation found)"),)


class RotationMapConfig(Config):
    """The (p, w) grid, the initial-state grid at each point, and the continuation that finds each fold."""

    gamma: pydantic.NonNegativeFloat = 0.01  # nondimensional damping (Eq. 6.3)
    length_m: pydantic.PositiveFloat = presets.RIG_LENGTH  # pendulum length
    p_values: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        tuple(np.round(np.linspace(0.01, 0.2, 20), 6).tolist()), min_length=2)  # forcing amplitudes of the map
    w_values: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (1.7, 1.85, 2.0, 2.15, 2.3, 2.45, 2.6), min_length=1)  # forcing frequencies Omega / w_n of the map
    n_theta: int = pydantic.Field(24, ge=2, le=2000)  # initial angles per point
    n_velocity: int = pydantic.Field(24, ge=2, le=2000)  # initial velocities per point
    velocity_max: pydantic.PositiveFloat = 3.0  # the grid spans theta' / w_n in [-max, max]
    periods: int = pydantic.Field(100, ge=8)  # forcing periods per run
    steps_per_period: int = pydantic.Field(100, ge=10)  # RK4 steps per forcing period
    record: int = pydantic.Field(16, ge=4)  # last periods handed to the classifier
    continuation_from_p: tuple[pydantic.PositiveFloat, ...] = (0.3, 0.5, 0.8)  # where to look for a rotation
    continuation_step: pydantic.PositiveFloat = FOLD_STEP  # initial arclength step (scaled theta, omega, p)

    @pydantic.field_validator("p_values", "w_values")
    @classmethod
    def _distinct(cls, values: tuple[float, ...]) -> tuple[float, ...]:
        return distinct(values, "a value > 0")

    @pydantic.model_validator(mode="after")
    def _record_fits(self):
        self.require_order("record", "periods", strict=True, unit="forcing periods")
        return self

    def pendulum(self) -> PendulumParams:
        """The pendulum of the rig at this damping and length."""
        return presets.rig(self.gamma, self.length_m)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the runs: the pendulum and the forcing at the grid's first point."""
        pendulum = self.pendulum()
        return {"pendulum": pendulum,
                "forcing": harmonic_forcing(self.p_values[0], w=self.w_values[0], pendulum=pendulum)}


def map_points(config: RotationMapConfig, values: dict[str, np.ndarray], members: np.ndarray,
               seed: int) -> dict[str, np.ndarray]:
    """The rotating share of the initial-state grid at each (p, w) of ``values``."""
    pendulum = config.pendulum()
    theta, velocity = cell_centres(config.n_theta, config.n_velocity, config.velocity_max)
    out = {v.name: np.empty(len(members)) for v in MAP_VARIABLES}
    for i, (p, w) in enumerate(zip(values["p"], values["w"])):
        basins = pendulum_basins(pendulum, harmonic_forcing(float(p), w=float(w), pendulum=pendulum), theta,
                                 velocity * pendulum.natural_frequency, periods=config.periods,
                                 steps_per_period=config.steps_per_period, record=config.record + 1, workers=1)
        out["rotating_fraction"][i] = sum(basins.fraction(k).proportion for k in ROTATING)
        out["unclassified_fraction"][i] = basins.fraction(-1).proportion
    return out


def fold_members(config: RotationMapConfig, members: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """The fold p of the period-1 rotation at each w of ``members`` (indices into ``w_values``)."""
    pendulum = config.pendulum()
    folds = np.full(len(members), np.nan)
    for i, member in enumerate(members):  # from a stable rotation at the first amplitude that has one
        folds[i] = rotation_fold(pendulum, config.w_values[int(member)], p_from=config.continuation_from_p,
                                 step=config.continuation_step).p
    return {"fold_p": folds}


@register
class RotationMap:
    id = "map.pendulum_rotation"
    title = "Where the parametric pendulum rotates: rotating share of initial states over (p, w), with the fold"
    Config = RotationMapConfig

    def quick_config(self) -> RotationMapConfig:
        return RotationMapConfig(p_values=(0.02, 0.035, 0.05, 0.065, 0.08, 0.1, 0.12), w_values=(2.0, 2.6),
                                 n_theta=12, n_velocity=12, periods=60)

    def run(self, config: RotationMapConfig, *, workers: int, execution: Execution | None = None) -> xr.Dataset:
        execution = execution or Execution.local(workers)
        p = Axis(name="p", values=config.p_values, unit="1", long_name="forcing amplitude p")
        w = Axis(name="w", values=config.w_values, unit="1", long_name="forcing frequency w = Omega / w_n")
        ds = map_dataset(execution.run(parameter_map_job(
            "rotation_map", config, p, w, members_per_point=1, seed=0, run_members=map_points,
            variables=MAP_VARIABLES))).isel(replica=0, drop=True)
        folds = execution.run(Job("rotation_folds", config, members=len(config.w_values), seed=0,
                                  run_chunk=fold_members, variables=FOLD_VARIABLES)).arrays["fold_p"]
        ds["fold_p"] = xr.Variable(("w",), folds, {"units": "1", "long_name": FOLD_VARIABLES[0].long_name})
        return ds.assign_attrs(provenance(config))

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        p = ds["p"].values
        step = float(np.max(np.diff(p)))
        rotating = ds["rotating_fraction"].transpose("w", "p").values > 0
        folds = ds["fold_p"].values
        below = [bool(np.all(~rotating[i][p < fold - step])) for i, fold in enumerate(folds) if np.isfinite(fold)]
        rows_above = [i for i, fold in enumerate(folds) if np.isfinite(fold) and np.sum(p > fold) >= 3]
        above = [bool(np.any(rotating[i][p > folds[i]])) for i in rows_above]
        return {
            "no_rotation_below_fold_rows": Quantity(
                None, float(np.mean(below)) if below else math.nan, "1", None, basis="claim",
                claim=f"at every w, no initial state rotates at a p more than one grid step ({step:g}) below the "
                      "fold of the period-1 rotation found by continuation",
                ok=bool(below and all(below))),
            "rotation_above_fold_rows": Quantity(
                None, float(np.mean(above)) if above else math.nan, "1", None, basis="claim",
                claim="at every w whose fold lies at least three grid steps below the grid's top, some initial "
                      "states rotate above the fold",
                ok=bool(above and all(above))),
            "folds_found": Quantity(
                None, float(np.sum(np.isfinite(folds))), "1", None, basis="reported",
                explanation=f"of {folds.size} frequencies, those at which a stable period-1 rotation was found at "
                            "one of the continuation's starting amplitudes and followed to its fold"),
        }

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        figure = matplotlib.figure.Figure(figsize=(6.5, 4.6), layout="constrained")
        ax = figure.add_subplot()
        share = ds["rotating_fraction"].transpose("p", "w")
        mesh = ax.pcolormesh(ds["w"], ds["p"], share.values, cmap="viridis", vmin=0.0, shading="nearest")
        figure.colorbar(mesh, ax=ax, label="rotating share of the initial states [1]")
        ax.plot(ds["w"], ds["fold_p"], "w--o", lw=1.5, ms=4, mec="k", label="fold of the period-1 rotation")
        ax.set(xlabel="forcing frequency w = Omega / w_n [1]", ylabel="forcing amplitude p [1]",
               title="parametric pendulum: where it rotates")
        ax.legend(loc="upper left", fontsize=8)
        return figure
