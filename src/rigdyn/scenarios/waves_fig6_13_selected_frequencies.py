"""Figs 6.13-6.14: the spectrum with its equal-energy components, before and after scaling to the rig.

The thesis labels the peak of Fig. 6.13 "w_peak = 1.1937 rad/s" and that of Fig. 6.14 "12.0625
rad/s". Neither is an analytic peak (1.2854 rad/s; 2 w_n = 12.0332 rad/s): both are the largest bin of
the periodogram of a 100 s record sampled at 0.01 s (MATLAB's 0:0.01:100, 10001 samples, bins
2 pi k / 100.01 s): bin 19, 1.19369 rad/s, holds the dominant component w_1 = 1.2057 rad/s; after
scaling w_1 to 2 w_n, bin 192, 12.06251 rad/s. Both numbers are reproduced, next to the analytic
ones, and the periodogram peak is checked to be the same bin for every realisation.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register
from rigdyn.waves import (
    PiersonMoskowitz,
    elevation,
    equal_energy,
    periodogram_peak,
    random_phases,
    record_times,
    scale_to_rig,
    wave_components,
)
from rigdyn.waves.scaling import AmplitudeRuleField, FrequencyTargetField

THESIS_PEAK = 1.1937  # rad/s, Fig. 6.13
THESIS_SCALED_PEAK = 12.0625  # rad/s, Fig. 6.14
PRINTED_UNIT = 1e-4  # rad/s: one unit of the last printed digit
PRINTED_REASON = "one unit of the last printed digit"
RECORD_READING = (
    "the record reading (MATLAB's 0:0.01:100 s, 10001 samples: include_endpoint = true) was chosen because its "
    "periodogram bin is then the printed number; the bin is the printed quantity, so the match is by construction "
    "of the reading")
CONTRAST = ("a deliberate contrast: the printed {printed} rad/s is the periodogram bin of a 100 s record (see {other}), "
            "not the {what}, which is {value:.4f} rad/s")
FIG_6_14_AXIS = 50.0  # rad/s: the w axis of Fig. 6.14 ends here


class SelectedFrequenciesConfig(Config):
    """Figs 6.13-6.14 setup (SI units)."""

    significant_height_m: pydantic.PositiveFloat = 0.95  # significant height Hs of the Pierson-Moskowitz sea
    cutoff_rad_s: pydantic.PositiveFloat = 5.0  # cut-off frequency w_r of the equal-energy components
    components: int = pydantic.Field(5, ge=1, le=10_000)  # number of wave components r
    amplitude_rule: AmplitudeRuleField = "upper_edge"
    frequency_target: FrequencyTargetField = "dominant"
    length_m: pydantic.PositiveFloat = 0.271  # pendulum length l of the scaling
    record_duration_s: pydantic.PositiveFloat = 100.0  # length of each record whose periodogram peak is taken
    sample_interval_s: pydantic.PositiveFloat = 0.01  # sampling step of the records
    include_endpoint: bool = True  # whether a record includes its end time
    window: Literal["rectangular", "hann"] = "rectangular"  # window of the periodogram
    realisations: int = pydantic.Field(200, ge=1, le=100_000)  # records, each with its own random phases
    points: int = pydantic.Field(501, ge=10, le=100_000)  # frequencies of the drawn spectrum, from 0 to cutoff_rad_s
    seed: int = 0  # seed of the random phases

    @pydantic.model_validator(mode="after")
    def _step_fits(self):
        self.require_order("sample_interval_s", "record_duration_s", unit="s")  # at least one step
        return self


@register
class SelectedFrequencies:
    id = "fig6.13"
    title = "Spectrum of Hs = 0.95 m with its equal-energy components, full scale and scaled (Figs 6.13-6.14)"
    Config = SelectedFrequenciesConfig

    def quick_config(self) -> SelectedFrequenciesConfig:
        return SelectedFrequenciesConfig(realisations=20)

    def run(self, config: SelectedFrequenciesConfig, *, workers: int) -> xr.Dataset:
        spectrum = PiersonMoskowitz(config.significant_height_m)
        bands = equal_energy(spectrum, config.components, config.cutoff_rad_s)
        wave = wave_components(spectrum, bands, amplitude_rule=config.amplitude_rule)
        # p only sets heights, which move no peak; 1 keeps y in units of its significant height.
        rig = scale_to_rig(wave, forcing_amplitude=1.0, spectrum=spectrum, length=config.length_m,
                           frequency_target=config.frequency_target)
        t = record_times(config.record_duration_s, config.sample_interval_s,
                         include_endpoint=config.include_endpoint)
        phases = random_phases(config.seed, config.realisations, wave.components)
        full_peaks = [periodogram_peak(t, y, window=config.window) for y in elevation(wave, phases, t)]
        rig_wave = rig.rig_components
        rig_peaks = [periodogram_peak(t, y, window=config.window) for y in elevation(rig_wave, phases, t)]
        omega = np.linspace(0.0, config.cutoff_rad_s, config.points)
        top = float(spectrum.density(spectrum.peak_frequency))
        share = np.diff(spectrum.cumulative(bands.edges)) / float(spectrum.cumulative(bands.edges[-1]))
        factor = rig.frequency_factor
        units = {"units": "rad/s"}
        ds = xr.Dataset(
            {"normalised_density": ("omega", spectrum.density(omega) / top,
                                    {"units": "1", "long_name": "S(w) / max S"}),
             "component_frequency": ("component", wave.frequency, units | {"long_name": "w_k, full scale"}),
             "component_density": ("component", spectrum.density(wave.frequency) / top,
                                   {"units": "1", "long_name": "S(w_k) / max S"}),
             "band_energy_share": ("component", share,
                                   {"units": "1", "long_name": "share of the energy below w_r in band k"}),
             "rig_component_frequency": ("component", rig_wave.frequency,
                                         units | {"long_name": "w_k scaled to the rig"}),
             "periodogram_peak": ("realisation", full_peaks,
                                  units | {"long_name": "largest periodogram bin, full-scale record"}),
             "rig_periodogram_peak": ("realisation", rig_peaks,
                                      units | {"long_name": "largest periodogram bin, rig record"}),
             "analytic_peak": ((), spectrum.peak_frequency, units | {"long_name": "analytic PM peak"}),
             "twice_natural_frequency": ((), 2 * rig.natural_frequency, units | {"long_name": "2 w_n"}),
             "rig_dominant_frequency": ((), rig_wave.dominant_frequency,
                                        units | {"long_name": "scaled dominant component"}),
             "frequency_factor": ((), factor, {"units": "1", "long_name": "rig / full-scale frequency"})},
            coords={"omega": ("omega", omega, units | {"long_name": "angular frequency, full scale"}),
                    "component": ("component", np.arange(1, wave.components + 1),
                                  {"units": "1", "long_name": "component index k"}),
                    "realisation": ("realisation", np.arange(config.realisations),
                                    {"units": "1", "long_name": "realisation index"})},
            attrs=provenance(config, seed=config.seed))
        ds.attrs["record_samples"] = t.size
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        full, rig = ds["periodogram_peak"].values, ds["rig_periodogram_peak"].values
        spread = float(np.ptp(full))
        rig_spread = float(np.ptp(rig))
        share_gap = float(np.max(np.abs(ds["band_energy_share"].values - 1 / ds.sizes["component"])))
        highest = float(ds["rig_component_frequency"].values.max())
        samples = ds.attrs["record_samples"]
        return {
            "analytic_peak_rad_s": Quantity(
                THESIS_PEAK, ds["analytic_peak"], "rad/s", PRINTED_UNIT, basis="derived", tolerance_reason=PRINTED_REASON,
                explanation=CONTRAST.format(printed=THESIS_PEAK, other="periodogram_peak_rad_s",
                                            what="peak of the spectrum", value=float(ds["analytic_peak"]))),
            "periodogram_peak_rad_s": Quantity(THESIS_PEAK, full[0], "rad/s", PRINTED_UNIT, basis="calibrated",
                                               tolerance_reason=PRINTED_REASON, explanation=RECORD_READING),
            "periodogram_peak_spread_rad_s": Quantity(
                None, spread, "rad/s", None, ok=spread == 0.0,
                claim=f"the periodogram peak ({samples} samples) is the same bin for all "
                f"{full.size} realisations, whatever the phases"),
            "scaled_peak_rad_s": Quantity(
                THESIS_SCALED_PEAK, ds["rig_dominant_frequency"], "rad/s", PRINTED_UNIT, basis="derived",
                tolerance_reason=PRINTED_REASON,
                explanation=CONTRAST.format(printed=THESIS_SCALED_PEAK, other="scaled_periodogram_peak_rad_s",
                                            what="scaled dominant component 2 w_n",
                                            value=float(ds["rig_dominant_frequency"]))),
            "scaled_periodogram_peak_rad_s": Quantity(THESIS_SCALED_PEAK, rig[0], "rad/s", PRINTED_UNIT,
                                                      basis="calibrated", tolerance_reason=PRINTED_REASON,
                                                      explanation=RECORD_READING),
            "scaled_periodogram_peak_spread_rad_s": Quantity(
                None, rig_spread, "rad/s", None, ok=rig_spread == 0.0,
                claim=f"the scaled record's periodogram peak is the same bin for all {rig.size} "
                "realisations"),
            "band_energy_share_error": Quantity(
                None, share_gap, "1", None, ok=share_gap <= 1e-12,
                claim="the selected frequencies hold equal spectral content (Fig. 6.13): each band 1/r "
                "of the energy below w_r, to 1e-12"),
            "highest_scaled_component_rad_s": Quantity(
                None, highest, "rad/s", None, ok=highest <= FIG_6_14_AXIS,
                claim="the scaled components lie on the 0-50 rad/s axis of Fig. 6.14"),
        }

    def plot(self, ds: xr.Dataset) -> Figure:
        fig = Figure(figsize=(10, 3.6))
        left, right = fig.subplots(1, 2)
        factor = float(ds["frequency_factor"])
        setup = setup_of(self, ds)
        omega, density = ds["omega"].values, ds["normalised_density"].values
        for ax, scale, peak, name in ((left, 1.0, ds["periodogram_peak"].values[0],
                                       setup.title("Fig. 6.13",
                                                   f"full scale, Hs = {setup.config.significant_height_m:g} m")),
                                      (right, factor, ds["rig_periodogram_peak"].values[0],
                                       setup.title("Fig. 6.14", f"scaled to the rig (frequencies x {factor:.4g})"))):
            ax.plot(scale * omega, density, color="tab:blue")
            ax.plot(scale * ds["component_frequency"], ds["component_density"], "o", mfc="none",
                    color="tab:red", label="selected w_k")
            peak_density = np.interp(peak / scale, omega, density)
            ax.plot(peak, peak_density, "*", color="k", ms=10, label=f"periodogram peak {peak:.4f} rad/s")
            ax.set(xlabel="w [rad/s]", ylabel="S(w) / max S [1]", ylim=(0, 1.1))
            ax.set_title(name, fontsize=9)
            ax.legend(fontsize=8)
        fig.tight_layout()
        return fig
