"""Scaling a wave to the rig: peak at 2 w_n, height normalised to p, Table 6.1 cut-offs."""

import math

import numpy as np
import pytest

from rigdyn.errors import ConfigError
from rigdyn.waves import (
    PiersonMoskowitz,
    elevation,
    equal_energy,
    natural_frequency,
    random_phases,
    scale_to_rig,
    table_6_1,
    table_6_1_wave,
    wave_components,
)

WN = math.sqrt(9.81 / 0.271)


@pytest.fixture(scope="module")
def full_scale():
    pm = PiersonMoskowitz(0.95)
    return pm, wave_components(pm, equal_energy(pm, 5, 5.0))


def test_natural_frequency_of_the_rig():
    assert natural_frequency() == pytest.approx(6.0166, abs=5e-5)


def test_dominant_component_lands_at_twice_the_natural_frequency(full_scale):
    pm, wave = full_scale
    rig = scale_to_rig(wave, forcing_amplitude=0.2)
    assert rig.components.frequency[0] == pytest.approx(2.0, rel=1e-14)  # nu_1 = 2 on tau
    assert rig.rig_components.frequency[0] == pytest.approx(2 * WN, rel=1e-14)
    np.testing.assert_allclose(rig.components.frequency / rig.components.frequency[0],
                               wave.frequency / wave.frequency[0], rtol=1e-14)  # one common factor
    assert rig.components.significant_height == pytest.approx(0.2, rel=1e-14)
    peak = scale_to_rig(wave, forcing_amplitude=0.2, spectrum=pm, frequency_target="analytic_peak")
    assert peak.frequency_factor * pm.peak_frequency == pytest.approx(2 * WN, rel=1e-14)


def test_height_rules(full_scale):
    pm, wave = full_scale
    spectral = scale_to_rig(wave, forcing_amplitude=0.3, spectrum=pm, height="spectral")
    assert spectral.height_factor**2 * pm.m0 * 16 == pytest.approx(0.3**2, rel=1e-12)
    nominal = scale_to_rig(wave, forcing_amplitude=0.3, spectrum=pm, height="nominal")
    assert nominal.height_factor == pytest.approx(0.3 / 0.95, rel=1e-14)


def test_scaled_wave_is_the_full_scale_wave_in_compressed_time(full_scale):
    _, wave = full_scale
    rig = scale_to_rig(wave, forcing_amplitude=0.5)
    phases = random_phases(4, 2, 5)
    tau = np.linspace(0, 50, 101)
    y = elevation(rig.components, phases, tau)
    full = elevation(wave, phases, rig.frequency_factor * tau / rig.natural_frequency)
    np.testing.assert_allclose(y, rig.height_factor * full, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("case, nu_r", [("a", 83.1), ("b", 24.9), ("c", 9.97), ("f", 9.97)])
def test_table_6_1_cut_offs_are_rig_frequencies(case, nu_r):
    row = table_6_1()[case]
    rig = row.wave()
    assert rig.components.components == row.components
    assert rig.components.frequency[0] == pytest.approx(2.0, rel=1e-12)
    assert rig.components.frequency[-1] == pytest.approx(row.cutoff_rad_s / WN, rel=1e-12)
    assert rig.components.frequency[-1] == pytest.approx(nu_r, abs=0.05)
    assert rig.components.significant_height == pytest.approx(row.p, rel=1e-13)
    other = row.wave(frequency_target="analytic_peak")
    assert other.components.frequency[-1] == pytest.approx(row.cutoff_rad_s / WN, rel=1e-12)


def test_table_6_1_rows():
    rows = table_6_1()
    assert list(rows) == list("abcdef")
    assert rows["d"].p == 0.1774 and rows["a"].components == 30 and rows["b"].cutoff_rad_s == 150.0


def test_bad_input(full_scale):
    _, wave = full_scale
    with pytest.raises(ConfigError):
        scale_to_rig(wave, forcing_amplitude=-1.0)
    with pytest.raises(ConfigError):
        scale_to_rig(wave, forcing_amplitude=1.0, frequency_target="analytic_peak")  # needs a spectrum
    with pytest.raises(ConfigError):
        table_6_1_wave(0.1, 10.0, 10)  # cut-off below 2 w_n
    with pytest.raises(ConfigError):
        table_6_1_wave(0.1, 60.0, 10, amplitude_rule="midpoint")  # w_1 is not dominant then
