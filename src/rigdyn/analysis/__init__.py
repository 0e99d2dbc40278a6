"""Analysis building blocks shared by every rig: Poincaré sampling, periodicity, spectra, peaks,
Monte-Carlo statistics and the characteristic roots of linear delay equations. Inputs and outputs are SI (s, Hz, rad) or in the unit of the signal given.
"""

from rigdyn.lazy import lazy_attributes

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


__getattr__, __dir__ = lazy_attributes(__name__, _PUBLIC)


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
