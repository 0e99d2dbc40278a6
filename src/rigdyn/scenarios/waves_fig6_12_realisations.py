"""Fig. 6.12: five realisations of the Shinozuka wave (Eq. 6.13), Hs = 0.95 m, w_r = 5 rad/s, r = 5.

Besides the five records, the Dataset holds the components (the spec's check values of Eq. 6.12-6.13)
and the elevation of a large ensemble of realisations at one instant: its variance must be the
sum a_k^2 / 2 that the discrete spectrum promises, within the ensemble's sampling error.
"""

from __future__ import annotations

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
    random_phases,
    record_times,
    synthesise,
    wave_components,
)
from rigdyn.waves.scaling import AmplitudeRuleField

# Eq. 6.12-6.13 evaluated for Hs = 0.95 m, w_r = 5 rad/s, r = 5 (spec waves.md, 4 decimals).
CHECK_FREQUENCIES = (1.2057, 1.3871, 1.6034, 1.9656, 5.0000)  # rad/s
CHECK_AMPLITUDES = (0.3831, 0.1480, 0.1378, 0.1237, 0.0388)  # m
PLOT_RANGE_M = 1.0  # the Y axes of Fig. 6.12 span [-1, 1] m


class RealisationsConfig(Config):
    """Fig. 6.12 setup (SI units)."""

    significant_height_m: pydantic.PositiveFloat = 0.95  # significant height Hs of the Pierson-Moskowitz sea
    cutoff_rad_s: pydantic.PositiveFloat = 5.0  # cut-off frequency w_r of the equal-energy components
    components: int = pydantic.Field(5, ge=1, le=10_000)  # number of wave components r
    amplitude_rule: AmplitudeRuleField = "upper_edge"
    realisations: int = pydantic.Field(5, ge=1, le=1000)  # realisations drawn as time histories
    duration_s: pydantic.PositiveFloat = 100.0  # length of each drawn record
    step_s: pydantic.PositiveFloat = 0.01  # sampling step of the records
    ensemble_members: int = pydantic.Field(20_000, ge=100, le=10_000_000)  # realisations of the elevation statistics
    ensemble_time_s: float = pydantic.Field(50.0, ge=0.0)  # time of the elevation statistics over the members
    seed: int = 0  # seed of the random phases

    @pydantic.model_validator(mode="after")
    def _step_fits(self):
        self.require_order("step_s", "duration_s", unit="s")  # at least one step
        return self


def variance_standard_error(amplitude: np.ndarray, members: int) -> float:
    """Standard error [m^2] of the sample variance of Y = sum a_k cos(phi_k) over ``members`` draws.

    Var(s^2) = (mu4 - sigma^4) / n with sigma^2 = sum a^2 / 2 and, since the fourth cumulant of
    a cos(phi) is -3 a^4 / 8, mu4 = 3 sigma^4 - 3/8 sum a^4.
    """
    sigma2 = np.sum(amplitude**2) / 2
    mu4 = 3 * sigma2**2 - 3 / 8 * np.sum(amplitude**4)
    return float(np.sqrt((mu4 - sigma2**2) / members))


