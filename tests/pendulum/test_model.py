"""The pendulum model against an independent statement of Eq. 6.3 (scipy on the nondimensional form),
the closed-form forcing ramp, and its conversions."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.errors import ConfigError
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.pendulum.control import RotationControlParams, controlled_pendulum, loop_params
from rigdyn.pendulum.model import (FORCING, OMEGA, THETA, HarmonicForcing, PendulumParams, PendulumRigParams,
                                   forcing_profile, harmonic_forcing, harmonic_pendulum_history, initial_state,
                                   natural_frequency, nondimensional_rhs, pendulum_system, to_nondimensional)


def test_natural_frequency_of_the_rig():
    assert natural_frequency() == pytest.approx(6.0166, abs=5e-5)  # spec: w_n = 6.0166 rad/s


def test_conversions_round_trip():
    pendulum = PendulumParams().with_gamma(0.03)
    forcing = harmonic_forcing(0.2, frequency=2.0, pendulum=pendulum)
    nd = to_nondimensional(pendulum, forcing)
    assert nd.p == pytest.approx(0.2, rel=1e-12)
    assert nd.gamma == pytest.approx(0.03, rel=1e-12)
    assert nd.w == pytest.approx(2 * math.pi * 2.0 / pendulum.natural_frequency, rel=1e-12)
    again = harmonic_forcing(nd.p, w=nd.w, pendulum=pendulum)
    assert again.amplitude == pytest.approx(forcing.amplitude, rel=1e-12)
    assert again.frequency == pytest.approx(2.0, rel=1e-12)
    # p = A Omega^2 / g by hand: A = 0.2 * 9.81 / (4 pi)^2
    assert forcing.amplitude == pytest.approx(0.2 * 9.81 / (4 * math.pi) ** 2, rel=1e-12)


def test_si_model_matches_scipy_on_the_nondimensional_equation():
    """Engine (RK4, SI) against solve_ivp on Eq. 6.3 written separately, through tau = w_n t."""
    pendulum = PendulumParams().with_gamma(0.03)
    forcing = harmonic_forcing(0.3, frequency=2.3, pendulum=pendulum)
    nd = to_nondimensional(pendulum, forcing)
    w_n = pendulum.natural_frequency
    starts = [(0.4, 3.0), (-2.0, -8.0), (3.0, 12.0)]
    system = pendulum_system(pendulum, forcing)
    run = simulate_ensemble(system, [initial_state(a, b, forcing) for a, b in starts], (0.0, 4.0), 1e-4,
                            save_every=1000, params=PendulumRigParams(pendulum, forcing).to_array())
    for j, (a, b) in enumerate(starts):
        ref = solve_ivp(nondimensional_rhs, (0.0, 4.0 * w_n), [a, b / w_n], args=(nd.gamma, nd.p, nd.w),
                        t_eval=run.t * w_n, rtol=1e-11, atol=1e-12)
        assert np.max(np.abs(run.x[:, j, THETA] - ref.y[0])) < 1e-7
        assert np.max(np.abs(run.x[:, j, OMEGA] / w_n - ref.y[1])) < 1e-7


def test_ramp_phase_and_rate_follow_the_closed_form():
    """Forcing states integrated by the engine (with the corner guards) equal phi(t), phi_t(t)."""
    forcing = HarmonicForcing(amplitude=0.01, frequency=2.5, hold=1.0, ramp_down=2.25, low_frequency=1.4,
                              ramp_up=2.25, phase=0.3)
    pendulum = PendulumParams()
    system = controlled_pendulum(pendulum, forcing)
    x0 = np.concatenate([initial_state(0.0, 15.0, forcing)])
    run = simulate_ensemble(system, [x0], (0.0, 6.5), 1e-3, save_every=10,
                            params=loop_params(pendulum, forcing, RotationControlParams()))
    pf = forcing.to_array()
    profile = np.array([forcing_profile(t, pf) for t in run.t])
    assert np.max(np.abs(run.x[:, 0, FORCING] - profile[:, 0])) < 1e-9
    assert np.max(np.abs(run.x[:, 0, FORCING + 1] - profile[:, 1])) < 1e-9
    # the low point of the ramp, and p following the frequency squared at constant A
    assert profile[np.argmin(profile[:, 1]), 1] == pytest.approx(2 * math.pi * 1.4, rel=1e-3)
    assert forcing.p_at(1.4) / forcing.p_at(2.5) == pytest.approx((1.4 / 2.5) ** 2, rel=1e-12)


def test_coincident_corners_start_the_upward_ramp():
    """No downward ramp: the first corner must hand over to the upward one."""
    forcing = HarmonicForcing(amplitude=0.01, frequency=2.0, hold=0.5, ramp_down=0.0, low_frequency=1.0, ramp_up=1.0)
    pendulum = PendulumParams()
    run = simulate_ensemble(controlled_pendulum(pendulum, forcing), [initial_state(0.0, 0.0, forcing)], (0.0, 2.0),
                            1e-3, save_every=100, params=loop_params(pendulum, forcing, RotationControlParams()))
    pf = forcing.to_array()
    expected = [forcing_profile(t, pf)[1] for t in run.t]
    assert np.allclose(run.x[:, 0, FORCING + 1], expected, atol=1e-9)


def test_history_continues_the_initial_velocity():
    forcing = harmonic_forcing(0.2, frequency=2.0)
    x0 = initial_state(0.1, 2.0, forcing)
    out = np.empty_like(x0)
    harmonic_pendulum_history(-0.25, 0.0, x0, PendulumRigParams(PendulumParams(), forcing).to_array(), out)
    assert out[THETA] == pytest.approx(0.1 - 0.5)
    assert out[OMEGA] == 2.0
    assert out[FORCING] == pytest.approx(-0.25 * 4 * math.pi)


@pytest.mark.parametrize("make", [lambda: PendulumParams(length=-1.0), lambda: PendulumParams(damping=-0.1),
                                  lambda: HarmonicForcing(frequency=0.0), lambda: HarmonicForcing(amplitude=-1.0),
                                  lambda: harmonic_forcing(0.2, w=2.0, frequency=2.0), lambda: harmonic_forcing(-1, w=2.0)])
def test_bad_parameters_raise_config_error(make):
    with pytest.raises(ConfigError):
        make()
