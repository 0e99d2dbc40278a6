"""First order plus dead time: the response against scipy's integrator, and the fit on known actuators."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.errors import ConfigError
from rigdyn.identify.dead_time import fit_dead_time, fopdt_response

L, TAU, K, B = 0.4, 0.1, 0.8008, 0.4077  # the thesis' 0.40 s delay; gain and offset from the Eq. 4.11 maps


def command(t):
    """Piecewise linear (exactly what the fit assumes between samples), varying, 0-12 %."""
    knots = np.array([-1.0, 0.0, 1.5, 1.6, 4.0, 4.1, 6.0, 7.5, 9.0, 9.05, 12.0, 20.0])
    values = np.array([6.0, 6.0, 6.0, 11.0, 11.0, 2.0, 2.0, 8.0, 8.0, 4.0, 10.0, 10.0])
    return np.interp(t, knots, values)


def integrated(t, y0):
    sol = solve_ivp(lambda s, y: [(K * command(s - L) + B - y[0]) / TAU], (t[0], t[-1]), [y0], t_eval=t,
                    method="DOP853", rtol=1e-12, atol=1e-12, max_step=0.01)
    return sol.y[0]


def test_response_is_exact_for_a_piecewise_linear_command():
    t = np.arange(0.0, 12.0, 0.01)
    reference = integrated(t, 3.0)
    # the command sampled at its knots and on a grid of its own: linear between samples is then exact
    tc = np.arange(-1.0, 20.0, 0.05)
    tc = np.union1d(tc, [0.0, 1.5, 1.6, 4.0, 4.1, 6.0, 7.5, 9.0, 9.05, 12.0])
    y = fopdt_response(t, tc, command(tc), L, TAU, K, B, 3.0)
    assert np.max(np.abs(y - reference)) < 1e-8


def test_noise_free_response_gives_the_parameters():
    t = np.arange(0.0, 12.0, 0.01)
    tc = np.union1d(np.arange(-1.0, 20.0, 0.05), [1.5, 1.6, 4.0, 4.1, 9.05])
    y = integrated(t, 3.0)
    fit = fit_dead_time(t, y, tc, command(tc), max_dead_time=1.0)
    assert fit.success
    assert fit.values[:3] == pytest.approx([L, TAU, K], rel=1e-6)
    assert fit["offset"] == pytest.approx(B, rel=1e-5)


@pytest.mark.parametrize("noise", [0.05, 0.2])
def test_noisy_response_is_recovered_within_three_standard_errors(noise):
    t = np.arange(0.0, 12.0, 0.01)
    tc = np.union1d(np.arange(-1.0, 20.0, 0.05), [1.5, 1.6, 4.0, 4.1, 9.05])
    y = integrated(t, 3.0) + np.random.default_rng(4).normal(0.0, noise, t.size)
    fit = fit_dead_time(t, y, tc, command(tc), max_dead_time=1.0)
    for name, truth in (("dead_time_s", L), ("time_constant_s", TAU), ("gain", K), ("offset", B)):
        assert abs(fit[name] - truth) <= 3 * fit.error(name), name
    assert fit.error("dead_time_s") < 0.01  # informative: the 0.4 s is pinned to better than 10 ms


def test_bad_records_are_refused():
    t = np.arange(0.0, 10.0, 0.01)
    with pytest.raises(ConfigError, match="a command that moves"):
        fit_dead_time(t, np.ones_like(t), t, np.full(t.size, 5.0))
    uneven = np.sort(np.random.default_rng(0).uniform(0, 10, 500))
    with pytest.raises(ConfigError, match="uniformly spaced"):
        fit_dead_time(uneven, np.ones_like(uneven), uneven, uneven)
    with pytest.raises(ConfigError, match="max-dead-time"):
        fit_dead_time(t, np.ones_like(t), t, t, max_dead_time=20.0)
