"""Shinozuka synthesis: amplitudes, seeded phases, sampling statistics, derivatives, periodogram."""

import numba
import numpy as np
import pytest
from scipy import stats

from rigdyn.core.random import member_keys
from rigdyn.errors import ConfigError
from rigdyn.waves import (
    PiersonMoskowitz,
    WaveComponents,
    component_phase,
    elevation,
    equal_energy,
    periodogram_peak,
    random_phases,
    record_times,
    synthesise,
    table_6_1_wave,
    wave_components,
)


@pytest.fixture(scope="module")
def check_case():
    pm = PiersonMoskowitz(0.95)
    return pm, equal_energy(pm, 5, 5.0)


def test_thesis_amplitudes_of_the_check_case(check_case):
    wave = wave_components(*check_case)
    np.testing.assert_allclose(wave.amplitude, [0.3831, 0.1480, 0.1378, 0.1237, 0.0388], atol=5e-5)
    assert wave.attrs["realised_to_nominal_hs"] == pytest.approx(wave.significant_height / 0.95)
    assert wave.attrs["realised_to_nominal_hs"] > 1.3  # the upper-edge rule over-weights band 1


@pytest.mark.parametrize("r, cutoff, ratio", [(10, 60.0, 1.284), (15, 150.0, 1.236), (30, 500.0, 1.162)])
def test_realised_height_ratio_of_the_table_6_1_frequencies(r, cutoff, ratio):
    # The spec's ratios are relative to the spectrum's own 4 sqrt(m0) = 1.0063 Hs.
    rig = table_6_1_wave(0.1, cutoff, r)
    assert rig.components.attrs["realised_to_spectral_hs"] == pytest.approx(ratio, abs=5e-4)


def test_band_energy_rule_preserves_the_energy_below_cutoff(check_case):
    pm, bands = check_case
    wave = wave_components(pm, bands, amplitude_rule="band_energy")
    assert wave.variance == pytest.approx(float(pm.cumulative(5.0)), rel=1e-13)
    np.testing.assert_allclose(wave.amplitude, wave.amplitude[0], rtol=1e-12)  # equal-energy bands
    midpoint = wave_components(pm, bands, amplitude_rule="midpoint")
    assert midpoint.amplitude[0] < wave.amplitude[0] < wave_components(pm, bands).amplitude[0]


def test_same_seed_same_wave_and_realisations_do_not_depend_on_the_batch(check_case):
    wave = wave_components(*check_case)
    t = record_times(10.0, 0.1)
    a = synthesise(wave, t, seed=42, realisations=8)
    b = synthesise(wave, t, seed=42, realisations=8)
    np.testing.assert_array_equal(a["elevation"].values, b["elevation"].values)
    only_5 = synthesise(wave, t, seed=42, realisations=[5])
    np.testing.assert_array_equal(only_5["elevation"].values[0], a["elevation"].values[5])
    other = synthesise(wave, t, seed=43, realisations=8)
    assert not np.any(other["phase"].values == a["phase"].values)


def test_compiled_phase_draw_equals_the_python_one():
    @numba.njit
    def phases_in_a_loop(keys, r, out):
        for i in range(keys.shape[0]):
            for k in range(r):
                out[i, k] = component_phase(keys[i], k)

    keys = member_keys(7, np.array([0, 3, 11]))
    out = np.empty((3, 6))
    phases_in_a_loop(keys, 6, out)
    np.testing.assert_array_equal(out, random_phases(7, [0, 3, 11], 6))


def test_phases_are_uniform_on_0_2pi():
    phases = random_phases(3, 20_000, 4)
    assert phases.min() >= 0 and phases.max() < 2 * np.pi
    for column in phases.T:  # each component: KS against U[0, 2 pi)
        assert stats.kstest(column / (2 * np.pi), "uniform").pvalue > 1e-3
    # components of one realisation are uncorrelated
    assert np.max(np.abs(np.corrcoef(phases.T) - np.eye(4))) < 4 / np.sqrt(20_000)


@pytest.mark.parametrize("rule", ["upper_edge", "band_energy"])
def test_ensemble_variance_matches_the_discrete_spectrum(check_case, rule):
    wave = wave_components(*check_case, amplitude_rule=rule)
    n = 40_000
    y = elevation(wave, random_phases(11, n, wave.components), [0.0, 37.3])
    sigma2 = wave.variance
    # Var of the sample variance: (mu4 - sigma^4)/n, mu4 = 3 sigma^4 - 3/8 sum a^4 (cos kurtosis)
    standard_error = np.sqrt((2 * sigma2**2 - 3 / 8 * np.sum(wave.amplitude**4)) / n)
    for column in y.T:
        assert abs(np.var(column, ddof=1) - sigma2) < 3 * standard_error
        assert abs(np.mean(column)) < 3 * np.sqrt(sigma2 / n)
    # a wrong phase range (only [0, pi)) would be detected: its variance differs by many errors
    biased = elevation(wave, random_phases(11, n, wave.components) / 2, [37.3])[:, 0]
    assert abs(np.var(biased) - sigma2) > 10 * standard_error


def test_derivatives_match_finite_differences(check_case):
    wave = wave_components(*check_case)
    phases = random_phases(1, 1, wave.components)[0]
    h = 1e-4
    t = np.linspace(0, 20, 41)
    y = [elevation(wave, phases, t + s * h) for s in (-1, 0, 1)]
    dy = elevation(wave, phases, t, derivative=1)
    d2y = elevation(wave, phases, t, derivative=2)
    scale = np.sum(wave.amplitude * wave.frequency**3)
    np.testing.assert_allclose((y[2] - y[0]) / (2 * h), dy, atol=scale * h**2)
    np.testing.assert_allclose((y[2] - 2 * y[1] + y[0]) / h**2, d2y, atol=1e-6)
    ds = synthesise(wave, t, seed=1)
    assert ds["elevation_acceleration"].attrs["units"] == "m/s^2"
    assert ds["time"].attrs["units"] == "s"


@pytest.mark.parametrize("endpoint, expected", [(True, 2 * np.pi * 19 / 100.01), (False, 2 * np.pi * 0.19)])
def test_periodogram_peak_is_the_bin_of_w1_whatever_the_phases(check_case, endpoint, expected):
    wave = wave_components(*check_case)
    t = record_times(100.0, 0.01, include_endpoint=endpoint)
    records = elevation(wave, random_phases(5, 30, wave.components), t)
    peaks = np.array([periodogram_peak(t, y) for y in records])
    np.testing.assert_allclose(peaks, expected, rtol=1e-12)


def test_bad_input():
    with pytest.raises(ConfigError):
        WaveComponents(np.ones(3), np.ones(2))
    with pytest.raises(ConfigError):
        random_phases(0, 0, 3)
    with pytest.raises(ConfigError):
        elevation(WaveComponents(np.ones(2), np.ones(2)), np.zeros(3), [0.0])
    with pytest.raises(ConfigError):
        record_times(1.0, 0.0)
