"""Shared by the initiation scenarios (Figs 6.4, 6.7, 6.8 and the initiation table): config, run, claims.

Velocity comparison runs twice: with the speed of the latest passage through 0 or pi (the default
reading of Eqs 6.6-6.7: it treats both senses of rotation alike, as the rig does) and with the spec's
halves (theta in [-pi, 0): the last speed at theta = 0, in [0, pi): at pi), which compares a speed one
revolution old for one sense of rotation.

Initiation of rotation from near rest, controller x forcing frequency x amplitude (spec, Figs 6.4-6.8):
every controller starts every trial from theta0 ~ U(-0.05, 0.05) rad, theta'0 = 0, at a random forcing
phase (the same draws for every controller), and succeeds when the last ``window_s`` seconds are a
period-1 rotation. The table gives each success rate with its 95 % Wilson interval and the mean |u|
(time average of |u|, u = motor torque / m g l) with its t interval. The thesis' statements checked:
bang-bang works at 2 Hz and fails at 1.6 Hz, velocity comparison works at both, TDF initiates, and
the uncontrolled pendulum never rotates from rest.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Literal

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config, FieldError, distinct
from rigdyn.core.system import Params
from rigdyn.pendulum import presets
from rigdyn.pendulum.control import FOURIER_HARMONICS, SAMPLE_PERIOD
from rigdyn.pendulum.model import RIG_LENGTH, PendulumParams, harmonic_forcing
from rigdyn.pendulum.trials import STEP, initiation_study
from rigdyn.plots import pendulum as plots
from rigdyn.scenarios.base import Quantity, provenance

__all__ = ["ControllerName", "InitiationConfig", "controller_options", "initiation_metrics", "plot_examples",
           "run_initiation", "success_name"]

ControllerName = Literal["none", "bang_bang", "bang_bang_orbit", "velocity_comparison",
                         "velocity_comparison_halves", "velocity_comparison_literal", "tdf", "tdf_literal"]


class InitiationConfig(Config):
    """Initiation trials (SI; p and gains nondimensional as in the thesis).

    The pendulum: ``length_m`` [m] and ``gamma`` (c/m = gamma w_n); the controller: ``motor_limit`` (|u| <=
    limit, u = motor torque / m g l), ``hold_s`` (zero-order hold [s], a multiple of the 1 ms step), the
    gains, the switch-off settings and the noise half-widths.
    """

    length_m: pydantic.PositiveFloat = RIG_LENGTH  # pendulum length l [m], thesis section 6.2
    gamma: pydantic.NonNegativeFloat = 0.03  # nondimensional damping (spec, harmonic studies)
    motor_limit: pydantic.PositiveFloat = 0.3  # |u| <= limit (spec)
    hold_s: pydantic.PositiveFloat = SAMPLE_PERIOD  # the controller's zero-order hold [s] (1 ms on the rig)
    bang_bang_gain: pydantic.NonNegativeFloat = 0.3  # k of Eq. 6.5
    velocity_comparison_gain: pydantic.NonNegativeFloat = 0.3  # k of Eq. 6.7
    tdf_gain: pydantic.NonNegativeFloat = 0.1  # k of Eq. 6.10
    orbit_tolerance: pydantic.PositiveFloat = 0.3  # distance for the orbit-matched switch-off [1]
    revolutions: pydantic.PositiveFloat = 1.0  # full revolutions before bang-bang's switch-off [1]
    control_noise: pydantic.NonNegativeFloat = 0.0  # half-width of uniform noise on u [1]
    excitation_noise: pydantic.NonNegativeFloat = 0.0  # half-width of uniform noise on Y_tt / g [1]
    tdf_lag: Literal["current", "fixed"] = "current"  # the current forcing period, or fixed_lag_s
    fixed_lag_s: pydantic.PositiveFloat = 0.5  # delay of the TDF controller when tdf_lag = "fixed"
    controllers: tuple[ControllerName, ...] = pydantic.Field(
        ("none", "bang_bang", "bang_bang_orbit", "velocity_comparison", "velocity_comparison_halves", "tdf",
         "tdf_literal"), min_length=1)  # the controllers compared, each on the same trials
    frequencies_hz: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (1.6, 2.0, 2.5), min_length=1)  # forcing frequencies Omega / (2 pi)
    p_values: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (0.2, 0.3, 0.5), min_length=1)  # forcing amplitudes p = A Omega^2 / g [1]
    trials: int = pydantic.Field(40, ge=2, le=100_000)  # trials per controller, frequency and p
    duration_s: pydantic.PositiveFloat = 30.0  # length of each trial
    window_s: pydantic.PositiveFloat = 5.0  # the end of the trial judged for a period-1 rotation
    save_interval_s: pydantic.PositiveFloat = 0.05  # sampling of the stored histories, a multiple of the 1 ms step
    seed: int = pydantic.Field(20240601, ge=0)  # seed of the initial conditions and forcing phases of the trials

    def notices(self) -> list[str]:
        """Settings that change nothing in this config (see :meth:`rigdyn.config.Config.notices`)."""
        out = []
        acting = set(self.controllers) - {"none"}
        if acting & {"bang_bang", "bang_bang_orbit"} and self.bang_bang_gain > self.motor_limit:
            out.append(f"bang_bang_gain: {self.bang_bang_gain} exceeds motor_limit = {self.motor_limit}: the bang-bang "
                       "command k sgn(theta') is clipped to the limit, so a gain above it changes nothing")
        # a value other than the default is what a user chose (a file from `rigdyn show` names every field)
        chosen = {name for name, info in type(self).model_fields.items() if getattr(self, name) != info.default}
        if not acting:
            for name in ("control_noise", "bang_bang_gain", "velocity_comparison_gain", "tdf_gain"):
                if name in chosen:
                    out.append(f"{name}: set, but no controller acts (controllers = ['none']): it has no effect")
        if "fixed_lag_s" in chosen and (self.tdf_lag != "fixed" or not acting & {"tdf", "tdf_literal"}):
            out.append(f"fixed_lag_s: {self.fixed_lag_s} has no effect unless tdf_lag = 'fixed' and a tdf controller "
                       "acts")
        return out

    @pydantic.field_validator("controllers", "frequencies_hz", "p_values")
    @classmethod
    def _distinct(cls, values: tuple, info: pydantic.ValidationInfo) -> tuple:
        what = {"controllers": "a controller", "frequencies_hz": "a frequency > 0 [Hz]", "p_values": "a p > 0"}
        return distinct(values, what[info.field_name])  # each item is one coordinate of the Dataset

    @pydantic.field_validator("save_interval_s", "hold_s")
    @classmethod
    def _whole_steps(cls, value: float) -> float:
        return whole_steps(value)

    @pydantic.model_validator(mode="after")
    def _window_inside(self):
        self.require_order("window_s", "duration_s", strict=True, unit="s")
        return self

    def pendulum(self) -> PendulumParams:
        """The pendulum of the trials (SI)."""
        return presets.rig(self.gamma, self.length_m)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the trials: the pendulum, the forcing of the first case (f, p) at phase 0 (each
        trial draws its phase) and each controller; the period-1 orbit that velocity comparison and the
        orbit-matched switch-off read is computed at run time from the forcing and is left at zero here."""
        pendulum = self.pendulum()
        forcing = harmonic_forcing(self.p_values[0], frequency=self.frequencies_hz[0], pendulum=pendulum)
        out: dict[str, Params] = {"pendulum": pendulum, "forcing": forcing}
        options = controller_options(self)
        for name in self.controllers:
            orbit = _NO_ORBIT if name in presets.NEEDS_ORBIT else None
            out[f"controller_{name}"] = presets.controller(name, orbit=orbit, natural_frequency=pendulum.natural_frequency,
                                                           **options[name])
        return out


