"""Spectra checked against sinusoids and white noise of known amplitude, frequency and variance."""

import numpy as np
import pytest

from rigdyn.analysis import (
    amplitude_spectrum,
    dominant_frequency,
    power_spectral_density,
    sample_interval,
)
from rigdyn.errors import ConfigError

FS = 200.0  # Hz


def times(n, fs=FS):
    return np.arange(n) / fs


@pytest.mark.parametrize("n", [2000, 1999])
@pytest.mark.parametrize("window", ["hann", "rectangular"])
def test_sinusoid_on_a_bin_reads_its_amplitude(n, window):
    t = times(n)
    bin_spacing = FS / n
    f = 123 * bin_spacing
    spectrum = amplitude_spectrum(t, 1.7 + 2.5 * np.sin(2 * np.pi * f * t + 0.4), window=window)
    assert spectrum.frequency.size == n // 2 + 1
    np.testing.assert_allclose(np.diff(spectrum.frequency), bin_spacing, rtol=1e-12)
    k = int(np.argmax(spectrum.amplitude))
    assert k == 123
    assert spectrum.amplitude[k] == pytest.approx(2.5, rel=1e-9)
    assert spectrum.amplitude[0] == pytest.approx(0.0, abs=1e-9)  # the mean is removed
    far = np.abs(np.arange(spectrum.amplitude.size) - k) > 2
    assert np.max(spectrum.amplitude[far]) < 1e-9  # no leakage from a tone on a bin


def test_sinusoid_at_the_nyquist_frequency():
    t = times(64)
    spectrum = amplitude_spectrum(t, 0.8 * np.cos(np.pi * FS * t), window="rectangular")
    assert spectrum.frequency[-1] == FS / 2
    assert spectrum.amplitude[-1] == pytest.approx(0.8, rel=1e-12)


@pytest.mark.parametrize("offset", [0.1, 0.25, 0.4, 0.5])
def test_off_bin_frequency_is_recovered_to_a_fraction_of_a_bin(offset):
    n = 4000  # 20 s: 246 cycles of the tone below
    t = times(n)
    bin_spacing = FS / n
    f = (246 + offset) * bin_spacing
    estimate = dominant_frequency(t, 3.0 * np.cos(2 * np.pi * f * t + 1.1) + 0.5)
    assert abs(estimate - f) / f < 1e-4  # requirement: better than 1e-3
    # The nearest bin is off by offset * bin_spacing (>= 0.1 bin); interpolation by < 0.02 bin.
    assert abs(estimate - f) < 0.02 * bin_spacing


def test_band_selects_the_smaller_of_two_tones():
    t = times(4000)
    x = 2.0 * np.sin(2 * np.pi * 5.3 * t) + 0.3 * np.sin(2 * np.pi * 41.7 * t)
    assert dominant_frequency(t, x) == pytest.approx(5.3, rel=1e-3)
    assert dominant_frequency(t, x, band=(20.0, 60.0)) == pytest.approx(41.7, rel=1e-3)


def test_white_noise_density_integrates_to_its_variance():
    rng = np.random.default_rng(np.random.SeedSequence(11))
    sigma = 0.7
    t = times(2**15)
    x = 4.0 + sigma * rng.standard_normal(t.size)
    for method in ("welch", "periodogram"):
        psd = power_spectral_density(t, x, method=method)
        df = psd.frequency[1] - psd.frequency[0]
        assert np.sum(psd.density) * df == pytest.approx(sigma**2, rel=0.03)
    welch = power_spectral_density(t, x, segment_duration=2.0)
    assert welch.frequency[1] == pytest.approx(0.5)  # 1 / segment duration
    # One-sided level of white noise: 2 sigma^2 / fs.
    assert np.median(welch.density[1:-1]) == pytest.approx(2 * sigma**2 / FS, rel=0.1)


def test_sinusoid_power_is_half_its_squared_amplitude():
    t = times(4000)
    amplitude, f = 1.5, 12.25
    psd = power_spectral_density(t, amplitude * np.sin(2 * np.pi * f * t), method="periodogram")
    df = psd.frequency[1] - psd.frequency[0]
    assert np.sum(psd.density) * df == pytest.approx(amplitude**2 / 2, rel=1e-3)
    assert psd.frequency[np.argmax(psd.density)] == pytest.approx(f)


def test_sample_interval():
    assert sample_interval(np.linspace(0.0, 1.0, 101)) == pytest.approx(0.01, rel=1e-12)
    with pytest.raises(ConfigError, match="uniformly"):
        sample_interval([0.0, 0.1, 0.2, 0.31])


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda t, x: amplitude_spectrum(t**1.01, x), "t"),
        (lambda t, x: amplitude_spectrum(t, x[:-1]), "x"),
        (lambda t, x: amplitude_spectrum(t, x, window="flattop"), "window"),
        (lambda t, x: dominant_frequency(t, np.ones_like(x)), "x"),
        (lambda t, x: dominant_frequency(t, x, band=(5.0, 1.0)), "band"),
        (lambda t, x: dominant_frequency(t, x, band=(10.01, 10.02)), "band"),
        (lambda t, x: power_spectral_density(t, x, method="burg"), "method"),
        (lambda t, x: power_spectral_density(t, x, segment_duration=100.0), "segment_duration"),
        (lambda t, x: power_spectral_density(t, x, method="periodogram", segment_duration=1.0),
         "segment_duration"),
    ],
)
def test_rejects_bad_input(call, field):
    t = times(400)
    with pytest.raises(ConfigError) as error:
        call(t, np.sin(2 * np.pi * 7 * t))
    assert error.value.field == field
