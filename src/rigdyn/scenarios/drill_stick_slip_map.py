"""Where stick-slip lives: the 2-DOF drill-string over (motor torque, weight on bit), from two starts.

At every grid point the model of Fig. 4.8 runs under a constant motor torque twice: from rest (the bit
stuck, the string untwisted) and from its steady-drilling point with the bit a little fast. Each run
gives the stick fraction, the severity (max - min) / (2 mean) and the dominant frequency of the bit
speed over a window, and the growth of its deviation from steady drilling. Drawn over the maps: the
linear stability boundary of the steady-drilling point (Eq. 4.21 with the slope of T_dr, from
:func:`rigdyn.drillstring.models.fixed_points_2dof`), located in motor torque at every weight on bit.
A third panel gives the stick-slip frequency against the BHA inertia J, the curve from which the
calibrated J is read. The grid points are the members of execute jobs (resumable, Dask-ready).
"""

from __future__ import annotations

import math

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr
from scipy.optimize import brentq

from rigdyn.config import Config, TimeWindow
from rigdyn.core.system import Params, Variable
from rigdyn.drillstring import measures
from rigdyn.drillstring.control import SlidingModeParams, drill_loop, loop_initial_state
from rigdyn.drillstring.models import STICK, TwoDofParams, fixed_points_2dof
from rigdyn.drillstring.presets import OPEN_LOOP_TORQUE
from rigdyn.execute import Axis, Execution, map_dataset, parameter_map_job
from rigdyn.integrate.solve import solve
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.drill_common import PlantConfig
from rigdyn.scenarios.registry import register

__all__ = ["StickSlipMap", "StickSlipMapConfig", "steady_growth", "stability_torque"]

Positive = pydantic.PositiveFloat
STARTS = ("rest", "steady drilling")  # replica 0 and 1 of every grid point
SUSTAINED_RATE = 1e-3  # [1/s]: an oscillation whose RMS changes more slowly is taken as a limit cycle
VARIABLES = (
    Variable("stick_fraction", "1", "fraction of the window with the bit stuck"),
    Variable("severity", "1", "stick-slip severity (max - min) / (2 mean) of the bit speed"),
    Variable("frequency", "Hz", "dominant frequency of the bit speed over the window (NaN: none)"),
    Variable("growth_rate", "1/s", "growth rate of the bit speed's deviation from steady drilling (window halves)"),
    Variable("deviation_rms", "rad/s", "RMS deviation of the bit speed from steady drilling, window's second half"),
    Variable("status", "1", "integrator status (0: reached its end; NaN: no steady-drilling point to start from)"),
)