class _NoOrbit:
    """A stand-in for the period-1 orbit where only the controller's settings are wanted (no orbit is solved)."""

    velocity_at_bottom = velocity_at_top = 0.0
    fourier = (0.0,) * (2 * FOURIER_HARMONICS + 1)
    pendulum = None


_NO_ORBIT = _NoOrbit()


def whole_steps(save_interval: float) -> float:
    """``save_interval`` [s] if it is a whole number of integration steps (as run_trials requires)."""
    steps = save_interval / STEP
    save_every = round(steps) if math.isfinite(steps) else 0
    if save_every < 1 or abs(save_every * STEP - save_interval) > 1e-9:
        raise FieldError((), save_interval, f"a multiple of the {STEP} s step [s]")
    return save_interval


def controller_options(config: InitiationConfig) -> dict:
    """Per-controller keyword arguments of :func:`rigdyn.pendulum.presets.controller`."""
    common = {"limit": config.motor_limit, "control_noise": config.control_noise,
              "excitation_noise": config.excitation_noise}
    return {
        "none": common,
        "bang_bang": common | {"gain": config.bang_bang_gain, "revolutions": config.revolutions},
        "bang_bang_orbit": common | {"gain": config.bang_bang_gain, "orbit_tolerance": config.orbit_tolerance},
        "velocity_comparison": common | {"gain": config.velocity_comparison_gain},
        "velocity_comparison_halves": common | {"gain": config.velocity_comparison_gain},
        "velocity_comparison_literal": common | {"gain": config.velocity_comparison_gain},
        "tdf": common | {"gain": config.tdf_gain, "lag": config.tdf_lag, "fixed_lag": config.fixed_lag_s},
        "tdf_literal": common | {"gain": config.tdf_gain, "lag": config.tdf_lag, "fixed_lag": config.fixed_lag_s},
    }


def run_initiation(config: InitiationConfig, *, workers: int, examples: bool) -> xr.Dataset:
    """The initiation study of ``config`` as a Dataset with provenance."""
    ds = initiation_study(config.pendulum(), config.controllers, config.frequencies_hz, config.p_values,
                          trials=config.trials, duration=config.duration_s, window=config.window_s,
                          seed=config.seed, save_interval=config.save_interval_s, examples=examples,
                          options=controller_options(config), workers=workers, hold=config.hold_s)
    return ds.assign_attrs(provenance(config, seed=config.seed))


