"""Where the wave-excited pendulum rotates: probability of rotation over (p, w_r), with and without control.

At every point of a grid of forcing amplitudes p and wave cut-off frequencies w_r [rad/s], an ensemble
of realisations of the scaled Pierson-Moskowitz wave (Table 6.1's construction, r components, random
phases and initial states) drives the pendulum for a run of rig time, once without control and once
with the wait-and-act controller on the same wave and start (:mod:`rigdyn.pendulum.study`). A run
rotates when its rotation number R > 0.5 (the study's measure); the map is the share that rotates,
with Wilson intervals. The Table 6.1 rows are marked on it. The realisations are the members of one
execute job, so the map is chunked, resumed and run on Dask like Fig. 6.23's study.
"""

from __future__ import annotations

import math

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr

from rigdyn.analysis.statistics import proportion_interval
from rigdyn.config import Config, distinct
from rigdyn.core.system import Params, Variable
from rigdyn.errors import ConfigError
from rigdyn.execute import Axis, Execution, map_dataset, parameter_map_job
from rigdyn.pendulum.model import RIG_LENGTH
from rigdyn.pendulum.study import ROTATING, ControlConfig, WaveCaseConfig, wave_case_chunk
from rigdyn.pendulum.waves import WAVE_GAMMA
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.registry import register
from rigdyn.waves import table_6_1

__all__ = ["WaveRotationMap", "WaveRotationMapConfig"]

VARIABLES = (Variable("rotation_uncontrolled", "1", "rotation number R without control (Eq. 6.16; NaN: no wave)"),
             Variable("rotation_controlled", "1", "rotation number R with wait-and-act control (NaN: no wave)"))
VARIANTS = ("uncontrolled", "controlled")


class WaveRotationMapConfig(Config):
    """The (p, w_r) grid, the realisations at each point, and the runs (as Fig. 6.23's study)."""

    p_values: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (0.02, 0.05, 0.08, 0.12, 0.16, 0.2, 0.25, 0.3), min_length=1)  # forcing amplitudes p of the grid [1]
    cutoffs_rad_s: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (40.0, 60.0, 100.0, 150.0), min_length=1)  # wave cut-off frequencies w_r of the grid (rig time)
    components: int = pydantic.Field(10, ge=2, le=1000)  # wave components r at every point
    gain_per_s2: pydantic.NonNegativeFloat = 10.0  # wait-and-act gain k of Table 6.1
    control: ControlConfig = ControlConfig()  # the controller's readings, as in fig6.23
    realisations: int = pydantic.Field(100, ge=2, le=1_000_000)  # wave realisations per grid point
    gamma: pydantic.NonNegativeFloat = WAVE_GAMMA  # nondimensional damping gamma = c / (m w_n) [1]
    length_m: pydantic.PositiveFloat = RIG_LENGTH  # pendulum length l
    duration_s: pydantic.PositiveFloat = 100.0  # rig time of each run
    step_s: pydantic.PositiveFloat = 1e-3  # fixed integration step (rig time), the controller's hold
    confidence: float = pydantic.Field(0.95, gt=0.0, lt=1.0)  # level of the Wilson intervals [1]
    seed: int = pydantic.Field(6023, ge=0)  # seed of the waves' phases and the initial states

    @pydantic.field_validator("p_values", "cutoffs_rad_s")
    @classmethod
    def _distinct(cls, values: tuple[float, ...]) -> tuple[float, ...]:
        return distinct(values, "a value > 0")

    @pydantic.model_validator(mode="after")
    def _step_fits(self):
        self.require_order("step_s", "duration_s", unit="s")
        return self

    def case(self, p: float, cutoff: float) -> WaveCaseConfig:
        """The wave case of one grid point (its scaled wave, pendulum, controller and run)."""
        return WaveCaseConfig(case="map", p=float(p), cutoff_rad_s=float(cutoff), components=self.components,
                              gain=self.gain_per_s2, control=self.control, gamma=self.gamma, length_m=self.length_m,
                              duration_s=self.duration_s, step_s=self.step_s)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the runs at the grid's first point (the grid sets p and w_r)."""
        first = self.case(self.p_values[0], self.cutoffs_rad_s[0])
        return {"pendulum": first.pendulum(), "wave": first.wave(), "control": first.controller()}


def map_members(config: WaveRotationMapConfig, values: dict[str, np.ndarray], members: np.ndarray,
                seed: int) -> dict[str, np.ndarray]:
    """R of the members (uncontrolled and controlled), point by point; NaN where the wave cannot be scaled."""
    out = {v.name: np.full(len(members), np.nan) for v in VARIABLES}
    points = np.column_stack([values["p"], values["cutoff"]])
    for point in np.unique(points, axis=0):
        rows = np.flatnonzero(np.all(points == point, axis=1))
        try:
            case = config.case(*point)
            case.wave()
        except ConfigError:  # this (p, w_r, r) gives no scaled wave: the point stays NaN
            continue
        chunk = wave_case_chunk(case, np.asarray(members)[rows], seed)
        out["rotation_uncontrolled"][rows] = chunk["rotation_uncontrolled"]
        out["rotation_controlled"][rows] = chunk["rotation_controlled"]
    return out


