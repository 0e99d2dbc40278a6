"""Rotation numbers (Eq. 6.16) on states with a known answer."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from rigdyn.errors import ConfigError
from rigdyn.pendulum.predictive import run_wave_pendulums
from rigdyn.pendulum.waves import rotation_number, running_rotation_number
from rigdyn.waves import ScaledWave, WaveComponents


def test_uniform_rotation_at_the_peak_rate_has_r_one_in_both_senses():
    tau = np.linspace(0.0, 600.0, 601)
    for sense in (1.0, -1.0):
        theta = 0.3 + sense * 2.0 * tau  # one revolution per wave period 2 pi / nu_peak
        assert rotation_number(theta[0], theta[-1], 600.0) == pytest.approx(1.0)
        running = running_rotation_number(tau, theta)
        assert np.isnan(running[0]) and np.allclose(running[1:], 1.0)
    assert rotation_number(0.0, 3.0, 1.5) == pytest.approx(1.0)  # |dtheta| / (2 dtau)
    with pytest.raises(ConfigError):
        rotation_number(0.0, 1.0, 0.0)


def silent_wave():
    """A wave of zero height: the free pendulum theta'' + gamma theta' + sin theta = 0."""
    components = WaveComponents(np.zeros(2), np.array([2.0, 3.0]), "1", "1")
    return ScaledWave(components, math.sqrt(9.81 / 0.271), 0.271, 1.0, 1.0, 1.0)


def test_free_rotation_r_matches_the_quadrature_period():
    """Undamped, unforced, rotating over the top: R = (2 pi / T) / nu_peak with T from the energy integral."""
    speed = 2.5  # theta' at theta = 0 [1]: energy above the separatrix (2)
    period, _ = quad(lambda th: 1.0 / math.sqrt(speed**2 - 2.0 * (1.0 - math.cos(th))), 0.0, 2 * math.pi)
    runs = run_wave_pendulums(silent_wave(), np.zeros((1, 2)), [[0.0, speed]], gamma=0.0, variants=(0,))
    expected = 2 * math.pi / period / 2.0
    # the run ends inside a revolution: |R - expected| <= 2 pi / (2 tau2)
    assert runs.rotation[0, 0] == pytest.approx(expected, abs=2 * math.pi / (2 * runs.duration_tau))
    # and the angle itself: whole revolutions, then the angle phi reached in the remaining time
    full, rest = divmod(runs.duration_tau, period)
    phi = brentq(lambda a: quad(lambda th: 1.0 / math.sqrt(speed**2 - 2.0 * (1.0 - math.cos(th))), 0.0, a)[0] - rest,
                 0.0, 2 * math.pi)
    assert runs.theta_end[0, 0] == pytest.approx(2 * math.pi * full + phi, abs=1e-6)


def test_rest_stays_at_rest_and_the_controller_stays_off():
    from rigdyn.waves import table_6_1

    wave = table_6_1()["f"].wave()
    runs = run_wave_pendulums(wave, np.zeros((1, 10)), [[0.0, 0.0]], duration_s=20.0)
    assert np.array_equal(runs.rotation, [[0.0, 0.0]])  # sin(0) = 0: the wave cannot lift it
    assert runs.pushes[0] == 0 and runs.effort[0] == 0.0  # sgn(theta') = 0: no push