@register
class WaveRealisations:
    id = "fig6.12"
    title = "Five realisations of a Pierson-Moskowitz sea, Hs = 0.95 m, w_r = 5 rad/s, r = 5"
    Config = RealisationsConfig

    def quick_config(self) -> RealisationsConfig:
        return RealisationsConfig(ensemble_members=4000)

    def run(self, config: RealisationsConfig, *, workers: int) -> xr.Dataset:
        spectrum = PiersonMoskowitz(config.significant_height_m)
        bands = equal_energy(spectrum, config.components, config.cutoff_rad_s)
        wave = wave_components(spectrum, bands, amplitude_rule=config.amplitude_rule)
        ds = synthesise(wave, record_times(config.duration_s, config.step_s), seed=config.seed,
                        realisations=config.realisations)
        phases = random_phases(config.seed, config.ensemble_members, wave.components)
        snapshot = elevation(wave, phases, [config.ensemble_time_s])[:, 0]
        ds["ensemble_elevation"] = ("member", snapshot,
                                    {"units": "m", "long_name": f"Y at t = {config.ensemble_time_s} s"})
        ds["band_width"] = ("component", bands.width, {"units": "rad/s", "long_name": "band width dw_k"})
        ds = ds.assign_coords(member=("member", np.arange(config.ensemble_members),
                                      {"units": "1", "long_name": "ensemble realisation index"}))
        ds.attrs.update(provenance(config, seed=config.seed))
        ds.attrs["ensemble_time_s"] = config.ensemble_time_s
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        out: dict[str, Quantity] = {}
        config = {key: ds.attrs.get(key) for key in ("target_significant_height_m", "cutoff_rad_s")}
        is_check = (np.isclose(config["target_significant_height_m"], 0.95)
                    and np.isclose(config["cutoff_rad_s"], 5.0) and ds.sizes["component"] == 5)
        if is_check:
            for k, (w, a) in enumerate(zip(CHECK_FREQUENCIES, CHECK_AMPLITUDES), start=1):
                got_w = float(ds["frequency"].values[k - 1])
                got_a = float(ds["amplitude"].values[k - 1])
                out[f"omega_{k}_rad_s"] = Quantity(None, got_w, "rad/s", None, ok=abs(got_w - w) <= 5e-5,
                                                   claim=f"Eq. 6.12 check value w_{k} = {w:.4f} rad/s")
                out[f"amplitude_{k}_m"] = Quantity(None, got_a, "m", None, ok=abs(got_a - a) <= 5e-5,
                                                   claim=f"Eq. 6.13 check value a_{k} = {a:.4f} m")
        largest = float(np.max(np.abs(ds["elevation"].values)))
        out["max_abs_elevation_m"] = Quantity(
            None, largest, "m", None, claim="the realisations stay within the [-1, 1] m axes of Fig. 6.12",
            ok=largest <= PLOT_RANGE_M)
        ratio = float(ds.attrs["realised_to_nominal_hs"])
        out["realised_to_target_hs"] = Quantity(
            None, ratio, "1", None, claim="Eq. 6.13 as printed (S at the upper band edge) over-weights "
            "the first band: the realised 4 sqrt(sum a_k^2/2) exceeds the target Hs", ok=ratio > 1)
        amplitude = ds["amplitude"].values
        snapshot = ds["ensemble_elevation"].values
        expected = float(np.sum(amplitude**2) / 2)
        error = variance_standard_error(amplitude, snapshot.size)
        variance = float(np.var(snapshot, ddof=1))
        out["ensemble_variance_m2"] = Quantity(
            None, variance, "m^2", None, ok=abs(variance - expected) <= 3 * error,
            claim=f"the variance of {snapshot.size} realisations at t = {ds.attrs['ensemble_time_s']} s is "
            f"sum a_k^2/2 = {expected:.5g} m^2 within 3 standard errors ({3 * error:.2g} m^2)")
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        n = ds.sizes["realisation"]
        fig = Figure(figsize=(7, 1.4 * n + 0.6))
        axes = np.atleast_1d(fig.subplots(n, 1, sharex=True))
        for ax, record in zip(axes, ds["elevation"].values):
            ax.plot(ds["time"], record, color="tab:blue", lw=0.8)
            ax.set(xlabel="t [s]", ylabel="Y [m]", ylim=(-PLOT_RANGE_M, PLOT_RANGE_M))
        axes[0].set_title(setup_of(self, ds).title("Fig. 6.12", "Hs = {:.3g} m, w_r = {:.3g} rad/s, r = {}".format(
            ds.attrs["target_significant_height_m"], ds.attrs["cutoff_rad_s"], ds.sizes["component"])), fontsize=10)
        axes[-1].set_xlabel("t [s]")
        fig.tight_layout()
        return fig
