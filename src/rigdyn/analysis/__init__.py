"""Analysis building blocks shared by every rig: Poincaré sampling, periodicity, spectra, peaks and
Monte-Carlo statistics. Inputs and outputs are SI (s, Hz, rad) or in the unit of the signal given.
"""

from rigdyn.analysis.peaks import Extrema, ValueRange, find_peaks, find_valleys, value_range
from rigdyn.analysis.periodicity import UNCLASSIFIED, Periodicity, classify_period
from rigdyn.analysis.poincare import section_crossings, stroboscopic
from rigdyn.analysis.spectral import (
    AmplitudeSpectrum,
    PowerSpectrum,
    amplitude_spectrum,
    dominant_frequency,
    power_spectral_density,
    sample_interval,
)
from rigdyn.analysis.statistics import (
    HistogramDensity,
    KernelDensity,
    MeanEstimate,
    ProportionEstimate,
    QuantileEstimate,
    histogram_density,
    kernel_density,
    mean_interval,
    proportion_interval,
    quantile_interval,
)

__all__ = [
    "UNCLASSIFIED",
    "AmplitudeSpectrum",
    "Extrema",
    "HistogramDensity",
    "KernelDensity",
    "MeanEstimate",
    "Periodicity",
    "PowerSpectrum",
    "ProportionEstimate",
    "QuantileEstimate",
    "ValueRange",
    "amplitude_spectrum",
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
    "sample_interval",
    "section_crossings",
    "stroboscopic",
    "value_range",
]
