"""Rotor response maps: where the rotor hits its snubber ring, over spin speed and unbalance or clearance.

Each row of a map is one upward sweep of the spin speed with continuation (as Table 5.3's sweep, at
the row's unbalance m rho or clearance gamma), classified step by step: no impact, period-n impacting,
persistent contact, or not periodic. Over each map is drawn the closed-form grazing speed of the
no-contact orbit (:func:`rigdyn.scenarios.rotor_common.grazing_speed`): below it the linear orbit
stays inside the clearance, so an upward sweep started there can first hit the ring only at the first
step past it. The rows are the members of one execute job, so a map is chunked over workers, runs on
Dask, and resumes from ``--out``.
"""

from __future__ import annotations

import math

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr

from rigdyn.analysis.bifurcation import ResponseKind, sweep
from rigdyn.config import FieldError
from rigdyn.core.system import Params, Variable
from rigdyn.execute import Execution
from rigdyn.execute.job import Job
from rigdyn.rotor.linear import linear_steady_state
from rigdyn.rotor.model import jeffcott_rotor
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.registry import register
from rigdyn.scenarios.rotor_common import RotorScenarioConfig, grazing_speed
from rigdyn.scenarios.rotor_fig5_14 import OBSERVABLES, SweepSettings

__all__ = ["RotorMapConfig", "RotorMaps", "response_class"]

# Classes drawn on the maps: 0 no impact, 1-4 period-n impacting (4: n >= 4), then the rest.
CLASSES = ("no impact", "period-1 impacting", "period-2 impacting", "period-3 impacting", "period >= 4 impacting",
           "persistent contact", "not periodic", "failed")
_NOT_PERIODIC = {ResponseKind.UNCLASSIFIED, ResponseKind.QUASI_PERIODIC, ResponseKind.CHAOTIC}
_MAPS = {"unbalance": ("unbalance", "kg m", "unbalance m rho"), "clearance": ("clearance", "m", "radial clearance")}


def response_class(kind: int, period: int) -> int:
    """The map class (an index into ``CLASSES``) of one classified sweep step."""
    kind = ResponseKind(int(kind))
    if kind == ResponseKind.NO_IMPACT:
        return 0
    if kind == ResponseKind.IMPACTING:
        return min(int(period), 4)
    if kind == ResponseKind.PERSISTENT_CONTACT:
        return 5
    return 6 if kind in _NOT_PERIODIC else 7


