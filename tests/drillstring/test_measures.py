"""Stick-slip measures on signals with known answers."""

import numpy as np
import pytest

from rigdyn.drillstring import measures
from rigdyn.errors import ConfigError


def test_stick_stats_of_a_square_wave():
    t = np.arange(0, 10.0, 0.01)
    stuck = (t % 2.0) < 0.5  # stuck 0.5 s of every 2 s
    s = measures.stick_stats(t, stuck, 0.0, 9.99)
    assert s.fraction == pytest.approx(0.25, abs=0.001)
    # the phase already under way at the window's start is not counted as starting there
    assert s.count == 4 and s.durations.size == 4 and np.allclose(s.durations, 0.5, atol=1e-9)


def test_frequency_range_and_severity_of_a_sinusoid():
    t = np.arange(0, 100.0, 0.01)
    w = 3.0 + 2.0 * np.sin(2 * np.pi * 0.49 * t)
    assert measures.bit_speed_frequency(t, w, 20.0) == pytest.approx(0.49, abs=1e-3)
    assert measures.severity_index(t, w) == pytest.approx(2.0 / 3.0, rel=1e-4)
    cycle = measures.limit_cycle(t, w, 80.0)
    assert cycle.amplitude == pytest.approx(2.0, rel=1e-4) and cycle.frequency == pytest.approx(0.49, abs=2e-3)


def test_vibration_reduction_and_settling_time():
    t = np.arange(0, 60.0, 0.001)
    ptp = np.where(t < 30, 3.0, 0.6)
    assert measures.vibration_reduction(t, 3 + ptp * np.sin(3 * t), (10, 30), (35, 60)) == pytest.approx(0.8, abs=1e-5)
    w = np.where(t < 30, 3 + 3 * np.sin(3 * t), 3 + 0.6 * np.exp(-(t - 30)))
    settle = measures.settling_time(t, w, 3.0, 30.0, band=0.02)
    assert settle == pytest.approx(np.log(0.6 / 0.06), abs=2e-3)  # 0.6 e^-t falls below 2 % of 3
    assert np.isnan(measures.settling_time(t[:32000], w[:32000], 3.0, 30.0))  # ends before it settles
    with pytest.raises(ConfigError):
        measures.reduction_from_amplitudes(0.0, 1.0)


def test_constant_amplitude_spread():
    t = np.arange(0, 50.0, 0.01)
    assert measures.cycle_amplitude_spread(t, np.sin(2 * np.pi * t / 2.0), 0, 50, 2.0) < 1e-3
    growing = (1 + 0.01 * t) * np.sin(2 * np.pi * t / 2.0)
    assert measures.cycle_amplitude_spread(t, growing, 0, 50, 2.0) > 0.2


def test_deviation_growth_is_the_exponential_rate_and_the_second_half_rms() -> None:
    from rigdyn.drillstring.measures import deviation_growth

    t = np.linspace(0.0, 100.0, 100_001)
    decaying = 0.02 * np.exp(-0.03 * t) * np.sin(3.0 * t)
    rate, rms = deviation_growth(t, decaying, 20.0, 100.0)
    assert rate == pytest.approx(-0.03, abs=2e-4)  # the sine's RMS over each half is amplitude / sqrt(2)
    second = (t >= 60.0) & (t <= 100.0)
    assert rms == pytest.approx(np.sqrt(np.mean(decaying[second] ** 2)), rel=1e-12)
    cycle = 0.5 * np.sin(3.0 * t)  # a limit cycle: no growth, its RMS
    rate, rms = deviation_growth(t, cycle, 20.0, 100.0)
    assert abs(rate) < 1e-3 and rms == pytest.approx(0.5 / np.sqrt(2), rel=5e-3)  # 40 s: not whole periods
