"""Figs 6.21-6.22: the wave-excited pendulum without and with wait-and-act control (y, theta, u over tau).

Fig. 6.21: p = 0.1774 (Table 6.1 case d), "(a) oscillatory response without control and (b) pure rotary
response with control"; Fig. 6.22: p = 0.1984 (case e), "(a) both oscillatory and rotary response without
control and (b) pure rotary response with control"; k = 10 in both, control either constant or zero.

The thesis shows one chosen realisation. Here a small ensemble is run (the same jobs' members as in
Fig. 6.23, so the same numbers), the claims are decided over it, and the example drawn is the first
member that shows what the caption describes (or ``example`` if set). Example R values are over the
whole 100 s run; the figure shows tau <= 200 like the thesis' axes.
"""

from __future__ import annotations

import math

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.analysis.statistics import proportion_interval
from rigdyn.config import Config, FieldError
from rigdyn.pendulum.model import RIG_LENGTH
from rigdyn.pendulum.study import (ROTATING, ControlConfig, CustomWaveCase, WaveStudyConfig, _wave_problem,
                                  example_runs)
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register
from rigdyn.waves import elevation

__all__ = ["ControlExampleConfig", "Fig621Config", "Fig622Config", "WaveControlExample", "WaveControlExampleP01774",
           "WaveControlExampleP01984"]

U_AXIS_TOP = 0.4  # the u axes of Figs 6.21(b) and 6.22(b) end at 0.4


class ControlExampleConfig(Config):
    """One Table 6.1 case, or a ``custom`` case of one's own (p, w_r, r, k), a small ensemble, uncontrolled and
    controlled (SI; tau = w_n t)."""

    case: str = "d"  # Table 6.1 case
    custom: CustomWaveCase | None = None  # a case of one's own instead of the Table 6.1 row ``case``
    length_m: pydantic.PositiveFloat = RIG_LENGTH  # pendulum length l [m]
    realisations: int = pydantic.Field(24, ge=1, le=2000)  # members of the ensemble (wave realisations)
    example: int | None = pydantic.Field(None, ge=0)  # None: the first member matching the caption
    control: ControlConfig = ControlConfig()
    gamma: pydantic.NonNegativeFloat = 0.01  # nondimensional damping gamma = c / (m w_n) [1]
    duration_s: pydantic.PositiveFloat = 100.0  # rig time of each run
    step_s: pydantic.PositiveFloat = 1e-3  # fixed integration step (rig time)
    record_every: int = pydantic.Field(10, ge=1)  # steps between recorded samples
    plot_tau: pydantic.PositiveFloat = 200.0  # the tau axes of Figs 6.21-6.22
    seed: int = pydantic.Field(6023, ge=0)  # the seed of the Fig. 6.23 study: the same members

    @pydantic.field_validator("case")
    @classmethod
    def _known_case(cls, case: str) -> str:
        if case not in "abcdef" or len(case) != 1:
            raise ValueError("one of the Table 6.1 cases a-f")
        return case

    @pydantic.model_validator(mode="after")
    def _fits(self):
        self.require_order("step_s", "duration_s", unit="s")  # at least one step
        self.require(self.custom is None or "case" not in self.model_fields_set, {
            "case": "no Table 6.1 case with a custom table (the case is either a row or custom, not both)"})
        if self.custom is not None:  # the wave must scale to the rig (as the study checks for its cases)
            c = self.custom
            problem = _wave_problem((c.p, c.cutoff_rad_s, c.components), "upper_edge", "dominant", "realised",
                                    self.length_m)
            if problem is not None:
                raise FieldError(("custom", "cutoff_rad_s"), c.cutoff_rad_s, problem)
        if self.example is not None:  # a member that is run
            self.require(self.example < self.realisations, {
                "example": f'a member index < realisations = {self.realisations}, or "none"',
                "realisations": f"an integer > example = {self.example}"})
        return self


    def study(self) -> WaveStudyConfig:
        """The Fig. 6.23 study config that holds this case (its members are the study's)."""
        cases = {"cases": (), "custom_cases": (self.custom,)} if self.custom is not None else {"cases": (self.case,)}
        return WaveStudyConfig(**cases, control=self.control, gamma=self.gamma, length_m=self.length_m,
                               duration_s=self.duration_s, step_s=self.step_s, seed=self.seed)

    def case_config(self):
        """The job config of the case run."""
        return self.study().case_config(self.custom.name if self.custom is not None else self.case)

    def model_parameters(self) -> dict:
        """The parameter sets of the runs: pendulum, wave and controller of the case."""
        case = self.case_config()
        return {"pendulum": case.pendulum(), "wave": case.wave(), "control": case.controller()}


class Fig621Config(ControlExampleConfig):
    """Fig. 6.21: Table 6.1 case d (p = 0.1774)."""

    case: str = "d"  # Table 6.1 case


