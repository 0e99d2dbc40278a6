"""Linear-response check of the rotor model: the no-contact regime against its closed form.

Started on the closed-form steady unbalance response (an ellipse about (eps_x, eps_y)), the full hybrid
model must stay on it while it does not touch the ring; the speed at which the ellipse first reaches the
clearance circle predicts the grazing frequency, which a short sweep with continuation must confirm as
its first impact. Both are independent of the thesis' windows, so they check the model and the engine.
"""

from __future__ import annotations

import math

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr

from rigdyn.config import FieldError
from rigdyn.core.system import Params
from rigdyn.integrate.solve import solve
from rigdyn.plots import rotor as rplot
from rigdyn.rotor import jeffcott_rotor, linear_amplitudes, linear_response, linear_steady_state
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.registry import register
from rigdyn.scenarios.rotor_common import FIELDS, RotorScenarioConfig, grazing_speed
from rigdyn.scenarios.rotor_fig5_14 import SweepSettings, _var, grid, rig_note, run_sweeps, sweeps_dataset

RELATIVE_ERROR_CLAIM = 1e-6  # the acceptance level of the issue: closed form within 1e-6 relative
THESIS_NO_IMPACT_TO = 81.03  # Table 5.3, numerical: no impact for omega <= 81.03 rad/s
THESIS_DIGIT = 0.005


