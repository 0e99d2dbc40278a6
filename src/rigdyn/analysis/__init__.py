"""Analysis building blocks shared by every rig: Poincaré sampling, periodicity, spectra, peaks,
Monte-Carlo statistics and the characteristic roots of linear delay equations. Inputs and outputs are SI (s, Hz, rad) or in the unit of the signal given.
"""

from rigdyn.analysis.delay_roots import (
    LinearDelayEquation,
    characteristic_roots,
    rightmost_root,
    stability_crossing,
)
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
