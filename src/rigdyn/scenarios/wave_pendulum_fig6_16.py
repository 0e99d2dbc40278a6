"""Figs 6.16-6.17: a pendulum driven by a sea wave (Hs = 0.47 m, w_r = 10 rad/s, r = 5) and R(tau).

The wave is built at full scale (Pierson-Moskowitz, equal-energy bands up to the full-scale cut-off
w_r = 10 rad/s) and scaled to the rig as in Fig. 6.15 (dominant component at 2 w_n, realised
significant height p = Hs / l = 1.734 unless ``forcing_amplitude`` is set: the thesis prints no p).
Uncontrolled, gamma = 0.01, 100 s at 1 ms, random initial states (the spec's default). Fig. 6.16 shows
one response over tau <= 100, Fig. 6.17 the running rotation number R(tau) of five waves. The claims
are decided over a small ensemble of such waves, not over the five drawn: a mixture of rotation and
oscillation, and R settling in the 0-0.3 range of Fig. 6.17's axes.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.analysis.statistics import proportion_interval, quantile_interval
from rigdyn.config import Config
from rigdyn.pendulum.model import PendulumParams
from rigdyn.pendulum.predictive import run_wave_pendulums
from rigdyn.pendulum.waves import initial_states, member_phases, running_rotation_number
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register
from rigdyn.waves import PiersonMoskowitz, elevation, equal_energy, scale_to_rig, wave_components
from rigdyn.waves.scaling import AmplitudeRuleField

__all__ = ["WaveExcitedPendulum", "WaveExcitedPendulumConfig"]

R_AXIS_TOP = 0.3  # Fig. 6.17's R axes end at 0.3
FIG_6_16_TAU = 100.0  # Fig. 6.16's tau axis


class WaveExcitedPendulumConfig(Config):
    """Figs 6.16-6.17 (SI; the wave and R are non-dimensional)."""

    significant_height_m: pydantic.PositiveFloat = 0.47  # significant height Hs of the full-scale Pierson-Moskowitz sea
    cutoff_rad_s: pydantic.PositiveFloat = 10.0  # full-scale w_r (as in Fig. 6.12)
    components: int = pydantic.Field(5, ge=1, le=1000)  # number of wave components r
    amplitude_rule: AmplitudeRuleField = "upper_edge"
    length_m: pydantic.PositiveFloat = 0.271  # pendulum length l
    forcing_amplitude: pydantic.PositiveFloat | None = None  # p; None: Hs / l
    gamma: pydantic.NonNegativeFloat = 0.01  # nondimensional damping gamma = c / (m w_n) [1]
    duration_s: pydantic.PositiveFloat = 100.0  # rig time of each run
    step_s: pydantic.PositiveFloat = 1e-3  # fixed integration step (rig time)
    initial: Literal["random", "rotating", "rest"] = "random"  # initial state: random, rotating (0, 2) or at rest
    waves: int = pydantic.Field(5, ge=1, le=50)  # drawn in Fig. 6.17
    realisations: int = pydantic.Field(100, ge=5, le=100_000)  # the ensemble the claims are decided on
    record_every: int = pydantic.Field(20, ge=1)  # steps between recorded samples
    seed: int = pydantic.Field(616, ge=0)  # seed of the waves' phases and the initial states

    @pydantic.model_validator(mode="after")
    def _step_fits(self):
        self.require_order("step_s", "duration_s", unit="s")  # at least one step
        return self

    def wave(self):
        """(spectrum, the wave scaled to the rig, p)."""
        spectrum = PiersonMoskowitz(self.significant_height_m)
        full = wave_components(spectrum, equal_energy(spectrum, self.components, self.cutoff_rad_s),
                               amplitude_rule=self.amplitude_rule)
        p = self.forcing_amplitude or self.significant_height_m / self.length_m
        return spectrum, scale_to_rig(full, forcing_amplitude=p, spectrum=spectrum, length=self.length_m), p

    def model_parameters(self) -> dict:
        """The parameter sets of the runs: the pendulum (length, damping gamma w_n) and the scaled wave."""
        _, rig, _ = self.wave()
        return {"pendulum": PendulumParams(length=self.length_m).with_gamma(self.gamma), "wave": rig}


def _mixed(theta: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    turns = (theta.max(axis=-1) - theta.min(axis=-1)) >= 2 * math.pi
    reversals = np.count_nonzero(np.diff(np.sign(velocity), axis=-1) != 0, axis=-1) >= 2
    return turns & reversals


@register
class WaveExcitedPendulum:
    id = "fig6.16"
    title = "Pendulum excited by a scaled sea wave (Hs = 0.47 m, w_r = 10 rad/s, r = 5) and R(tau) (Figs 6.16-6.17)"
    Config = WaveExcitedPendulumConfig

    def quick_config(self) -> WaveExcitedPendulumConfig:
        return WaveExcitedPendulumConfig()  # 100 waves of 100 s take about a second

    def run(self, config: WaveExcitedPendulumConfig, *, workers: int) -> xr.Dataset:
        spectrum, rig, p = config.wave()
        n = max(config.realisations, config.waves)
        members = np.arange(n)
        phases = member_phases(config.seed, members, config.components)
        runs = run_wave_pendulums(rig, phases, initial_states(config.seed, members, config.initial), gamma=config.gamma,
                                  step_s=config.step_s, duration_s=config.duration_s, variants=(0,),
                                  record=members, record_every=config.record_every, workers=workers)
        theta, velocity = runs.records[:, 0, :, 0], runs.records[:, 0, :, 1]
        running = running_rotation_number(runs.tau, theta.T).T
        attrs = lambda units, name: {"units": units, "long_name": name}  # noqa: E731
        shown = slice(0, config.waves)
        ds = xr.Dataset(
            {"theta": (("wave", "time"), theta[shown], attrs("rad", "angle theta (unwrapped)")),
             "y": (("wave", "time"), elevation(rig.components, phases[shown], runs.tau), attrs("1", "wave y = Y / l")),
             "running_R": (("wave", "time"), running[shown], attrs("1", "running rotation number R(tau)")),
             "rotation_number": ("member", runs.rotation[:, 0], attrs("1", "rotation number R at the end (Eq. 6.16)")),
             "mixed": ("member", _mixed(theta, velocity).astype(np.int8),
                       attrs("1", "the response both rotates and oscillates (1) or not (0)")),
             "R_second_half_change": ("member", np.abs(running[:, -1] - running[:, running.shape[1] // 2]),
                                      attrs("1", "|R(tau2) - R(tau2 / 2)|")),
             "amplitude": ("component", rig.components.amplitude, attrs("1", "scaled amplitude b_k")),
             "frequency": ("component", rig.components.frequency, attrs("1", "scaled frequency nu_k on tau"))},
            coords={"wave": ("wave", members[shown], attrs("1", "realisation index")),
                    "member": ("member", members, attrs("1", "realisation index")),
                    "time": ("time", runs.tau, attrs("1", "non-dimensional time tau = w_n t")),
                    "component": ("component", np.arange(1, config.components + 1), attrs("1", "component k"))})
        ds.attrs.update(provenance(config, seed=config.seed))
        ds.attrs.update(forcing_amplitude_p=p, natural_frequency_rad_s=rig.natural_frequency)
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        n = ds.sizes["member"]
        mixed = proportion_interval(int(ds["mixed"].sum()), n)
        median = quantile_interval(ds["rotation_number"].values, 0.5)
        change = float(np.median(ds["R_second_half_change"].values))
        shown = ", ".join(f"{v:.3f}" for v in ds["running_R"].values[:, -1])
        return {
            "mixed_response_fraction": Quantity(
                None, mixed.proportion, "1", None, ok=mixed.low > 0.5,
                claim=(f"Fig. 6.16: the responses are a mixture of rotational and oscillatory motion: most runs "
                       f"({int(ds['mixed'].sum())} of {n}, 95 % interval [{mixed.low:.3f}, {mixed.high:.3f}]) both "
                       "make a revolution and reverse")),
            "median_R": Quantity(
                None, median.value, "1", None, ok=0 <= median.low and median.high <= R_AXIS_TOP,
                claim=(f"Fig. 6.17: R settles within the 0-{R_AXIS_TOP} axis: median R after 100 s of {n} waves, "
                       f"95 % interval [{median.low:.3f}, {median.high:.3f}] (the {ds.sizes['wave']} drawn end at "
                       f"{shown})")),
            "median_R_change_second_half": Quantity(
                None, change, "1", None, ok=change <= 0.05,
                claim=("Fig. 6.17: R(tau) has settled by the end of the run: median |R(tau2) - R(tau2 / 2)| "
                       "below 0.05"),
                explanation=None if change <= 0.05 else (
                    "unexplained: in the model the running R of a mixed response still drifts over the second "
                    "half of the run (the sea keeps switching the pendulum between rotation and oscillation); "
                    "the thesis shows few runs and does not say over what time R settles")),
        }

    def plot(self, ds: xr.Dataset) -> Figure:
        setup = setup_of(self, ds)
        config = setup.config
        n = ds.sizes["wave"]
        rows = (n + 1) // 2
        fig = Figure(figsize=(10, 2.3 * (rows + 1) + 0.5), layout="constrained")
        grid = fig.add_gridspec(rows + 1, 2)
        tau = r"$\tau = \omega_n t$ [1]"
        first = ds["wave"].values[0]
        early = ds.isel(wave=0).where(ds["time"] <= FIG_6_16_TAU, drop=True)
        wave_ax, angle_ax = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
        wave_ax.plot(early["time"], early["y"], color="tab:green", lw=0.8)
        wave_ax.set(xlabel=tau, ylabel="y = Y / l [1]")
        wave_ax.set_title(f"{setup.figure('Fig. 6.16: ')}wave {first}: base excitation", fontsize=9)
        angle_ax.plot(early["time"], (early["theta"] + np.pi) % (2 * np.pi) - np.pi, ",", color="tab:red")
        angle_ax.set(xlabel=tau, ylabel=r"$\theta$ (wrapped) [rad]")
        angle_ax.set_title(f"{setup.figure('Fig. 6.16: ')}wave {first}: pendulum angle", fontsize=9)
        for k, (wave, running) in enumerate(zip(ds["wave"].values, ds["running_R"].values)):
            ax = fig.add_subplot(grid[1 + k // 2, k % 2])
            ax.plot(ds["time"], running, color="k", lw=0.8)
            ax.set(xlabel=tau, ylabel="running R [1]",
                   ylim=(0, max(R_AXIS_TOP, float(np.nanmax(running[len(running) // 10:])) * 1.1)))
            ax.set_title(f"{setup.figure('Fig. 6.17: ')}wave {wave}: R(tau), final R = {running[-1]:.3f}", fontsize=9)
        fig.suptitle(setup.title("Figs 6.16-6.17", f"p = {ds.attrs['forcing_amplitude_p']:.4g}, Hs = "
                                 f"{config.significant_height_m:g} m, w_r = {config.cutoff_rad_s:g} rad/s, "
                                 f"r = {config.components}, gamma = {config.gamma:g}"), fontsize=10)
        return fig
