"""Figs 4.3 and 4.8 / 4.9: open-loop stick-slip of the 1-DOF and 2-DOF models (thesis 4.1.2, 4.3.2).

Both start from rest and are measured on the settled response (default 100-200 s). The Table 3.3
parameters are read with the bit speed in rad/s (the reading in which these figures reproduce, see
``docs/readings.md``); the BHA inertias are not in the thesis and are the spec's inferred
values (1.62 kg m^2 with 16 disks, 1.13 kg m^2 with 12 disks). Thesis numbers: the dominant frequency
of the bit speed, 0.545 Hz (Fig. 4.3) and 0.49 Hz (Fig. 4.8, top and bit); the rest of the figures is
checked against their axes only.
"""

from __future__ import annotations

import math

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config, FieldError, TimeWindow
from rigdyn.core.system import Params
from rigdyn.drillstring import measures
from rigdyn.drillstring.control import SlidingModeParams
from rigdyn.drillstring.models import OneDofParams, fixed_points_2dof
from rigdyn.drillstring.torque import slip_torque
from rigdyn.drillstring.presets import OPEN_LOOP_TORQUE
from rigdyn.identify.calibration import calibrate
from rigdyn.scenarios.base import Quantity, Setup, provenance, setup_of
from rigdyn.scenarios.drill_common import (SAVE_STEP_S, OneDofPlant, PlantConfig, simulate_loop, simulate_one_dof,
                                           window_quantities)
from rigdyn.scenarios.registry import register

FREQUENCY_TOLERANCE_HZ = 0.005
FREQUENCY_REASON = ("half the 0.01 Hz resolution of the FFT of the 100 s records the figures show; the printed "
                    "0.49 Hz has the same last digit")
RAD_S_READING = ("Table 3.3 is read with the bit speed in rad/s, the reading in which the chapter-4 figures "
                 "reproduce (with rpm they do not)")

Positive = pydantic.PositiveFloat


class OpenLoopRunConfig(Config):
    """What both open-loop runs share: the run, its measuring window and the J sweep (SI)."""

    duration_s: Positive = 200.0  # simulated time from rest
    window_start_s: float = pydantic.Field(100.0, ge=0.0)  # start of the measuring window, which runs to duration_s
    save_step_s: Positive = SAVE_STEP_S  # sampling step of the stored histories
    calibration_inertias_kgm2: tuple[Positive, ...] = pydantic.Field(min_length=2)  # BHA inertias J of the sweep
    rtol: Positive = 1e-10  # relative tolerance of the integrator (absolute: rtol / 100) [1]

    @pydantic.field_validator("calibration_inertias_kgm2")
    @classmethod
    def _increasing(cls, inertias: tuple[float, ...]) -> tuple[float, ...]:
        if any(b <= a for a, b in zip(inertias, inertias[1:])):
            raise FieldError((), inertias, "increasing inertias > 0 [kg m^2], at least two")
        return inertias

    @pydantic.model_validator(mode="after")
    def _window_inside(self):
        start, duration = self.window_start_s, self.duration_s
        self.require(start < duration, {"window_start_s": f"a time < duration_s = {duration} [s]",
                                        "duration_s": f"a duration > window_start_s = {start} [s]"})
        self.require_order("save_step_s", "duration_s", unit="s")
        return self