@register
class WaveRotationMap:
    id = "map.wave_pendulum_rotation"
    title = "Wave-excited pendulum: probability of rotation over (p, w_r) without and with wait-and-act control"
    Config = WaveRotationMapConfig

    def quick_config(self) -> WaveRotationMapConfig:
        return WaveRotationMapConfig(p_values=(0.06, 0.18, 0.3), cutoffs_rad_s=(60.0, 150.0), realisations=12,
                                     duration_s=40.0)

    def run(self, config: WaveRotationMapConfig, *, workers: int,
            execution: Execution | None = None) -> xr.Dataset:
        execution = execution or Execution.local(workers)
        p = Axis(name="p", values=config.p_values, unit="1", long_name="forcing amplitude p")
        cutoff = Axis(name="cutoff", values=config.cutoffs_rad_s, unit="rad/s", long_name="wave cut-off frequency w_r")
        ds = map_dataset(execution.run(parameter_map_job(
            "wave_rotation_map", config, p, cutoff, members_per_point=config.realisations, seed=config.seed,
            run_members=map_members, variables=VARIABLES)))
        for variant in VARIANTS:
            r = ds[f"rotation_{variant}"]
            rotating = (r > ROTATING).sum("replica").values
            judged = r.notnull().sum("replica").values
            estimates = [[proportion_interval(int(k), int(n), confidence=config.confidence) if n else None
                          for k, n in zip(row_k, row_n)] for row_k, row_n in zip(rotating, judged)]
            for field in ("proportion", "low", "high"):
                ds[f"rotating_{variant}_{field}"] = xr.Variable(("cutoff", "p"), [
                    [math.nan if e is None else getattr(e, field) for e in row] for row in estimates], {
                    "units": "1", "long_name": f"share of runs with R > {ROTATING} ({variant}; {field})"})
        return ds.assign_attrs(provenance(config, seed=config.seed))

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        before, after = ds["rotating_uncontrolled_proportion"].values, ds["rotating_controlled_proportion"].values
        scaled = np.isfinite(before) & np.isfinite(after)
        worse = scaled & (ds["rotating_controlled_high"].values < ds["rotating_uncontrolled_low"].values)
        better = scaled & (ds["rotating_controlled_low"].values > ds["rotating_uncontrolled_high"].values)
        gain = after - before
        return {
            "control_never_lowers_rotation": Quantity(
                None, float(np.sum(worse)), "1", None, basis="claim",
                claim="at no grid point does the wait-and-act controller lower the share of rotating runs beyond "
                      "the two Wilson intervals (reproduced: points where it does)",
                ok=bool(scaled.any() and not worse.any())),
            "points_where_control_helps": Quantity(
                None, float(np.sum(better)), "1", None, basis="reported",
                explanation="grid points where the controlled share's interval lies above the uncontrolled one's"),
            "largest_gain_in_rotating_share": Quantity(
                None, float(np.nanmax(gain)) if scaled.any() else math.nan, "1", None, basis="reported",
                explanation="largest rise of the rotating share (controlled minus uncontrolled) on the grid"),
            "points_without_a_wave": Quantity(
                None, float(np.sum(~scaled)), "1", None, basis="reported",
                explanation="grid points whose (p, w_r, r) gives no scaled wave (the scaling of Table 6.1 does not "
                            "hold there): not run"),
        }

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        figure = matplotlib.figure.Figure(figsize=(11, 4.2), layout="constrained")
        rows = table_6_1()
        for i, variant in enumerate(VARIANTS):
            ax = figure.add_subplot(1, 2, i + 1)
            mesh = ax.pcolormesh(ds["p"], ds["cutoff"], ds[f"rotating_{variant}_proportion"].values, cmap="viridis",
                                 vmin=0.0, vmax=1.0, shading="nearest")
            ax.plot([r.p for r in rows.values()], [r.cutoff_rad_s for r in rows.values()], "w^", mec="k", ms=7,
                    label="Table 6.1 cases")
            ax.set(xlabel="forcing amplitude p [1]", ylabel="wave cut-off frequency w_r [rad/s]", yscale="log",
                   title=f"{variant}: share of runs with R > {ROTATING}",
                   xlim=(float(ds["p"].min()) * 0.8, float(ds["p"].max()) * 1.1))
            ax.set_yticks(ds["cutoff"].values, [f"{c:g}" for c in ds["cutoff"].values])
            ax.legend(loc="upper right", fontsize=8)
        figure.colorbar(mesh, ax=figure.axes, label="share of rotating runs [1]")
        return figure