def success_name(controller: str, frequency: float, p: float) -> str:
    """summary.json name of a success rate: ``success_tdf_f2.0_p0.2``."""
    return f"success_{controller}_f{frequency:.1f}_p{p:g}"


def _claim(controller: str, frequency: float, p: float) -> tuple[str, Callable[[float], bool] | None]:
    """The thesis / acceptance statement for one cell, and how the rate decides it (None: not judged)."""
    if controller == "none":
        return "the uncontrolled pendulum never starts rotating from rest", lambda r: r == 0
    if controller in ("tdf", "velocity_comparison", "velocity_comparison_halves"):
        which = {"tdf": "TDF initiates rotation (Fig 6.8)",
                 "velocity_comparison": "velocity comparison initiates rotation at 2 and 1.6 Hz (Fig 6.7)",
                 "velocity_comparison_halves": "velocity comparison with the spec's halves rule (speed one "
                                               "revolution old for one sense of rotation) initiates rotation"}[controller]
        bar = "acceptance: >= 90 % of trials" if p in (0.2, 0.3) else "judged by the same 90 % bar (no thesis number)"
        return f"{which}; {bar}", lambda r: r >= 0.9
    if controller == "bang_bang" and np.isclose(frequency, 2.0):
        return "bang-bang works at 2 Hz (Fig 6.4): success in most trials (>= 50 %)", lambda r: r >= 0.5
    if controller == "bang_bang" and np.isclose(frequency, 1.6):
        return "bang-bang fails at 1.6 Hz (Fig 6.4): success in fewer than half the trials", lambda r: r < 0.5
    return "no thesis statement for this cell: reported, not judged", None


def _miss(ds: xr.Dataset, rate: float) -> str:
    """Why a success rate misses its bar: the trials behind it, and a reduced run said as such."""
    config = json.loads(ds.attrs["config"])
    trials, seconds = ds.sizes["trial"], float(config["duration_s"])
    reduced = trials < InitiationConfig.model_fields["trials"].default or seconds < 30.0
    scope = f"{round(rate * trials)} of {trials} trials of {seconds:g} s"
    if reduced:
        return f"a reduced run ({scope}; the default is 40 trials of 30 s): too few to decide the bar"
    return (f"a model result ({scope}): below the bar; the thesis shows single runs, not rates, so how often "
            "its controllers start the rotation is not known")


def initiation_metrics(ds: xr.Dataset) -> dict[str, Quantity]:
    """Success rates of every cell and the bang-bang frequency comparison."""
    out: dict[str, Quantity] = {}
    rate = ds["success_rate"]
    for c in ds["controller"].values:
        for f in ds["frequency"].values:
            for p in ds["p"].values:
                r = float(rate.sel(controller=c, frequency=f, p=p))
                claim, decide = _claim(str(c), float(f), float(p))
                if decide is None:
                    out[success_name(str(c), float(f), float(p))] = Quantity(
                        None, r, "1", None, basis="reported", explanation=f"{c} at {f:g} Hz, p = {p:g}: {claim}")
                    continue
                ok = bool(np.isfinite(r) and decide(r))
                out[success_name(str(c), float(f), float(p))] = Quantity(
                    None, r, "1", None, claim=claim, ok=ok, explanation=None if ok else _miss(ds, r))
    freqs, ps = ds["frequency"].values, ds["p"].values
    if "bang_bang" in ds["controller"].values and np.isclose(ps, 0.2).any() \
            and np.isclose(freqs, 2.0).any() and np.isclose(freqs, 1.6).any():
        at = rate.sel(controller="bang_bang").isel(p=int(np.argmin(np.abs(ps - 0.2))))
        high = float(at.isel(frequency=int(np.argmin(np.abs(freqs - 2.0)))))
        low = float(at.isel(frequency=int(np.argmin(np.abs(freqs - 1.6)))))
        out["bang_bang_success_2hz_minus_1.6hz_p0.2"] = Quantity(
            None, high - low, "1", None, claim="bang-bang succeeds more often at 2 Hz than at 1.6 Hz (p = 0.2)",
            ok=high > low)
    return out


def plot_examples(ds: xr.Dataset, title: str) -> Figure:
    """theta and u of trial 0 for every controller (rows) and case (columns), as in Figs 6.4, 6.7, 6.8."""
    controllers = [str(c) for c in ds["controller"].values]
    cases = [(f, p) for f in ds["frequency"].values for p in ds["p"].values]
    fig = Figure(figsize=(4.8 * len(cases), 2.8 * len(controllers)))
    axes = np.array(fig.subplots(2 * len(controllers), len(cases), sharex=True, squeeze=False))
    for i, c in enumerate(controllers):
        for j, (f, p) in enumerate(cases):
            sel = ds.sel(controller=c, frequency=f, p=p)
            rate = float(sel["success_rate"])
            plots.time_history(axes[2 * i, j], axes[2 * i + 1, j], ds["time"].values, sel["example_theta"].values,
                               ds["time_u"].values, sel["example_u"].values,
                               title=f"{c}: {f:g} Hz, p = {p:g} ({rate:.0%} of {ds.sizes['trial']} initiate)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