class OneDofConfig(OneDofPlant, OpenLoopRunConfig):
    """Fig. 4.3 setup (SI): the plant (:class:`~rigdyn.scenarios.drill_common.OneDofPlant`), the prescribed
    top speed and its perturbation, and the J sweep."""

    top_speed_rad_s: Positive = 3.419  # mean prescribed top speed w_t, section 4.1.2
    top_amplitude_rad_s: float = pydantic.Field(0.064, ge=0.0)  # amplitude A_p of the top-speed perturbation
    top_frequency_rad_s: Positive = 3.415  # angular frequency w_p of the top-speed perturbation
    top_phase_rad: float = 0.0  # phase theta_p of the top-speed perturbation
    calibration_inertias_kgm2: tuple[Positive, ...] = pydantic.Field((1.5, 1.56, 1.59, 1.62, 1.65, 1.68, 1.74),
                                                                      min_length=2)  # BHA inertias J of the sweep

    def params(self) -> OneDofParams:
        return self.plant_params(top_speed=self.top_speed_rad_s, top_amplitude=self.top_amplitude_rad_s,
                                 top_frequency=self.top_frequency_rad_s, top_phase=self.top_phase_rad)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets the run uses (the J sweep varies bha_inertia about them)."""
        return {"plant": self.params()}


def _with_calibration_sweep(ds: xr.Dataset, inertias, run_at, start: float) -> xr.Dataset:
    """Add the bit-speed frequency over [start, end] of a run at each BHA inertia J [kg m^2]."""
    frequencies = []
    for inertia in inertias:
        run = run_at(inertia)
        frequencies.append(measures.bit_speed_frequency(run["time"].values, run["bit_speed"].values, start))
    ds = ds.assign_coords(calibration_inertia=("calibration_inertia", np.asarray(inertias, dtype=float),
                                               {"units": "kg m^2", "long_name": "BHA inertia J of the sweep"}))
    ds["calibration_frequency"] = ("calibration_inertia", np.asarray(frequencies),
                                   {"units": "Hz", "long_name": "dominant bit-speed frequency at that J"})
    return ds


def _frequency_quantities(ds: xr.Dataset, names: dict[str, str], thesis_hz: float, start: float,
                          inertia: float) -> dict[str, Quantity]:
    """The calibrated frequencies and the BHA inertia J that the printed frequency implies."""
    t = ds["time"].values
    because = (f"J = {inertia:g} kg m^2 is not printed: it was inferred from this frequency (see "
               f"bha_inertia_from_frequency_kgm2), so the match is by construction. {RAD_S_READING}.")
    out = {name: Quantity(thesis_hz, measures.bit_speed_frequency(t, ds[variable].values, start), "Hz",
                          FREQUENCY_TOLERANCE_HZ, basis="calibrated", tolerance_reason=FREQUENCY_REASON,
                          explanation=because)
           for name, variable in names.items()}
    cal = calibrate(ds["calibration_inertia"].values, ds["calibration_frequency"].values, thesis_hz,
                    FREQUENCY_TOLERANCE_HZ)
    out["bha_inertia_from_frequency_kgm2"] = Quantity(
        None, cal.value, "kg m^2", None, basis="calibrated",
        explanation=(f"the BHA inertia at which the model's bit-speed frequency is the printed {thesis_hz} Hz, "
                     f"from a sweep over J; {cal.describe('J', 'kg m^2', 'Hz')} (+- {FREQUENCY_TOLERANCE_HZ} Hz); "
                     f"the runs use J = {inertia:g} kg m^2"))
    return out


def _stick_slip_quantities(ds: xr.Dataset, start: float, top_speed: float, axes: dict) -> dict[str, Quantity]:
    q = window_quantities(ds, start)
    t, wb = ds["time"].values, ds["bit_speed"].values
    period = 1.0 / q["frequency"] if q["frequency"] > 0 else math.nan
    spread = measures.cycle_amplitude_spread(t, wb, start, t[-1], period) if np.isfinite(period) else math.nan
    stick = measures.stick_stats(t, ds["stuck"].values > 0.5, start)
    cycles = (t[-1] - start) * q["frequency"]
    lo, hi = axes["bit_speed"]
    return {
        "bit_speed_max_rad_s": Quantity(None, q["bit_speed_max"], "rad/s", None,
                                        ok=bool(top_speed < q["bit_speed_max"] <= hi),
                                        claim="the bit overshoots the top speed, within the figure's axis "
                                              f"({lo}-{hi} rad/s)"),
        "stick_fraction": Quantity(None, q["stick_fraction"], "1", None,
                                   ok=bool(q["stick_fraction"] > 0 and abs(stick.count - cycles) <= 1.5),
                                   claim="stick-slip: the bit sticks once per cycle"),
        "stick_duration_s": Quantity(None, q["stick_duration"], "s", None, basis="reported",
                                     explanation="mean duration of a stick phase (resolution: the sampling step); "
                                                 "the thesis prints none"),
        "amplitude_spread": Quantity(None, spread, "1", None, ok=bool(spread < 0.01),
                                     claim="stick-slip of almost constant amplitude: per-cycle peaks within 1 %"),
        "top_speed_min_rad_s": Quantity(None, q["top_speed_min"], "rad/s", None,
                                        ok=bool(axes["top_speed"][0] <= q["top_speed_min"]),
                                        claim=f"top speed within the figure's axis {axes['top_speed']} rad/s"),
        "top_speed_max_rad_s": Quantity(None, q["top_speed_max"], "rad/s", None,
                                        ok=bool(q["top_speed_max"] <= axes["top_speed"][1]),
                                        claim=f"top speed within the figure's axis {axes['top_speed']} rad/s"),
        "twist_min_rad": Quantity(None, q["twist_min"], "rad", None, ok=bool(axes["twist"][0] <= q["twist_min"]),
                                  claim=f"twist within the phase portrait's axis {axes['twist']} rad"),
        "twist_max_rad": Quantity(None, q["twist_max"], "rad", None, ok=bool(q["twist_max"] <= axes["twist"][1]),
                                  claim=f"twist within the phase portrait's axis {axes['twist']} rad"),
        "severity_index": Quantity(None, q["severity"], "1", None, ok=bool(q["severity"] > 1),
                                   claim="(max - min) / (2 mean) of the bit speed exceeds 1 in stick-slip"),
    }


def _history_figure(ds: xr.Dataset, start: float, title: str, *, zoom: tuple[float, float] | None = None,
                    setup: Setup | None = None) -> Figure:
    from rigdyn.plots import drillstring as plots

    rows = 3 if zoom else 2
    fig = Figure(figsize=(10, 3.0 * rows))
    axes = fig.subplots(rows, 2)
    t = ds["time"].values
    settled = t >= start
    plots.time_history(axes[0, 0], t, ds["top_speed"].values, ds["bit_speed"].values)
    axes[0, 0].set_title(title, fontsize=9)
    plots.phase_portrait(axes[0, 1], ds["twist"].values[settled], ds["bit_speed"].values[settled])
    plots.spectrum(axes[1, 0], t[settled], ds["top_speed"].values[settled], label=r"$|\dot\theta_t(f)|$ [rad/s]",
                   colour="k")
    plots.spectrum(axes[1, 1], t[settled], ds["bit_speed"].values[settled], label=r"$|\dot\theta_b(f)|$ [rad/s]")
    if zoom:
        plots.time_history(axes[2, 0], t, ds["top_speed"].values, ds["bit_speed"].values, t_range=zoom)
        plots.torque_history(axes[2, 1], t, ds["bit_torque"].values, label=r"$T_b$", ylabel=r"$T_b$ [N m]")
        axes[2, 1].set_xlim(*zoom)
        axes[2, 1].set_title((setup.figure("Fig. 4.9: ") if setup else "") + "torque on bit", fontsize=9)
    fig.tight_layout()
    return fig


@register
class OneDofStickSlip:
    id = "fig4.3"
    title = "Fig. 4.3: stick-slip of the 1-DOF model with a harmonically perturbed top speed"
    Config = OneDofConfig

    def quick_config(self) -> OneDofConfig:
        return OneDofConfig(duration_s=100.0, window_start_s=50.0)

    def run(self, config: OneDofConfig, *, workers: int) -> xr.Dataset:
        def run_at(inertia: float) -> xr.Dataset:
            params = config.model_copy(update={"bha_inertia_kgm2": inertia}).params()
            return simulate_one_dof(params, config.duration_s, save_step=config.save_step_s, rtol=config.rtol)

        ds = _with_calibration_sweep(run_at(config.bha_inertia_kgm2), config.calibration_inertias_kgm2, run_at,
                                     config.window_start_s)
        ds.attrs.update(provenance(config))
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        config = OneDofConfig.model_validate_json(ds.attrs["config"])
        start = config.window_start_s
        t = ds["time"].values
        out = _frequency_quantities(ds, {"bit_speed_peak_frequency_hz": "bit_speed"}, 0.545, start,
                                    config.bha_inertia_kgm2)
        out |= _stick_slip_quantities(ds, start, config.top_speed_rad_s,
                                      {"bit_speed": (0.0, 8.0), "top_speed": (2.9, 3.9), "twist": (-1.0, 2.0)})
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        setup = setup_of(self, ds)
        config = setup.config
        wob_kn = config.torque_law(config.wob_n).wob / 1000.0
        title = setup.title("Fig. 4.3(b)", f"1-DOF model, W_b = {wob_kn:.4g} kN")
        return _history_figure(ds, config.window_start_s, title)


class TwoDofConfig(OpenLoopRunConfig):
    """Fig. 4.8 / 4.9 setup (SI; the WOB row in kN names the Table 3.3 row of the friction parameters)."""

    zoom_s: TimeWindow = (100.0, 110.0)  # time window of the zoomed panel and of the bit-torque range (Fig. 4.9)
    motor_torque_nm: Positive = OPEN_LOOP_TORQUE  # constant motor torque T_t, section 4.3.2
    plant: PlantConfig = PlantConfig()  # the 2-DOF rig
    calibration_inertias_kgm2: tuple[Positive, ...] = pydantic.Field((1.0, 1.05, 1.1, 1.13, 1.16, 1.2, 1.26),
                                                                      min_length=2)  # BHA inertias J of the sweep

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets the run uses (the J sweep varies bha_inertia about them); the controller never
        switches on, so only its open-loop torque acts."""
        return {"plant": self.plant.params(), "controller": SlidingModeParams(open_loop_torque=self.motor_torque_nm)}

    @pydantic.model_validator(mode="after")
    def _zoom_inside(self):
        duration = self.duration_s
        self.require(self.zoom_s[1] <= duration, {
            "zoom_s": f"a window [start, end] [s] ending by duration_s = {duration} [s]",
            "duration_s": f"a duration >= the end of zoom_s, {self.zoom_s[1]} [s]"})
        return self