class RotorMapConfig(RotorScenarioConfig):
    """Two maps of the rig in ``rotor``: over (spin speed, unbalance) and over (spin speed, clearance).

    The unbalance rows change the imbalance mass at the rig's imbalance radius; the clearance rows keep
    the rig's unbalance. Every row sweeps ``omega_rad_s`` upwards from the no-contact orbit.
    """

    omega_rad_s: tuple[float, float, float] = (60.0, 94.0, 0.5)  # first, last, step of the spin speed
    unbalances_kg_m: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        tuple(np.round(np.linspace(5e-4, 1.6e-3, 12), 10).tolist()), min_length=1)  # m rho of the rows
    clearances_m: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        tuple(np.round(np.linspace(3e-4, 6.5e-4, 8), 10).tolist()), min_length=1)  # gamma of the rows
    sweep: SweepSettings = SweepSettings(transient_periods=150, sampling_periods=48, max_period=12,
                                         lyapunov_periods=0, points_per_period=16)

    @pydantic.field_validator("omega_rad_s")
    @classmethod
    def _a_grid(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        first, last, step = value
        if not (0 < first < last and 0 < step <= last - first):
            raise FieldError((), value, "[first, last, step] with 0 < first < last and 0 < step <= last - first "
                             "[rad/s]")
        return value

    @pydantic.model_validator(mode="after")
    def _clearances_hold_the_offset(self):
        offset = math.hypot(self.rig().offset_x_m, self.rig().offset_y_m)
        for i, gamma in enumerate(self.clearances_m):
            if not gamma > offset:
                raise FieldError(("clearances_m", i), gamma, f"a clearance > the static offset {offset:.6g} m "
                                 "of the rig (the rotor would rest on the ring)")
        return self

    def omegas(self) -> np.ndarray:
        """The spin speeds of every row [rad/s], ascending."""
        first, last, step = self.omega_rad_s
        return np.round(np.arange(first, last + 0.5 * step, step), 9)

    def row_params(self, row: int) -> Params:
        """The RotorParams of map row ``row`` (unbalance rows first, then clearance rows)."""
        first = float(self.omegas()[0])
        if row < len(self.unbalances_kg_m):
            rho = self.rig().imbalance_radius_m
            if not rho > 0:
                raise FieldError(("rotor", "imbalance_radius_m"), rho, "a radius > 0 [m] for the unbalance map")
            return self.rotor_params(omega=first, m=self.unbalances_kg_m[row] / rho)
        return self.rotor_params(omega=first, gamma=self.clearances_m[row - len(self.unbalances_kg_m)])

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the run: the rig at the first speed (the rows change m or gamma)."""
        return {"rotor": self.rotor_params(omega=float(self.omegas()[0]))}


def map_rows(config: RotorMapConfig, members: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """Run map rows ``members`` (each an upward sweep): classes, periods and impacts per speed."""
    omegas = config.omegas()
    out = {name: np.empty((len(members), omegas.size), dtype=float) for name in ("response", "period", "impacts")}
    for i, row in enumerate(members):
        params = config.row_params(int(row))
        result = sweep(jeffcott_rotor(params), "omega", omegas, linear_steady_state, unit="rad/s",
                       options=config.sweep.options(params.gamma), observables=OBSERVABLES)
        out["response"][i] = [response_class(k, n) for k, n in zip(result.kind, result.period)]
        out["period"][i] = result.period
        out["impacts"][i] = result.n_impacts
    return out


VARIABLES = (Variable("response", "1", "response class: " + ", ".join(f"{i} {c}" for i, c in enumerate(CLASSES))),
             Variable("period", "1", "period of the response in forcing periods (-1: none found)"),
             Variable("impacts", "1", "impacts in the sampled periods"))


def first_impact(omega: np.ndarray, response: np.ndarray) -> float:
    """The first spin speed [rad/s] of a row whose response has contact (NaN if none)."""
    hit = np.flatnonzero(response > 0)
    return float(omega[hit[0]]) if hit.size else math.nan


def _onset_agrees(first: float, grazing: float, omega: np.ndarray, step: float) -> bool:
    """Whether a row's first impacting speed is where the grazing speed puts it: within one grid step of
    it (on either side: a step just below grazing can reach the ring in its transient and settle on an
    impacting orbit that coexists with the no-contact one), at the first speed when the orbit grazes
    below the grid, nowhere when it grazes above it or never."""
    if not math.isfinite(grazing) or grazing > omega[-1]:
        return not math.isfinite(first)
    if grazing < omega[0]:
        return bool(first == omega[0])
    return bool(math.isfinite(first) and abs(first - grazing) <= step)


@register
class RotorMaps:
    id = "map.rotor"
    title = "Rotor response maps over spin speed and unbalance or clearance, with the closed-form grazing speed"
    Config = RotorMapConfig

    def quick_config(self) -> RotorMapConfig:
        return RotorMapConfig(omega_rad_s=(70.0, 92.0, 1.0), unbalances_kg_m=(6e-4, 9.5e-4, 1.4e-3),
                              clearances_m=(4e-4, 5.5e-4),
                              sweep=SweepSettings(transient_periods=100, sampling_periods=24, max_period=6,
                                                  lyapunov_periods=0, points_per_period=16))

    def run(self, config: RotorMapConfig, *, workers: int, execution: Execution | None = None) -> xr.Dataset:
        execution = execution or Execution.local(workers)
        n_u, n_c = len(config.unbalances_kg_m), len(config.clearances_m)
        job = Job("rotor_map_rows", config, members=n_u + n_c, seed=0, run_chunk=map_rows, variables=VARIABLES)
        arrays = execution.run(job).arrays
        omega = config.omegas()
        axes = {"unbalance": np.asarray(config.unbalances_kg_m), "clearance": np.asarray(config.clearances_m)}
        rows = {"unbalance": slice(0, n_u), "clearance": slice(n_u, n_u + n_c)}
        ds = xr.Dataset(coords={"omega": ("omega", omega, {"units": "rad/s", "long_name": "spin speed"})})
        for name, (dim, unit, long_name) in _MAPS.items():
            ds.coords[dim] = (dim, axes[name], {"units": unit, "long_name": long_name})
            for v in VARIABLES:
                ds[f"{v.name}_{name}"] = xr.Variable((dim, "omega"), arrays[v.name][rows[name]],
                                                     {"units": v.unit, "long_name": v.long_name})
            offset = 0 if name == "unbalance" else n_u
            grazing = [grazing_speed(config.row_params(offset + i)) for i in range(axes[name].size)]
            ds[f"grazing_{name}"] = xr.Variable((dim,), [math.nan if g is None else g for g in grazing], {
                "units": "rad/s", "long_name": "closed-form grazing speed of the no-contact orbit (NaN: none)"})
            ds[f"first_impact_{name}"] = xr.Variable((dim,), [
                first_impact(omega, r) for r in ds[f"response_{name}"].values],
                {"units": "rad/s", "long_name": "first spin speed of the upward sweep with contact (NaN: none)"})
        return ds.assign_attrs(provenance(config))

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        omega = ds["omega"].values
        step = float(np.max(np.diff(omega)))
        q: dict[str, Quantity] = {}
        for name, (dim, unit, _) in _MAPS.items():
            grazing, first = ds[f"grazing_{name}"].values, ds[f"first_impact_{name}"].values
            inside = np.isfinite(grazing) & (grazing >= omega[0]) & (grazing <= omega[-1])
            below = int(np.sum(inside & (first < grazing)))
            agree = [_onset_agrees(f, g, omega, step) for f, g in zip(first, grazing)]
            worst = np.nanmax(np.abs(first - grazing)[inside]) if inside.any() else math.nan
            q[f"onset_at_grazing_{name}_rows"] = Quantity(
                None, float(np.mean(agree)), "1", None, basis="claim",
                claim=f"in every {dim} row, the first impacting spin speed of the upward sweep lies within one grid "
                      f"step ({step:g} rad/s) of the closed-form grazing speed of the no-contact orbit",
                ok=bool(all(agree)))
            q[f"onset_grazing_largest_gap_{name}_rad_s"] = Quantity(
                None, float(worst), "rad/s", None, basis="reported",
                explanation="largest distance between a row's first impacting speed and its grazing speed, for "
                            f"rows whose grazing speed lies on the grid; in {below} row(s) the first impact comes "
                            "one step below grazing, where an impacting orbit coexists with the no-contact one")
        return q

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        from matplotlib.colors import BoundaryNorm, ListedColormap

        figure = matplotlib.figure.Figure(figsize=(11, 4.4), layout="constrained")
        colours = ListedColormap(["#f2f2f2", "#3b75af", "#5fa55a", "#e0a030", "#c44e52", "#8172b2", "#222222",
                                  "#ff00ff"])
        norm = BoundaryNorm(np.arange(len(CLASSES) + 1) - 0.5, len(CLASSES))
        for i, (name, (dim, unit, long_name)) in enumerate(_MAPS.items()):
            ax = figure.add_subplot(1, 2, i + 1)
            values = ds[f"response_{name}"]
            scale = 1e3 if unit == "m" else 1e4
            shown = "mm" if unit == "m" else "1e-4 kg m"
            mesh = ax.pcolormesh(ds["omega"], ds[dim] * scale, values, cmap=colours, norm=norm, shading="nearest")
            ax.plot(ds[f"grazing_{name}"], ds[dim] * scale, "k--", lw=1.5, label="closed-form grazing speed")
            ax.set(xlabel="spin speed [rad/s]", ylabel=f"{long_name} [{shown}]",
                   title=f"rotor response over spin speed and {dim}")
            ax.legend(loc="lower left", fontsize=8)
        bar = figure.colorbar(mesh, ax=figure.axes, ticks=np.arange(len(CLASSES)))
        bar.ax.set_yticklabels(CLASSES, fontsize=8)
        return figure
