"""Figs 4.3 and 4.8 / 4.9: open-loop stick-slip of the 1-DOF and 2-DOF models (thesis 4.1.2, 4.3.2).

Both start from rest and are measured on the settled response (default 100-200 s). The Table 3.3
parameters are read with the bit speed in rad/s (the reading in which these figures reproduce, see
``shared/spec/drillstring.md``); the BHA inertias are not in the thesis and are the spec's inferred
values (1.62 kg m^2 with 16 disks, 1.13 kg m^2 with 12 disks). Thesis numbers: the dominant frequency
of the bit speed, 0.545 Hz (Fig. 4.3) and 0.49 Hz (Fig. 4.8, top and bit); the rest of the figures is
checked against their axes only.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config
from rigdyn.drillstring import measures
from rigdyn.drillstring.control import SlidingModeParams
from rigdyn.drillstring.models import OneDofParams, fixed_points_2dof
from rigdyn.drillstring.presets import INFERRED_J_16_DISKS, OPEN_LOOP_TORQUE, table_3_3_law
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.drill_common import SAVE_STEP_S, PlantConfig, simulate_loop, simulate_one_dof, window_quantities
from rigdyn.scenarios.registry import register

FREQUENCY_TOLERANCE_HZ = 0.005  # the thesis reads its FFT peaks to three decimals (0.545) or two (0.49)

Positive = pydantic.PositiveFloat


class OneDofConfig(Config):
    """Fig. 4.3 setup (SI; the WOB row in kN names a Table 3.3 row)."""

    duration_s: Positive = 200.0
    window_start_s: float = pydantic.Field(100.0, ge=0.0)
    save_step_s: Positive = SAVE_STEP_S
    wob_row_kn: Positive = 2.19
    speed_unit: Literal["rad/s", "rpm"] = "rad/s"
    bha_inertia_kgm2: Positive = INFERRED_J_16_DISKS
    string_damping_nms_per_rad: float = pydantic.Field(0.005, ge=0.0)
    string_stiffness_nm_per_rad: Positive = 19.0
    top_speed_rad_s: Positive = 3.419
    top_amplitude_rad_s: float = pydantic.Field(0.064, ge=0.0)
    top_frequency_rad_s: Positive = 3.415
    top_phase_rad: float = 0.0
    rtol: Positive = 1e-10

    def params(self) -> OneDofParams:
        return OneDofParams(**table_3_3_law(self.wob_row_kn, self.speed_unit).fields(),
                            bha_inertia=self.bha_inertia_kgm2, string_damping=self.string_damping_nms_per_rad,
                            string_stiffness=self.string_stiffness_nm_per_rad, top_speed=self.top_speed_rad_s,
                            top_amplitude=self.top_amplitude_rad_s, top_frequency=self.top_frequency_rad_s,
                            top_phase=self.top_phase_rad)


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
        "stick_duration_s": Quantity(None, q["stick_duration"], "s", None, ok=bool(q["stick_duration"] > 0),
                                     claim="mean duration of a stick phase (resolution: the sampling step)"),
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


def _history_figure(ds: xr.Dataset, start: float, title: str, *, zoom: tuple[float, float] | None = None) -> Figure:
    from rigdyn.plots import drillstring as plots

    rows = 3 if zoom else 2
    fig = Figure(figsize=(10, 3.0 * rows))
    axes = fig.subplots(rows, 2)
    t = ds["time"].values
    settled = t >= start
    plots.time_history(axes[0, 0], t, ds["top_speed"].values, ds["bit_speed"].values)
    axes[0, 0].set_title(title, fontsize=9)
    plots.phase_portrait(axes[0, 1], ds["twist"].values[settled], ds["bit_speed"].values[settled])
    plots.spectrum(axes[1, 0], t[settled], ds["top_speed"].values[settled], label=r"$|\dot\theta_t(f)|$", colour="k")
    plots.spectrum(axes[1, 1], t[settled], ds["bit_speed"].values[settled], label=r"$|\dot\theta_b(f)|$")
    if zoom:
        plots.time_history(axes[2, 0], t, ds["top_speed"].values, ds["bit_speed"].values, t_range=zoom)
        plots.torque_history(axes[2, 1], t, ds["bit_torque"].values, label=r"$T_b$", ylabel=r"$T_b$ [N m]")
        axes[2, 1].set_xlim(*zoom)
        axes[2, 1].set_title("Fig. 4.9: torque on bit", fontsize=9)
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
        ds = simulate_one_dof(config.params(), config.duration_s, save_step=config.save_step_s, rtol=config.rtol)
        ds.attrs.update(provenance(config))
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        config = OneDofConfig.model_validate_json(ds.attrs["config"])
        start = config.window_start_s
        t = ds["time"].values
        out = {"bit_speed_peak_frequency_hz": Quantity(
            0.545, measures.bit_speed_frequency(t, ds["bit_speed"].values, start), "Hz", FREQUENCY_TOLERANCE_HZ)}
        out |= _stick_slip_quantities(ds, start, config.top_speed_rad_s,
                                      {"bit_speed": (0.0, 8.0), "top_speed": (2.9, 3.9), "twist": (-1.0, 2.0)})
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        config = OneDofConfig.model_validate_json(ds.attrs["config"])
        return _history_figure(ds, config.window_start_s, "Fig. 4.3(b): 1-DOF model, W_b = 2.19 kN")


class TwoDofConfig(Config):
    """Fig. 4.8 / 4.9 setup (SI; the WOB row in kN names the Table 3.3 row of the friction parameters)."""

    duration_s: Positive = 200.0
    window_start_s: float = pydantic.Field(100.0, ge=0.0)
    zoom_s: tuple[float, float] = (100.0, 110.0)
    save_step_s: Positive = SAVE_STEP_S
    motor_torque_nm: Positive = OPEN_LOOP_TORQUE
    plant: PlantConfig = PlantConfig()
    rtol: Positive = 1e-10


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
        ds = simulate_loop(plant, never_on, config.duration_s, save_step=config.save_step_s, rtol=config.rtol)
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
        out = {
            "bit_speed_peak_frequency_hz": Quantity(
                0.49, measures.bit_speed_frequency(t, ds["bit_speed"].values, start), "Hz", FREQUENCY_TOLERANCE_HZ),
            "top_speed_peak_frequency_hz": Quantity(
                0.49, measures.bit_speed_frequency(t, ds["top_speed"].values, start), "Hz", FREQUENCY_TOLERANCE_HZ),
        }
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
            out["steady_drilling_speed_rad_s"] = Quantity(
                None, float(ds["fixed_point_state"].values[i, 0]), "rad/s", None, ok=True,
                claim="w_sl solves T_t = c_t w + T_dr(w) (Eq. 4.21 with c_t)")
            out["steady_drilling_growth_rate_per_s"] = Quantity(
                None, growth, "1/s", None, ok=bool(growth > 0),
                claim="the steady-drilling point is unstable (velocity weakening), so stick-slip develops")
        stick = kinds.index("stick")
        out["stick_point_exists"] = Quantity(None, float(ds["fixed_point_exists"].values[stick]), "1", None,
                                             ok=bool(ds["fixed_point_exists"].values[stick] == 0),
                                             claim="T_t exceeds the break-away torque, so no stuck equilibrium exists")
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        config = TwoDofConfig.model_validate_json(ds.attrs["config"])
        return _history_figure(ds, config.window_start_s, "Fig. 4.8(b): 2-DOF model, T_t = 39.57 N m",
                               zoom=tuple(config.zoom_s))


def _pad(rows) -> np.ndarray:
    out = np.full((len(rows), 3), np.nan)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out