@register
class TwoDofStickSlip:
    id = "fig4.8"
    title = "Figs 4.8/4.9: stick-slip of the 2-DOF model under a constant motor torque"
    Config = TwoDofConfig

    def quick_config(self) -> TwoDofConfig:
        return TwoDofConfig(duration_s=100.0, window_start_s=50.0, zoom_s=(50.0, 60.0))

    def run(self, config: TwoDofConfig, *, workers: int) -> xr.Dataset:
        plant = config.plant.params()
        never_on = SlidingModeParams(open_loop_torque=config.motor_torque_nm)  # no window: the motor gives T_t

        def run_at(inertia: float) -> xr.Dataset:
            plant_at = config.plant.model_copy(update={"bha_inertia_kgm2": inertia}).params()
            return simulate_loop(plant_at, never_on, config.duration_s, save_step=config.save_step_s, rtol=config.rtol)

        ds = _with_calibration_sweep(run_at(config.plant.bha_inertia_kgm2), config.calibration_inertias_kgm2, run_at,
                                     config.window_start_s)
        points = fixed_points_2dof(plant, config.motor_torque_nm)
        slip = [p for p in points if p.kind == "slip"]
        ds["fixed_point_state"] = (("fixed_point", "state"), [p.state for p in points],
                                   {"units": "rad/s, rad, rad/s", "long_name": "(w_t, twist, w_b) at the fixed point"})
        ds["fixed_point_eigenvalue_real"] = (("fixed_point", "eigen"), _pad([p.eigenvalues.real for p in points]),
                                             {"units": "1/s", "long_name": "real parts of the eigenvalues"})
        ds["fixed_point_eigenvalue_imag"] = (("fixed_point", "eigen"), _pad([p.eigenvalues.imag for p in points]),
                                             {"units": "rad/s", "long_name": "imaginary parts of the eigenvalues"})
        ds["fixed_point_exists"] = ("fixed_point", [int(p.exists) for p in points],
                                    {"units": "1", "long_name": "1: the point exists (stick: T_t/k below break-away)"})
        ds = ds.assign_coords(
            fixed_point=("fixed_point", [p.kind for p in points],
                         {"units": "1", "long_name": "fixed point (Eq. 4.21)"}),
            state=("state", ["top_speed", "twist", "bit_speed"], {"units": "1", "long_name": "state"}),
            eigen=("eigen", np.arange(3), {"units": "1", "long_name": "eigenvalue index"}))
        ds.attrs.update(provenance(config))
        ds.attrs["steady_drilling_points"] = len(slip)
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        config = TwoDofConfig.model_validate_json(ds.attrs["config"])
        start = config.window_start_s
        t = ds["time"].values
        out = _frequency_quantities(ds, {"bit_speed_peak_frequency_hz": "bit_speed",
                                         "top_speed_peak_frequency_hz": "top_speed"}, 0.49, start,
                                    config.plant.bha_inertia_kgm2)
        out |= _stick_slip_quantities(ds, start, float(np.mean(ds["top_speed"].values[t >= start])),
                                      {"bit_speed": (0.0, 7.0), "top_speed": (-1.0, 7.0), "twist": (-1.0, 2.0)})
        zoom = (t >= config.zoom_s[0]) & (t <= config.zoom_s[1])
        tob = ds["bit_torque"].values[zoom]
        out["bit_torque_min_nm"] = Quantity(None, float(tob.min()), "N m", None, ok=bool(tob.min() >= 2.0),
                                            claim="torque on bit within the Fig. 4.9 axis 2-8 N m")
        out["bit_torque_max_nm"] = Quantity(None, float(tob.max()), "N m", None, ok=bool(tob.max() <= 8.0),
                                            claim="torque on bit within the Fig. 4.9 axis 2-8 N m")
        kinds = list(ds["fixed_point"].values)
        if "slip" in kinds:
            i = kinds.index("slip")
            growth = float(np.nanmax(ds["fixed_point_eigenvalue_real"].values[i]))
            w_sl = float(ds["fixed_point_state"].values[i, 0])
            plant = config.plant.params()
            residual = config.motor_torque_nm - plant.motor_damping * w_sl - float(slip_torque(w_sl, plant.law))
            out["steady_drilling_speed_rad_s"] = Quantity(
                None, w_sl, "rad/s", None, basis="claim", ok=bool(abs(residual) <= 1e-9 * config.motor_torque_nm),
                claim="w_sl solves T_t = c_t w + T_dr(w) (Eq. 4.21 with c_t) to 1e-9 of T_t")
            out["steady_drilling_growth_rate_per_s"] = Quantity(
                None, growth, "1/s", None, ok=bool(growth > 0),
                claim="the steady-drilling point is unstable (velocity weakening), so stick-slip develops")
        stick = kinds.index("stick")
        out["stick_point_exists"] = Quantity(None, float(ds["fixed_point_exists"].values[stick]), "1", None,
                                             ok=bool(ds["fixed_point_exists"].values[stick] == 0),
                                             claim="T_t exceeds the break-away torque, so no stuck equilibrium exists")
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        setup = setup_of(self, ds)
        config = setup.config
        title = setup.title("Fig. 4.8(b)", f"2-DOF model, T_t = {config.motor_torque_nm:.4g} N m")
        return _history_figure(ds, config.window_start_s, title, zoom=tuple(config.zoom_s), setup=setup)


def _pad(rows) -> np.ndarray:
    out = np.full((len(rows), 3), np.nan)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out

