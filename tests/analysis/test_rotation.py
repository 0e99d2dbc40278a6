"""Rotation numbers on signals with a known answer, and the rotation / oscillation classifier on
stroboscopic sequences built by hand."""

import math

import numpy as np
import pytest

from rigdyn.analysis.rotation import Motion, classify_motion, motion_features, rotation_number, running_rotation_number
from rigdyn.errors import ConfigError

TWO_PI = 2 * math.pi


def test_rotation_number_of_known_signals():
    t = np.linspace(0.0, 10.0, 2001)
    omega = 3.0
    wobble = 0.4 * np.sin(7.0 * t)
    assert rotation_number(t, omega * t + wobble, omega) == pytest.approx(1.0, abs=0.4 / 30 + 1e-12)
    assert rotation_number(t, -0.5 * omega * t, omega) == pytest.approx(-0.5)
    assert rotation_number(t, -0.5 * omega * t, omega, absolute=True) == pytest.approx(0.5)
    assert rotation_number(t, np.sin(t), omega, t_start=2.0) == pytest.approx((math.sin(10) - math.sin(2)) / 24)
    both = rotation_number(t, np.column_stack([omega * t, -omega * t]), omega)
    assert np.allclose(both, [1.0, -1.0])


def test_running_rotation_number_tends_to_the_rate():
    t = np.linspace(0.0, 100.0, 10001)
    r = running_rotation_number(t, 2.0 * t + 1.5 * np.sin(t), 2.0)
    assert np.isnan(r[0])
    assert r[-1] == pytest.approx(1.0, abs=1.5 / 200)
    assert abs(r[-1] - 1) < abs(r[100] - 1)


def _strobe(theta, omega):
    return motion_features(np.asarray(theta)[:, None], np.asarray(omega)[:, None], natural_frequency=6.0)


def test_classifier_on_hand_built_sequences():
    k = np.arange(17)
    cases = {
        Motion.ANTICLOCKWISE: (0.3 + TWO_PI * k, 10 + 0 * k),
        Motion.CLOCKWISE: (-0.3 - TWO_PI * k, -10 + 0 * k),
        Motion.PERIOD_2_OSCILLATION: (0.05 * (-1.0) ** k, 5.0 * (-1.0) ** k),
        Motion.REST: (0.01 * 0.9 ** k, 0.0 * k),
        Motion.UNCLASSIFIED: (np.random.default_rng(3).uniform(-3, 3, 17), np.random.default_rng(4).uniform(-9, 9, 17)),
    }
    for expected, (theta, omega) in cases.items():
        assert classify_motion(_strobe(theta, omega))[0] == expected, expected.name


def test_growing_small_motion_is_not_rest():
    k = np.arange(17)
    grows = _strobe(0.001 * 1.15 ** k * (-1.0) ** k, 0.0 * k)
    assert classify_motion(grows)[0] != Motion.REST


def test_one_slip_spoils_a_rotation():
    k = np.arange(17)
    theta = 0.3 + TWO_PI * k
    theta[9:] -= TWO_PI  # one period without a revolution
    assert classify_motion(_strobe(theta, 10 + 0 * k))[0] == Motion.UNCLASSIFIED


def test_bad_input():
    with pytest.raises(ConfigError):
        motion_features(np.zeros((3, 2)), np.zeros((3, 2)), 6.0)
    with pytest.raises(ConfigError):
        classify_motion(np.zeros((2, 3)))
    with pytest.raises(ConfigError):
        rotation_number([0.0, 1.0], [0.0, 1.0], -1.0)
