"""Fig. 6.11: Pierson-Moskowitz spectra (Eq. 6.11) for four significant heights and their peaks.

The peaks are found by maximising S(w) numerically on the plotted grid (then refined by a bounded
scalar search), independently of the closed form w_peak = 0.4 sqrt(g / Hs) that the Dataset also
holds. The thesis prints 125.2, 39.6, 12.5 and 3.96 rad/s, truncations of 125.28, 39.62, 12.53, 3.962:
each is compared to one unit of its last printed digit.
"""

from __future__ import annotations

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure
from scipy import optimize

from rigdyn.config import Config
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register
from rigdyn.waves import PiersonMoskowitz

# Hs [m] -> (printed peak [rad/s], one unit of its last digit [rad/s]); the thesis truncates.
THESIS_PEAKS = {1e-4: (125.2, 0.1), 1e-3: (39.6, 0.1), 1e-2: (12.5, 0.1), 1e-1: (3.96, 0.01)}


class SpectraConfig(Config):
    """Fig. 6.11 setup (SI units)."""

    significant_heights_m: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (1e-4, 1e-3, 1e-2, 1e-1), min_length=1)  # significant heights Hs of the Pierson-Moskowitz spectra
    omega_min_rad_s: pydantic.PositiveFloat = 1.0  # lowest frequency of the spectra
    omega_max_rad_s: pydantic.PositiveFloat = 1000.0  # highest frequency of the spectra
    points: int = pydantic.Field(2000, ge=10, le=1_000_000)  # log-spaced frequencies of the spectra
    g_m_s2: pydantic.PositiveFloat = 9.81  # gravitational acceleration g [m/s^2]

    @pydantic.model_validator(mode="after")
    def _a_band(self):
        self.require_order("omega_min_rad_s", "omega_max_rad_s", strict=True, unit="rad/s")
        return self


def hs_label(hs: float) -> str:
    """Short text of a height for quantity names: 1e-4, 2.5e-3."""
    return np.format_float_scientific(hs, trim="-", exp_digits=1)


def numerical_peak(spectrum: PiersonMoskowitz, omega: np.ndarray) -> float:
    """Frequency [rad/s] maximising S: the best grid point, refined between its neighbours."""
    k = int(np.argmax(spectrum.density(omega)))
    low, high = omega[max(k - 1, 0)], omega[min(k + 1, omega.size - 1)]
    found = optimize.minimize_scalar(lambda w: -np.log(float(spectrum.density(w))), bounds=(low, high),
                                     method="bounded", options={"xatol": 1e-12 * omega[k]})
    return float(found.x)


@register
class WaveSpectra:
    id = "fig6.11"
    title = "Pierson-Moskowitz wave spectra for Hs = 1e-4 ... 1e-1 m and their peak frequencies"
    Config = SpectraConfig

    def quick_config(self) -> SpectraConfig:
        return SpectraConfig(points=400)

    def run(self, config: SpectraConfig, *, workers: int) -> xr.Dataset:
        omega = np.geomspace(config.omega_min_rad_s, config.omega_max_rad_s, config.points)
        spectra = [PiersonMoskowitz(hs, config.g_m_s2) for hs in config.significant_heights_m]
        density = np.array([s.density(omega) for s in spectra])
        peaks = [numerical_peak(s, omega) for s in spectra]
        ds = xr.Dataset(
            {"spectral_density": (("significant_height", "omega"), density,
                                  {"units": "m^2 s/rad", "long_name": "PM spectral density S(w)"}),
             "peak_frequency": ("significant_height", peaks,
                                {"units": "rad/s", "long_name": "frequency of max S, numerical"}),
             "peak_density": ("significant_height", [float(s.density(w)) for s, w in zip(spectra, peaks)],
                              {"units": "m^2 s/rad", "long_name": "S at the numerical peak"}),
             "analytic_peak_frequency": ("significant_height", [s.peak_frequency for s in spectra],
                                         {"units": "rad/s", "long_name": "0.4 sqrt(g/Hs)"}),
             "variance": ("significant_height", [s.m0 for s in spectra],
                          {"units": "m^2", "long_name": "elevation variance m0"})},
            coords={"significant_height": ("significant_height", list(config.significant_heights_m),
                                           {"units": "m", "long_name": "significant wave height Hs"}),
                    "omega": ("omega", omega, {"units": "rad/s", "long_name": "angular frequency"})},
            attrs=provenance(config))
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        out: dict[str, Quantity] = {}
        peaks = ds["peak_frequency"].values
        closed = ds["analytic_peak_frequency"].values
        for hs, peak, analytic in zip(ds["significant_height"].values, peaks, closed):
            name = f"peak_frequency_hs_{hs_label(hs)}_rad_s"
            printed = next((v for h, v in THESIS_PEAKS.items() if np.isclose(h, hs, rtol=1e-12)), None)
            if printed is not None:
                out[name] = Quantity(printed[0], peak, "rad/s", printed[1], basis="derived",
                                     claim="the maximum of Eq. 6.11 at this Hs",
                                     tolerance_reason="one unit of the last printed digit: the thesis truncates")
            else:
                out[name] = Quantity(None, peak, "rad/s", None, claim=f"w_peak = 0.4 sqrt(g/Hs) = "
                                     f"{analytic:.6g} rad/s", ok=abs(peak / analytic - 1) < 1e-6)
        gap = np.max(np.abs(peaks / closed - 1))
        out["peak_numerical_vs_closed_form_relative"] = Quantity(
            None, gap, "1", None, claim="the numerical maximum of Eq. 6.11 is the closed form "
            "(0.8 B)^(1/4) = 0.4 sqrt(g/Hs) to 1e-6", ok=gap < 1e-6)
        order = np.argsort(ds["significant_height"].values)
        falling = bool(np.all(np.diff(peaks[order]) < 0))
        heights = ds["significant_height"].values
        slope = np.polyfit(np.log(heights), np.log(peaks), 1)[0] if peaks.size > 1 else 0.0
        out["peak_frequency_log_slope"] = Quantity(
            None, slope, "1", None, claim="w_peak decreases as Hs increases (Fig. 6.11): slope of "
            "log w_peak against log Hs < 0", ok=falling and peaks.size > 1)
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        fig = Figure(figsize=(6, 4))
        ax = fig.subplots()
        omega = ds["omega"].values
        for hs, s, peak, top in zip(ds["significant_height"].values, ds["spectral_density"].values,
                                    ds["peak_frequency"].values, ds["peak_density"].values):
            line, = ax.loglog(omega, np.where(s > 1e-30, s, np.nan), label=f"Hs = {hs_label(hs)} m")
            ax.plot(peak, top, "o", color=line.get_color())
            ax.annotate(f"{peak:.4g}", (peak, top), textcoords="offset points", xytext=(4, 4), fontsize=8)
        ax.set(xlabel="w [rad/s]", ylabel="S(w) [m^2 s/rad]", ylim=(1e-30, 10))
        ax.set_title(setup_of(self, ds).title("Fig. 6.11", "Pierson-Moskowitz spectra, peaks in rad/s"), fontsize=10)
        ax.legend(fontsize=8)
        fig.tight_layout()
        return fig
