"""Analysis building blocks shared by every rig: Poincaré sampling, periodicity, spectra, peaks,
Monte-Carlo statistics and the characteristic roots of linear delay equations. Inputs and outputs are SI (s, Hz, rad) or in the unit of the signal given.
"""

import importlib

# Where each public name lives; imported on first use, so that a process that needs one measure
# does not load scipy.stats and scipy.signal with the others.
_PUBLIC = {
    **dict.fromkeys([
        "LinearDelayEquation", "characteristic_roots", "rightmost_root", "stability_crossing"
    ], "rigdyn.analysis.delay_roots"),
    **dict.fromkeys([
        "Extrema", "ValueRange", "find_peaks", "find_valleys", "value_range"
    ], "rigdyn.analysis.peaks"),
    **dict.fromkeys([
        "UNCLASSIFIED", "Periodicity", "classify_period"
    ], "rigdyn.analysis.periodicity"),
    **dict.fromkeys([
        "section_crossings", "stroboscopic"
    ], "rigdyn.analysis.poincare"),
    **dict.fromkeys([
        "AmplitudeSpectrum", "PowerSpectrum", "amplitude_spectrum", "dominant_frequency",
        "power_spectral_density", "sample_interval"
    ], "rigdyn.analysis.spectral"),
    **dict.fromkeys([
        "HistogramDensity", "KernelDensity", "MeanEstimate", "ProportionEstimate", "QuantileEstimate",
        "histogram_density", "kernel_density", "mean_interval", "proportion_interval", "quantile_interval"
    ], "rigdyn.analysis.statistics"),
}


def __getattr__(name: str):
    if name not in _PUBLIC:
        raise AttributeError(f"module 'rigdyn.analysis' has no attribute {name!r}")
    value = getattr(importlib.import_module(_PUBLIC[name]), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))


__all__ = [
    "UNCLASSIFIED",
    "AmplitudeSpectrum",
    "Extrema",
    "HistogramDensity",
    "KernelDensity",
    "LinearDelayEquation",
    "MeanEstimate",
    "Periodicity",
    "PowerSpectrum",
    "ProportionEstimate",
    "QuantileEstimate",
    "ValueRange",
    "amplitude_spectrum",
    "characteristic_roots",
    "classify_period",
    "dominant_frequency",
    "find_peaks",
    "find_valleys",
    "histogram_density",
    "kernel_density",
    "mean_interval",
    "power_spectral_density",
    "proportion_interval",
    "quantile_interval",
    "rightmost_root",
    "sample_interval",
    "section_crossings",
    "stability_crossing",
    "stroboscopic",
    "value_range",
]