class LinearCheckConfig(RotorScenarioConfig):
    """Speeds [rad/s] below grazing to compare with the closed form, and the sweep around grazing (rig: ``rotor``)."""

    omegas: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (40.0, 60.0, 70.0, 75.51, 80.0, 81.0), min_length=1)  # spin speeds compared with the closed form [rad/s]
    periods: int = pydantic.Field(50, ge=1)  # forcing periods integrated at each check speed
    points_per_period: int = pydantic.Field(64, ge=4)  # saved points per forcing period of the check runs
    rtol: float = pydantic.Field(1e-11, gt=0, lt=1)  # relative tolerance of the check runs [1]
    atol: float = pydantic.Field(1e-15, gt=0)  # absolute tolerance of the check runs, in each state's unit (m, m/s, s)
    grazing_window: tuple[float, float] = (-0.2, 0.05)  # sweep from/to around the predicted grazing [rad/s]
    sweep_step: float = pydantic.Field(0.01, gt=0)  # spin-speed step of the sweep through grazing [rad/s]
    sweep: SweepSettings = SweepSettings(lyapunov_periods=0)
    n_ranges: int = pydantic.Field(1, ge=1)  # ranges the sweep is split into; the engine refuses 0, a negative lead-in
    lead_in: int = pydantic.Field(0, ge=0)  # sweep steps before its first speed at which each later range starts

    @pydantic.field_validator("grazing_window")
    @classmethod
    def _a_window(cls, window: tuple[float, float]) -> tuple[float, float]:
        if not window[0] < window[1]:
            raise FieldError((), window, "a window [from, to] [rad/s] around the grazing speed with from < to")
        return window

    @pydantic.model_validator(mode="after")
    def _sweep_above_zero(self):
        w_g = grazing_speed(self.rig().params())
        if w_g is None:  # the check sweeps through grazing: the rig's orbit must reach the ring
            self._rig_fault("a rig whose no-contact orbit reaches the clearance at some speed (rotor.linear sweeps "
                            "through grazing; here none does up to 4 natural frequencies)")
        # the sweep runs from the grazing speed + from, rounded down to a multiple of sweep_step
        lowest = self.sweep_step - w_g
        if not self.grazing_window[0] >= lowest and not {"grazing_window", "sweep_step"} & self.model_fields_set:
            self._rig_fault(f"a rig whose grazing speed w_g = {w_g:.6g} rad/s is >= sweep_step - grazing_window[0] "
                            f"= {self.sweep_step - self.grazing_window[0]:.6g} [rad/s] (speeds > 0)")
        self.require(self.grazing_window[0] >= lowest, {
            "grazing_window": f"a window whose start is >= sweep_step - w_g = {lowest:.6g} [rad/s] (speeds > 0)",
            "sweep_step": f"a step <= w_g + grazing_window[0] = {w_g + self.grazing_window[0]:.6g} "
                          "[rad/s]"})
        return self

    def _rig_fault(self, allowed: str) -> None:
        """Fail a rule on the rig, naming the rig value the user set (or the experiment, or the clearance)."""
        given = [name for name in FIELDS if name in self.rotor.model_fields_set]
        if given:
            raise FieldError(("rotor", given[0]), getattr(self.rotor, given[0]), allowed)
        if "experiment" in self.model_fields_set:
            raise FieldError("experiment", self.experiment, allowed)
        raise FieldError(("rotor", "clearance_m"), self.rotor.clearance_m, allowed)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets the run uses: the rig at the first checked speed."""
        return {"rotor": self.rotor_params(omega=float(self.omegas[0]))}


def _rig_note(ds: xr.Dataset) -> str | None:
    if "config" not in ds.attrs:
        return None
    return rig_note(LinearCheckConfig.model_validate_json(ds.attrs["config"]))


@register
class RotorLinearCheck:
    id = "rotor.linear"
    title = "Rotor model without contact against the closed-form unbalance response; grazing frequency"
    Config = LinearCheckConfig

    def quick_config(self) -> LinearCheckConfig:
        return LinearCheckConfig(omegas=(60.0, 80.0, 81.0), periods=10, grazing_window=(-0.05, 0.03),
                                 sweep=SweepSettings(transient_periods=150, sampling_periods=48, max_period=12,
                                                     lyapunov_periods=0, points_per_period=16))

    def run(self, config: LinearCheckConfig, *, workers: int) -> xr.Dataset:
        base = config.rotor_params()
        system = jeffcott_rotor(base)
        errors, amplitudes, ratio = [], [], []
        for w in config.omegas:
            p = base.replace(omega=w)
            T = 2 * math.pi / w
            t = np.linspace(0.0, config.periods * T, config.periods * config.points_per_period + 1)
            sol = solve(system.with_params(p), linear_steady_state(p), (0.0, t[-1]), save_at=t,
                        rtol=config.rtol, atol=config.atol)
            exact = linear_response(p, t)
            ax, ay = linear_amplitudes(p)
            scale = np.array([ax, ay, ax * w, ay * w])  # relative to the amplitude of each state
            err = np.max(np.abs(sol.x[:, :4] - exact) / scale) if sol.ok and np.all(sol.mode == 0) else math.inf
            errors.append(err)
            amplitudes.append((ax, ay))
            ratio.append(float(np.max(np.hypot(sol["x_r"], sol["y_r"]))) / p.gamma)
        w_g = grazing_speed(config.rig().params())
        lo, hi = config.grazing_window
        omegas = grid(((math.floor((w_g + lo) / config.sweep_step) * config.sweep_step,
                        w_g + hi, config.sweep_step),))
        sweeps = sweeps_dataset(run_sweeps(config, omegas, "up", workers))
        d = ("check_omega",)
        ds = xr.Dataset({
            "max_relative_error": _var(d, errors, "1", "largest error of x_r, y_r, x_r', y_r' over each amplitude"),
            "amplitude_x": _var(d, np.array(amplitudes)[:, 0], "m", "closed-form amplitude of x_r"),
            "amplitude_y": _var(d, np.array(amplitudes)[:, 1], "m", "closed-form amplitude of y_r"),
            "max_radius_over_gamma": _var(d, ratio, "1", "largest |r| of the simulated orbit over the clearance"),
            "grazing_frequency": _var((), w_g, "rad/s", "closed-form grazing frequency"),
        }, coords={"check_omega": ("check_omega", np.array(config.omegas),
                                   {"units": "rad/s", "long_name": "spin speed of the check"})})
        ds = xr.merge([ds, sweeps], combine_attrs="override")
        ds.attrs = provenance(config)
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        w_g = float(ds["grazing_frequency"])
        omega = ds["omega"].values
        impacts = ds["n_impacts"].sel(sweep="up").values
        first = omega[np.argmax(impacts > 0)] if np.any(impacts > 0) else math.nan
        step = float(np.max(np.diff(omega))) if omega.size > 1 else math.nan
        err = float(np.max(ds["max_relative_error"].values))
        return {
            "linear_max_relative_error": Quantity(
                None, err, "1", None, ok=err <= RELATIVE_ERROR_CLAIM,
                claim="without contact the model follows the closed-form unbalance ellipse within 1e-6 relative"),
            "grazing_frequency_rad_s": Quantity(THESIS_NO_IMPACT_TO, w_g, "rad/s", step + THESIS_DIGIT, basis="predicted",
                                                claim="the end of Table 5.3's no-impact window (numerical column)",
                                                tolerance_reason="the thesis' sweep resolves the window end to its step "
                                                                 "(taken as ours) plus half the printed last digit",
                                                explanation=None if abs(w_g - THESIS_NO_IMPACT_TO) <= step + THESIS_DIGIT
                                                else _rig_note(ds)),
            "first_impact_minus_grazing_rad_s": Quantity(
                None, first - w_g, "rad/s", None, ok=bool(0.0 < first - w_g <= step),
                claim="the closed-form grazing frequency predicts the sweep's first impacting step "
                      "to within one sweep step"),
        }

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        fig = matplotlib.figure.Figure(figsize=(10, 4), layout="constrained")
        a, b = fig.subplots(1, 2)
        a.semilogy(ds["check_omega"], ds["max_relative_error"], "o-")
        a.axhline(RELATIVE_ERROR_CLAIM, color="tab:red", ls="--", lw=0.8)
        a.set_xlabel(r"$\omega$ [rad/s]")
        a.set_ylabel("max relative error vs closed form [1]")
        a.set_title("without contact: the closed-form unbalance response", fontsize=9)
        rplot.bifurcation_diagram(b, ds["omega"].values, ds["x_r_sample"].sel(sweep="up").values,
                                  kind=ds["kind"].sel(sweep="up").values,
                                  title=f"sweep through grazing at {float(ds['grazing_frequency']):.2f} rad/s (dashed)")
        b.axvline(float(ds["grazing_frequency"]), color="tab:red", ls="--", lw=0.8)
        return fig
