"""Fig. 6.15: the waves of Fig. 6.12 scaled to the rig (l = 0.271 m), y(tau) on tau = w_n t.

Same seed and realisation indices as Fig. 6.12, so the same phases: the scaled wave is the full-scale
wave with time compressed by s = 2 w_n / w_1 and heights multiplied by c. The thesis gives no p for
this figure; the default p = Hs / l = 3.506 is Eq. 6.15's y = Y / l with the caption's Hs. The
caption's "w_peak = 12.06" is, as in Fig. 6.14, the periodogram bin of a 100 s rig record.
"""

from __future__ import annotations

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register
from rigdyn.scenarios.waves_fig6_13_selected_frequencies import CONTRAST, PRINTED_REASON, RECORD_READING
from rigdyn.waves import (
    PiersonMoskowitz,
    elevation,
    equal_energy,
    periodogram_peak,
    random_phases,
    record_times,
    scale_to_rig,
    synthesise,
    wave_components,
)
from rigdyn.waves.scaling import AmplitudeRuleField, FrequencyTargetField, HeightRuleField

THESIS_PEAK = 12.06  # rad/s, caption of Fig. 6.15
PRINTED_UNIT = 0.01  # rad/s
FIG_AXIS_END = 600.0  # the tau axes of Fig. 6.15 end at 600


class ScaledWavesConfig(Config):
    """Fig. 6.15 setup (SI units; the wave itself is non-dimensional)."""

    significant_height_m: pydantic.PositiveFloat = 0.95  # significant height Hs of the Pierson-Moskowitz sea
    cutoff_rad_s: pydantic.PositiveFloat = 5.0  # cut-off frequency w_r of the equal-energy components
    components: int = pydantic.Field(5, ge=1, le=10_000)  # number of wave components r
    amplitude_rule: AmplitudeRuleField = "upper_edge"
    length_m: pydantic.PositiveFloat = 0.271  # pendulum length l of the scaling
    forcing_amplitude: pydantic.PositiveFloat | None = None  # None: Hs / l
    frequency_target: FrequencyTargetField = "dominant"
    height: HeightRuleField = "realised"
    realisations: int = pydantic.Field(5, ge=1, le=1000)  # realisations drawn
    rig_duration_s: pydantic.PositiveFloat = 100.0  # rig time of each record
    rig_step_s: pydantic.PositiveFloat = 0.01  # sampling step of the records (rig time)
    seed: int = 0  # seed of the random phases

    @pydantic.model_validator(mode="after")
    def _step_fits(self):
        self.require_order("rig_step_s", "rig_duration_s", unit="s")  # at least one step
        return self


@register
class ScaledWaves:
    id = "fig6.15"
    title = "The waves of Fig. 6.12 scaled to the pendulum rig: peak at 2 w_n, height p"
    Config = ScaledWavesConfig

    def quick_config(self) -> ScaledWavesConfig:
        return ScaledWavesConfig()

    def run(self, config: ScaledWavesConfig, *, workers: int) -> xr.Dataset:
        spectrum = PiersonMoskowitz(config.significant_height_m)
        wave = wave_components(spectrum, equal_energy(spectrum, config.components, config.cutoff_rad_s),
                               amplitude_rule=config.amplitude_rule)
        p = config.forcing_amplitude or config.significant_height_m / config.length_m
        rig = scale_to_rig(wave, forcing_amplitude=p, spectrum=spectrum, length=config.length_m,
                           frequency_target=config.frequency_target, height=config.height)
        tau = rig.natural_frequency * record_times(config.rig_duration_s, config.rig_step_s)
        ds = synthesise(rig.components, tau, seed=config.seed, realisations=config.realisations)
        # The same realisation at full scale: t_full = s t_rig = s tau / w_n, heights / c.
        phases = random_phases(config.seed, config.realisations, wave.components)
        full = elevation(wave, phases, rig.frequency_factor * tau / rig.natural_frequency)
        ds["full_scale_elevation"] = (("realisation", "time"), full,
                                      {"units": "m", "long_name": "the same wave at full scale, Y"})
        ds["natural_frequency"] = ((), rig.natural_frequency, {"units": "rad/s", "long_name": "w_n"})
        ds["height_factor"] = ((), rig.height_factor, {"units": "1/m", "long_name": "c in y = c Y"})
        ds["frequency_factor"] = ((), rig.frequency_factor,
                                  {"units": "1", "long_name": "s, rig / full-scale frequency"})
        ds.attrs.update(provenance(config, seed=config.seed))
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        tau, y = ds["time"].values, ds["elevation"].values
        wn = float(ds["natural_frequency"])
        peak = wn * periodogram_peak(tau, y[0])
        dominant = wn * float(ds["frequency"].values[np.argmax(ds["amplitude"].values)])
        p = float(ds.attrs["forcing_amplitude_p"])
        height = 4 * float(np.std(y)) / p
        gap = float(np.max(np.abs(y - float(ds["height_factor"]) * ds["full_scale_elevation"].values)))
        return {
            "periodogram_peak_rad_s": Quantity(THESIS_PEAK, peak, "rad/s", PRINTED_UNIT, basis="calibrated",
                                               tolerance_reason=PRINTED_REASON, explanation=RECORD_READING),
            "dominant_component_rad_s": Quantity(
                THESIS_PEAK, dominant, "rad/s", PRINTED_UNIT, basis="derived", tolerance_reason=PRINTED_REASON,
                explanation=CONTRAST.format(printed=THESIS_PEAK, other="periodogram_peak_rad_s",
                                            what="dominant component 2 w_n", value=dominant)),
            "significant_height_over_p": Quantity(
                None, height, "1", None, ok=abs(height - 1) <= 0.02,
                claim="y is scaled so that Hs_scaled / l = p: 4 std(y) of the records is p within 2 %"),
            "scaled_is_full_scale_wave_max_abs": Quantity(
                None, gap, "1", None, ok=gap <= 1e-9 * max(p, 1.0),
                claim="Fig. 6.15 shows the waves of Fig. 6.12 scaled: y(tau) = c Y(s tau / w_n)"),
            "record_end_tau": Quantity(
                None, float(tau[-1]), "1", None, ok=FIG_AXIS_END <= tau[-1] <= 1.05 * FIG_AXIS_END,
                claim="a 100 s rig record spans the 0-600 tau axis of Fig. 6.15 (tau = w_n t)"),
        }

    def plot(self, ds: xr.Dataset) -> Figure:
        n = ds.sizes["realisation"]
        fig = Figure(figsize=(7, 1.4 * n + 0.6))
        axes = np.atleast_1d(fig.subplots(n, 1, sharex=True))
        for ax, record in zip(axes, ds["elevation"].values):
            ax.plot(ds["time"], record, color="tab:green", lw=0.5)
            ax.set(xlabel=r"$\tau = \omega_n t$ [1]", ylabel="y = c Y [1]")
        what = f"scaled waves, p = {ds.attrs['forcing_amplitude_p']:.4g}, l = {ds.attrs['length_m']:g} m"
        axes[0].set_title(setup_of(self, ds).title("Fig. 6.15", what), fontsize=10)
        fig.tight_layout()
        return fig
