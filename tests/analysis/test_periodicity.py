"""Periodicity classification on sequences whose period is known by construction or by theory."""

import numpy as np
import pytest

from rigdyn.analysis import UNCLASSIFIED, classify_period
from rigdyn.errors import ConfigError


def logistic_orbit(r, n=64, transient=2000, x0=0.3):
    """Samples of the logistic map x -> r x (1 - x) after a transient."""
    x = x0
    for _ in range(transient):
        x = r * x * (1 - x)
    orbit = np.empty(n)
    for k in range(n):
        orbit[k] = x
        x = r * x * (1 - x)
    return orbit


def test_period_three_sequence_built_by_hand():
    cycle = np.array([[0.1, 2.0], [0.5, -1.0], [0.9, 3.0]])
    rng = np.random.default_rng(np.random.SeedSequence(3))
    samples = np.tile(cycle, (8, 1)) + 1e-9 * rng.standard_normal((24, 2))
    result = classify_period(samples)
    assert result.period == 3 and result.is_periodic
    assert result.residual <= 1 and result.residual == result.residuals[2]
    assert result.residuals[0] > 1 and result.residuals[1] > 1
    assert len(result.residuals) == 8


def test_constant_samples_are_period_one():
    result = classify_period(np.full(20, 0.42))
    assert result.period == 1 and result.residual == 0.0


@pytest.mark.parametrize(("r", "period"), [(3.2, 2), (3.5, 4), (3.9, UNCLASSIFIED)])
def test_logistic_map_periods(r, period):
    # Period doubling: stable 2-cycle for 3 < r < 3.449, 4-cycle up to 3.544; chaos at 3.9.
    result = classify_period(logistic_orbit(r), atol=1e-8)
    assert result.period == period
    assert result.is_periodic == (period != UNCLASSIFIED)


def test_unclassified_reports_the_best_residual():
    result = classify_period(logistic_orbit(3.9))
    assert result.period == UNCLASSIFIED
    assert result.residual == min(result.residuals) > 1


def test_a_period_above_max_period_is_unclassified():
    samples = np.tile(np.arange(5.0), 4)
    assert classify_period(samples, max_period=4).period == UNCLASSIFIED
    assert classify_period(samples, max_period=5).period == 5


def test_angles_are_compared_modulo_two_pi():
    k = np.arange(16)
    # A rotating pendulum: one turn per forcing period, same speed at every sample.
    rotation = np.column_stack([0.3 + 2 * np.pi * k, np.full(16, 1.5)])
    assert classify_period(rotation).period == UNCLASSIFIED
    assert classify_period(rotation, angles=[0]).period == 1
    # Samples on both sides of the cut at +-pi are the same angle.
    at_cut = np.where(k % 2 == 0, np.pi - 1e-9, -np.pi + 1e-9)
    assert classify_period(at_cut, angles=[0]).period == 1
    assert classify_period(at_cut).period == 2


def test_relative_tolerance_scales_with_the_sample_size():
    samples = 1e6 * np.array([1.0, 1.0 + 1e-7] * 8)
    assert classify_period(samples, atol=1e-9, rtol=0.0).period == 2
    assert classify_period(samples, atol=1e-9, rtol=1e-6).period == 1


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"atol": 0.0}, "atol"),
        ({"atol": -1e-6}, "atol"),
        ({"rtol": -1.0}, "rtol"),
        ({"max_period": 0}, "max_period"),
        ({"max_period": 2.5}, "max_period"),
        ({"max_period": 11}, "samples"),
        ({"angles": [2]}, "angles"),
    ],
)
def test_rejects_bad_input(kwargs, field):
    with pytest.raises(ConfigError) as error:
        classify_period(np.zeros((20, 2)), **kwargs)
    assert error.value.field == field


def test_rejects_non_finite_samples():
    with pytest.raises(ConfigError):
        classify_period(np.array([1.0, np.nan] * 10))