class Fig622Config(ControlExampleConfig):
    """Fig. 6.22: Table 6.1 case e (p = 0.1984)."""

    case: str = "e"  # Table 6.1 case


def _mixed(theta: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Runs that both rotate (theta covers a revolution) and oscillate (the velocity changes sign)."""
    turns = (theta.max(axis=-1) - theta.min(axis=-1)) >= 2 * math.pi
    reversals = np.count_nonzero(np.diff(np.sign(velocity), axis=-1) != 0, axis=-1) >= 2
    return turns & reversals


class WaveControlExample:
    """Base of Figs 6.21 and 6.22 (subclasses set id, title, case and the caption's uncontrolled motion)."""

    Config = ControlExampleConfig
    uncontrolled_mixed = False  # Fig. 6.22: "both oscillatory and rotary" without control
    figure = "6.21"

    def quick_config(self) -> ControlExampleConfig:
        return self.Config(realisations=16)

    def run(self, config: ControlExampleConfig, *, workers: int) -> xr.Dataset:
        case = config.case_config()
        members = np.arange(config.realisations)
        runs, wave, phases = example_runs(case, members, config.seed, record_every=config.record_every,
                                          workers=workers)
        rec = runs.records
        mixed = _mixed(rec[:, 0, :, 0], rec[:, 0, :, 1])
        log = runs.decision_log
        pulses = log[:, :, 6]
        wn = wave.natural_frequency
        dims = ("member", "variant", "time")
        attrs = lambda units, name: {"units": units, "long_name": name}  # noqa: E731
        ds = xr.Dataset(
            {"theta": (dims, rec[..., 0], attrs("rad", "angle theta (unwrapped)")),
             "velocity": (dims, rec[..., 1], attrs("1", "non-dimensional velocity theta' = omega / w_n")),
             "u": (dims, rec[..., 2], attrs("1", "control u = motor torque / m g l")),
             "y": (("member", "time"), elevation(wave.components, phases, runs.tau), attrs("1", "wave y = Y / l")),
             "rotation_number": (("member", "variant"), runs.rotation, attrs("1", "rotation number R (Eq. 6.16)")),
             "effort": ("member", runs.effort, attrs("1", "control effort: time average of |u|")),
             "pushes": ("member", runs.pushes, attrs("1", "pushes applied")),
             "uncontrolled_mixed": ("member", mixed.astype(np.int8),
                                    attrs("1", "uncontrolled run both rotates and oscillates (1) or not (0)")),
             "pulse": (("member", "decision"), pulses, attrs("1", "u decided at each major peak (0: no push)")),
             "pulse_error": (("member", "decision"), log[:, :, 5], attrs("rad", "phase error e at each peak")),
             "pulse_start": (("member", "decision"), log[:, :, 0] * runs.step_tau,
                             attrs("1", "tau of the major peak")),
             "pulse_end": (("member", "decision"), log[:, :, 1] * runs.step_tau,
                           attrs("1", "tau of the next major valley"))},
            coords={"member": ("member", members, attrs("1", "realisation index (as in the Fig. 6.23 study)")),
                    "variant": ("variant", ["uncontrolled", "controlled"], attrs("1", "without or with control")),
                    "time": ("time", runs.tau, attrs("1", "non-dimensional time tau = w_n t")),
                    "decision": ("decision", np.arange(log.shape[1]), attrs("1", "prediction number"))})
        ds["time_s"] = ("time", runs.tau / wn, attrs("s", "time t = tau / w_n"))
        ds.attrs.update(provenance(config, seed=config.seed))
        ds.attrs.update(p=case.p, figure=self.figure, natural_frequency_rad_s=wn,
                        gain_nondimensional=case.controller().nondimensional_gain(wn))
        return ds

    def _wanted(self, ds: xr.Dataset) -> np.ndarray:
        r = ds["rotation_number"].values
        wanted = (r[:, 0] < ROTATING) & (r[:, 1] > ROTATING)
        return wanted & (ds["uncontrolled_mixed"].values == 1) if self.uncontrolled_mixed else wanted

    def _example(self, ds: xr.Dataset) -> int:
        config = self.Config.model_validate_json(ds.attrs["config"])
        if config.example is not None and config.example < ds.sizes["member"]:
            return config.example
        wanted = np.flatnonzero(self._wanted(ds))
        return int(wanted[0]) if wanted.size else 0

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        n = ds.sizes["member"]
        wanted = self._wanted(ds)
        hits = proportion_interval(int(wanted.sum()), n)
        motion = "both rotates and oscillates" if self.uncontrolled_mixed else "oscillates"
        j = self._example(ds)
        r = ds["rotation_number"].values
        pulses = np.abs(ds["pulse"].values)
        pulses = pulses[np.isfinite(pulses) & (pulses > 0)]
        typical = float(np.quantile(pulses, 0.95)) if pulses.size else 0.0
        largest = float(pulses.max()) if pulses.size else 0.0
        u = ds["u"].isel(member=j, variant=1).values
        starts, ends, values = (ds[k].isel(member=j).values for k in ("pulse_start", "pulse_end", "pulse"))
        tau = ds["time"].values
        worst = 0.0  # the largest departure of the recorded u from the decided constant or zero
        inside = np.zeros(tau.size, bool)
        for a, b, v in zip(starts, ends, values):
            if np.isfinite(a) and v != 0:
                span = (tau >= a - 1e-9) & (tau < b - 1e-9)
                inside |= span
                worst = max(worst, float(np.max(np.abs(u[span] - v), initial=0.0)))
        worst = max(worst, float(np.max(np.abs(u[~inside]), initial=0.0)))
        caption = f"Fig. {self.figure} (p = {ds.attrs['p']})"
        return {
            "runs_rotating_only_with_control_fraction": Quantity(
                None, hits.proportion, "1", None, ok=hits.low > 0,
                claim=(f"{caption}: there are runs where the pendulum {motion} without control (R < {ROTATING}) and "
                       f"rotates with it (R > {ROTATING}): {int(wanted.sum())} of {n}, 95 % interval "
                       f"[{hits.low:.3f}, {hits.high:.3f}]")),
            "example_R_uncontrolled": Quantity(
                None, r[j, 0], "1", None, basis="reported",
                explanation=f"{caption}(a): R of the example drawn (member {j}) without control; the example is "
                            "the first member that fits the caption, so its fit is not evidence (the fraction is)"),
            "example_R_controlled": Quantity(
                None, r[j, 1], "1", None, basis="reported",
                explanation=f"{caption}(b): R of the same wave and start with control (member {j})"),
            "pulse_u_95th_percentile": Quantity(
                None, typical, "1", None, ok=typical <= U_AXIS_TOP,
                claim=(f"{caption}(b): the pulses fit the 0-{U_AXIS_TOP} u axis (the spec's reading: they reach about "
                       f"0.36): 95th percentile of |u| over the {pulses.size} pushes of {n} runs; the largest, after a "
                       f"short peak-to-valley interval, is {largest:.3f}")),
            "u_constant_or_zero_max_departure": Quantity(
                None, worst, "1", None, ok=worst <= 1e-12,
                claim=(f"{caption}: the control signal is either constant (from a major peak to the next valley) "
                       "or zero: largest departure of the recorded u in the example")),
        }

    def plot(self, ds: xr.Dataset) -> Figure:
        j = self._example(ds)
        setup = setup_of(self, ds)
        config = setup.config
        whole = ds.isel(member=j)
        member = ds["member"].values[j]
        s = whole[["theta", "u", "y"]].sel(time=ds["time"].values[ds["time"].values <= config.plot_tau])
        fig = Figure(figsize=(10, 7.5), layout="constrained")
        axes = fig.subplots(3, 2, sharex=True)
        for col, variant in enumerate(("uncontrolled", "controlled")):
            v = s.sel(variant=variant)
            wrapped = (v["theta"] + np.pi) % (2 * np.pi) - np.pi
            axes[0, col].plot(s["time"], s["y"], color="tab:green", lw=0.7)
            axes[1, col].plot(s["time"], wrapped, ",", color="tab:red")
            axes[2, col].plot(s["time"], v["u"], color="tab:blue", lw=0.8)
            r = float(whole["rotation_number"].sel(variant=variant))
            run = f"({'ab'[col]}) {variant}, member {member}"
            for ax, label, what in zip(axes[:, col], ("y = Y / l [1]", r"$\theta$ (wrapped) [rad]",
                                                      "u = T / (m g l) [1]"),
                                       (f"wave, R = {r:.3f}", "pendulum angle", "control")):
                ax.set(xlabel=r"$\tau = \omega_n t$ [1]", ylabel=label)
                ax.set_title(f"{run}: {what}", fontsize=9)
        fig.suptitle(setup.title(f"Fig. {self.figure}", f"p = {float(ds.attrs['p']):.4g}, "
                                 f"k_nd = {ds.attrs['gain_nondimensional']:.4f}, gamma = {config.gamma:g}"),
                     fontsize=10)
        return fig


@register
class WaveControlExampleP01774(WaveControlExample):
    id = "fig6.21"
    title = "Wave-excited pendulum, p = 0.1774: oscillating without control, rotating with wait-and-act control"
    Config = Fig621Config
    figure = "6.21"


@register
class WaveControlExampleP01984(WaveControlExample):
    id = "fig6.22"
    title = "Wave-excited pendulum, p = 0.1984: rotation mixed with swings without control, rotating with control"
    Config = Fig622Config
    uncontrolled_mixed = True
    figure = "6.22"
