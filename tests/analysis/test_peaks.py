"""Peaks, valleys and ranges of signals whose extrema are known in closed form."""

import numpy as np
import pytest

from rigdyn.analysis import find_peaks, find_valleys, value_range
from rigdyn.errors import ConfigError

T = np.linspace(0.0, 5.0, 5001)  # s, step 1 ms
DECAY = 0.3  # 1/s


def damped():
    """exp(-0.3 t) sin(2 pi t): extrema at t = (k/2 + 1/4) s - atan(0.3/(2 pi))/(2 pi) s."""
    return np.exp(-DECAY * T) * np.sin(2 * np.pi * T)


def extremum_times(first):
    shift = np.arctan(DECAY / (2 * np.pi)) / (2 * np.pi)
    return np.arange(first, 5.0, 1.0) - shift


def test_prominence_separates_the_cycles_from_a_ripple():
    x = np.sin(2 * np.pi * T) + 0.05 * np.sin(2 * np.pi * 13 * T)
    assert find_peaks(T, x).index.size > 5
    peaks = find_peaks(T, x, prominence=0.5)
    valleys = find_valleys(T, x, prominence=0.5)
    # 13 cycles of ripple per cycle put a ripple crest on every crest: extrema of +-1.05 at
    # t = k + 1/4 and k + 3/4 s, where both slopes vanish.
    np.testing.assert_allclose(peaks.time, np.arange(0.25, 5.0, 1.0), atol=1e-9)
    np.testing.assert_allclose(valleys.time, np.arange(0.75, 5.0, 1.0), atol=1e-9)
    np.testing.assert_allclose(peaks.value, 1.05)
    np.testing.assert_allclose(valleys.value, -1.05)
    # The first peak's higher base is the record's start (x = 0), the last valley's its end.
    np.testing.assert_allclose(peaks.prominence, [1.05, 2.1, 2.1, 2.1, 2.1])
    np.testing.assert_allclose(valleys.prominence, [2.1, 2.1, 2.1, 2.1, 1.05])
    np.testing.assert_array_equal(peaks.time, T[peaks.index])


def test_damped_oscillation_peaks_and_height():
    peaks = find_peaks(T, damped())
    valleys = find_valleys(T, damped())
    np.testing.assert_allclose(peaks.time, extremum_times(0.25), atol=1e-3)
    np.testing.assert_allclose(valleys.time, extremum_times(0.75), atol=1e-3)
    at_peaks = extremum_times(0.25)
    envelope = np.exp(-DECAY * at_peaks) * np.cos(np.arctan(DECAY / (2 * np.pi)))
    np.testing.assert_allclose(peaks.value, envelope, rtol=1e-4)  # grid 1 ms off the extremum
    # Peak values 0.93, 0.69, 0.51, ...; valley values -0.80, -0.59, ...
    assert find_peaks(T, damped(), height=0.6).index.size == 2
    assert find_valleys(T, damped(), height=-0.7).index.size == 1


def test_distance_keeps_the_larger_of_close_peaks():
    # Peaks 1 s apart with decreasing height; 1.5 s apart keeps the 1st, 3rd and 5th.
    peaks = find_peaks(T, damped(), distance=1.5)
    np.testing.assert_allclose(peaks.time, extremum_times(0.25)[::2], atol=1e-3)
    assert find_peaks(T, damped(), distance=1.0).index.size == 5


def test_value_range_over_a_window():
    x = np.sin(2 * np.pi * T)
    whole = value_range(T, x)
    assert (whole.minimum, whole.maximum, whole.peak_to_peak) == pytest.approx((-1.0, 1.0, 2.0))
    first_half_cycle = value_range(T, x, 0.0, 0.5)
    assert first_half_cycle.minimum == pytest.approx(0.0, abs=1e-12)
    assert first_half_cycle.peak_to_peak == pytest.approx(1.0)
    both = value_range(T, np.column_stack([x, 3.0 * np.cos(2 * np.pi * T)]), 0.0, 0.25)
    np.testing.assert_allclose(both.minimum, [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(both.peak_to_peak, [1.0, 3.0])


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: find_peaks(T[::-1], damped()), "t"),
        (lambda: find_peaks(T, damped()[:-1]), "x"),
        (lambda: find_peaks(T, np.column_stack([T, T])), "x"),
        (lambda: find_peaks(T, damped(), prominence=-1.0), "prominence"),
        (lambda: find_peaks(T, damped(), distance=0.0), "distance"),
        (lambda: find_peaks(T**2, damped(), distance=1.0), "t"),  # distance needs uniform steps
        (lambda: value_range(T, damped(), 2.0, 1.0), "t_end"),
        (lambda: value_range(T, damped(), 6.0, 7.0), "t_start, t_end"),
    ],
)
def test_rejects_bad_input(call, field):
    with pytest.raises(ConfigError) as error:
        call()
    assert error.value.field == field