class StickSlipMapConfig(Config):
    """The grid (motor torques [N m] x weights on bit [N]), the runs, and the J curve of the rig in ``plant``."""

    plant: PlantConfig = PlantConfig()
    motor_torques_nm: tuple[Positive, ...] = pydantic.Field(
        tuple(np.round(np.geomspace(20.0, 240.0, 12), 4).tolist()), min_length=1)  # constant motor torques T_t
    wobs_n: tuple[Positive, ...] = pydantic.Field(
        tuple(np.round(np.linspace(800.0, 3500.0, 10), 4).tolist()), min_length=1)  # weights on bit W_b
    bha_inertias_kgm2: tuple[Positive, ...] = pydantic.Field(
        (0.8, 0.9, 1.0, 1.1, 1.13, 1.2, 1.3, 1.4, 1.6), min_length=2)  # J of the frequency curve (from rest)
    perturbation_rad_s: Positive = 0.05  # bit speed above steady drilling at the second start
    duration_s: Positive = 200.0  # length of each run
    window_s: TimeWindow = (100.0, 200.0)  # measures over it; growth between its halves
    save_step_s: Positive = 0.01  # sampling of each run
    rtol: Positive = 1e-8  # relative tolerance of the event-accurate integrator

    @pydantic.model_validator(mode="after")
    def _window_in_run(self):
        self.require(self.window_s[1] <= self.duration_s, {
            "window_s": f"a window ending by duration_s = {self.duration_s} [s]",
            "duration_s": f"a duration >= the window's end {self.window_s[1]} [s]"})
        return self

    def rig(self, wob: float | None = None, inertia: float | None = None) -> TwoDofParams:
        """The plant at weight on bit ``wob`` [N] and BHA inertia ``inertia`` [kg m^2] (default: ``plant``'s)."""
        changes = {} if wob is None else {"wob_n": float(wob)}
        changes |= {} if inertia is None else {"bha_inertia_kgm2": float(inertia)}
        return self.plant.model_copy(update=changes).params()

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the run: the rig (the grid sets W_b and T_t, the J curve J; no controller
        acts, the motor gives the grid's torque)."""
        return {"plant": self.plant.params()}


def steady_growth(plant: TwoDofParams, torque: float) -> tuple[np.ndarray | None, float]:
    """The steady-drilling state at motor torque ``torque`` [N m] (None if there is none) and the largest
    real part of its eigenvalues [1/s]."""
    slip = [p for p in fixed_points_2dof(plant, torque) if p.kind == "slip"]
    if not slip:
        return None, math.nan
    point = slip[0]
    return point.state, float(np.max(point.eigenvalues.real))


def stability_torque(plant: TwoDofParams, torques: np.ndarray) -> float:
    """The motor torque [N m] on the grid's span at which the steady-drilling point changes stability
    (NaN if it does not)."""
    growth = np.array([steady_growth(plant, float(t))[1] for t in torques])
    change = np.flatnonzero(np.isfinite(growth[:-1]) & np.isfinite(growth[1:]) & (np.sign(growth[:-1]) != np.sign(
        growth[1:])))
    if not change.size:
        return math.nan
    j = int(change[0])
    return float(brentq(lambda t: steady_growth(plant, t)[1], float(torques[j]), float(torques[j + 1]), xtol=1e-10))


def _one_run(config: StickSlipMapConfig, plant: TwoDofParams, torque: float, from_steady: bool) -> dict[str, float]:
    nan = dict.fromkeys((v.name for v in VARIABLES), math.nan)
    state, _ = steady_growth(plant, torque)
    never_on = SlidingModeParams(open_loop_torque=float(torque))  # no window: the motor gives T_t
    loop = drill_loop(plant, never_on)
    if from_steady:
        if state is None:
            return nan
        x0, mode0 = loop_initial_state(loop, state + np.array([0.0, 0.0, config.perturbation_rad_s])), "slip"
    else:
        x0, mode0 = loop_initial_state(loop), None
    t = np.round(np.arange(0.0, config.duration_s + 0.5 * config.save_step_s, config.save_step_s), 12)
    sol = solve(loop, x0, (0.0, float(t[-1])), save_at=t, rtol=config.rtol, atol=config.rtol * 1e-2, mode0=mode0)
    start, end = config.window_s
    out = nan | {"status": float(sol.status)}
    if sol.t[-1] < end - 1e-9:
        return out
    ts, wb = sol.t, sol.x[:, 2]
    out["stick_fraction"] = measures.stick_stats(ts, sol.mode == STICK, start, end).fraction
    out["severity"] = measures.severity_index(ts, wb, start, end)
    try:
        out["frequency"] = measures.bit_speed_frequency(ts, wb, start, end)
    except ValueError:  # steady drilling: nothing oscillates
        out["frequency"] = math.nan
    if state is not None:
        out["growth_rate"], out["deviation_rms"] = measures.deviation_growth(ts, wb - state[2], start, end)
    return out


def run_members(config: StickSlipMapConfig, values: dict[str, np.ndarray], members: np.ndarray,
                seed: int) -> dict[str, np.ndarray]:
    """Members of either job: a grid point (``motor_torque``, ``wob``; replica 0 starts from rest,
    replica 1 from steady drilling), or a point of the J curve (``motor_torque``, ``bha_inertia``;
    the rig of ``plant`` at that J, from rest)."""
    grid = "wob" in values
    out = {v.name: np.empty(len(members)) for v in VARIABLES}
    for i, member in enumerate(members):
        plant = config.rig(wob=values["wob"][i]) if grid else config.rig(inertia=values["bha_inertia"][i])
        ran = _one_run(config, plant, float(values["motor_torque"][i]), from_steady=grid and bool(member % 2))
        for name in out:
            out[name][i] = ran[name]
    return out


@register
class StickSlipMap:
    id = "map.drill_stick_slip"
    title = ("Stick-slip map of the 2-DOF drill-string over motor torque and weight on bit, from rest and from "
             "steady drilling")
    Config = StickSlipMapConfig

    def quick_config(self) -> StickSlipMapConfig:
        return StickSlipMapConfig(motor_torques_nm=(30.0, 80.0, 200.0), wobs_n=(1000.0, 2500.0),
                                  bha_inertias_kgm2=(1.0, 1.3), duration_s=100.0, window_s=(50.0, 100.0))

    def run(self, config: StickSlipMapConfig, *, workers: int, execution: Execution | None = None) -> xr.Dataset:
        execution = execution or Execution.local(workers)
        torque = Axis(name="motor_torque", values=config.motor_torques_nm, unit="N m", long_name="motor torque T_t")
        wob = Axis(name="wob", values=config.wobs_n, unit="N", long_name="weight on bit W_b")
        grid = parameter_map_job("stick_slip_map", config, torque, wob, members_per_point=2, seed=0,
                                 run_members=run_members, variables=VARIABLES)
        ds = map_dataset(execution.run(grid)).rename(replica="start")
        ds = ds.assign_coords(start=("start", list(STARTS), {"units": "1", "long_name": "initial state"}))
        growth = np.array([[steady_growth(config.rig(wob=w), t)[1] for t in config.motor_torques_nm]
                           for w in config.wobs_n])
        ds["steady_growth"] = xr.Variable(("wob", "motor_torque"), growth, {
            "units": "1/s", "long_name": "largest real part of the steady-drilling point's eigenvalues"})
        fine = np.geomspace(min(config.motor_torques_nm), max(config.motor_torques_nm), 200)
        ds["stability_torque"] = xr.Variable(("wob",), [stability_torque(config.rig(wob=w), fine)
                                                        for w in config.wobs_n], {
            "units": "N m", "long_name": "motor torque at which steady drilling changes stability (NaN: none)"})
        inertia = Axis(name="bha_inertia", values=config.bha_inertias_kgm2, unit="kg m^2", long_name="BHA inertia J")
        first = Axis(name="motor_torque", values=(OPEN_LOOP_TORQUE,), unit="N m",
                     long_name="motor torque T_t")
        curve = map_dataset(execution.run(parameter_map_job(
            "stick_slip_frequency_vs_inertia", config, inertia, first, members_per_point=1, seed=0,
            run_members=run_members, variables=VARIABLES))).isel(replica=0, motor_torque=0, drop=True)
        ds["inertia_frequency"] = curve["frequency"].assign_attrs(
            long_name="stick-slip frequency from rest at the rig's W_b and the Fig. 4.8 torque")
        return ds.assign_attrs(provenance(config))

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        config = StickSlipMapConfig.model_validate_json(ds.attrs["config"])
        offset = config.perturbation_rad_s
        steady = ds.sel(start="steady drilling")
        unstable = ds["steady_growth"].values > 0
        grows = (steady["growth_rate"].values > 0) | (steady["deviation_rms"].values > offset)
        finite = np.isfinite(ds["severity"].values).all(axis=ds["severity"].get_axis_num("start"))
        # Coexistence: steady drilling is stable and a run near it returns, while the run from rest keeps
        # sticking with an amplitude that does not decay (a decaying start-up transient, however large, and
        # a run from an unstable point that has not grown yet are not a second attractor).
        rest = ds.sel(start="rest")
        sustained = (rest["stick_fraction"].values > 0) & (np.abs(rest["growth_rate"].values) < SUSTAINED_RATE)
        differ = finite & ~unstable & ~grows & sustained
        both = int(np.sum(differ))
        j = ds["bha_inertia"].values
        f = ds["inertia_frequency"].values
        ok_curve = np.isfinite(f)
        decreasing = bool(ok_curve.sum() >= 2 and np.all(np.diff(f[ok_curve]) < 0))
        return {
            "unstable_steady_drilling_leaves_it": Quantity(
                None, float(np.mean(grows[unstable])) if unstable.any() else math.nan, "1", None, basis="claim",
                claim="where the steady-drilling point is linearly unstable, every run from it moves away "
                      "(its deviation grows, or has grown into stick-slip or a limit cycle)",
                ok=bool(unstable.any() and np.all(grows[unstable]))),
            "stable_steady_drilling_returns": Quantity(
                None, float(np.mean(~grows[~unstable & finite])) if (~unstable & finite).any() else math.nan, "1",
                None, basis="claim",
                claim="where the steady-drilling point is linearly stable, a run started close to it returns to it",
                ok=bool(np.all(~grows[~unstable & finite]))),
            "starts_that_differ": Quantity(
                None, float(both), "1", None, basis="reported",
                explanation=(f"{both} grid point(s) where steady drilling is stable and a run near it returns "
                             "to it, while the run from rest keeps sticking with an amplitude that changes by less "
                             f"than {SUSTAINED_RATE:g} 1/s: stick-slip and steady drilling coexist there" if both else
                             "the two starts never end differently where steady drilling is stable: no "
                             "coexistence of stick-slip and steady drilling was found on this grid")),
            "frequency_falls_with_inertia": Quantity(
                None, float(np.nanmin(f) / np.nanmax(f)) if ok_curve.any() else math.nan, "1", None, basis="claim",
                claim=f"the stick-slip frequency from rest falls as the BHA inertia J grows over "
                      f"{j.min():g}-{j.max():g} kg m^2 (reproduced: lowest / highest frequency)",
                ok=decreasing),
        }

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        from matplotlib.ticker import NullFormatter, ScalarFormatter

        figure = matplotlib.figure.Figure(figsize=(14, 4.4), layout="constrained")
        torque, wob = ds["motor_torque"].values, ds["wob"].values
        for i, start in enumerate(STARTS):
            ax = figure.add_subplot(1, 3, i + 1)
            mesh = ax.pcolormesh(torque, wob, ds["stick_fraction"].sel(start=start).values, cmap="magma_r",
                                 vmin=0.0, vmax=max(float(np.nanmax(ds["stick_fraction"].values)), 1e-6),
                                 shading="nearest")
            run = ds.sel(start=start)
            settles = (run["growth_rate"].values < 0) & (run["stick_fraction"].values == 0)
            t, w = np.meshgrid(torque, wob)
            ax.plot(t[settles], w[settles], "o", mfc="none", mec="tab:green", ms=5,
                    label="settling to steady drilling")
            ax.plot(ds["stability_torque"].values, wob, "k--", lw=1.5, label="linear stability boundary")
            ax.set(xscale="log", xlabel="motor torque T_t [N m]", ylabel="weight on bit W_b [N]",
                   title=f"2-DOF drill-string from {start}")
            ax.set_xticks([t for t in (10, 20, 50, 100, 200, 500, 1000) if torque.min() <= t <= torque.max()])
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
            figure.colorbar(mesh, ax=ax, label="stick fraction [1]")
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncols=2, fontsize=8)
        ax = figure.add_subplot(1, 3, 3)
        ax.plot(ds["bha_inertia"], ds["inertia_frequency"], "o-", label=f"from rest, T_t = {OPEN_LOOP_TORQUE:g} N m")
        ax.legend(fontsize=8)
        ax.set(xlabel="BHA inertia J [kg m^2]", ylabel="stick-slip frequency [Hz]",
               title="stick-slip frequency against J")
        return figure

