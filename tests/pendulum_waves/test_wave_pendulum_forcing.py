"""The wave forcing: the compiled lane loop against direct synthesis, the general engine and scipy."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.errors import ConfigError
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.pendulum.model import OMEGA, THETA
from rigdyn.pendulum.predictive import run_wave_pendulums
from rigdyn.pendulum.waves import (
    INITIAL_ANGLE_STREAM, WaveForcing, initial_states, member_phases, wave_forcing_rows, wave_pendulum_rhs,
    wave_pendulum_state, wave_pendulum_system,
)
from rigdyn.waves import PHASE_STREAM, elevation, table_6_1


@pytest.fixture(scope="module")
def case_d():
    wave = table_6_1()["d"].wave()
    members = np.arange(4)
    return wave, member_phases(3, members, wave.components.components), initial_states(3, members)


def test_forcing_in_the_compiled_loop_equals_direct_synthesis():
    wave = table_6_1()["a"].wave()  # r = 30, nu up to 83: the hardest case for the phasors
    phases = member_phases(5, [0, 1], 30)
    runs = run_wave_pendulums(wave, phases, initial_states(5, [0, 1]), duration_s=100.0, record=[0, 1],
                              record_every=50)
    direct = elevation(wave.components, phases, runs.tau, derivative=2)
    scale = np.sum(wave.components.amplitude * wave.components.frequency**2)
    for variant in (0, 1):
        got = runs.records[:, variant, :, 3]
        # phasor rounding over 1e5 steps: the double-precision floor of ~1e-12 of the largest |y''|
        assert np.max(np.abs(got - direct)) < 1e-10 * scale


def test_reference_rhs_is_eq_6_15_in_si(case_d):
    wave, phases, _ = case_d
    forcing = WaveForcing.from_wave(wave, phases[0])
    system = wave_pendulum_system(forcing)
    p = system.params.to_array()
    wn, g, length = wave.natural_frequency, 9.81, 0.271
    x = np.array([0.7, -1.3, 0.0, 0.0, 0.0, 2 * wn])
    dx = np.zeros(6)
    t = 3.21
    wave_pendulum_rhs(t, x, np.zeros(2), p, dx)
    ydd = elevation(wave.components, phases[0], [wn * t], derivative=2)[0]
    expected = -0.01 * wn * x[OMEGA] - (g / length) * (1 + ydd) * math.sin(x[THETA])
    assert dx[OMEGA] == pytest.approx(expected, rel=1e-12)
    assert dx[THETA] == x[OMEGA]


def test_lane_loop_matches_the_general_engine_over_a_short_horizon(case_d):
    wave, phases, x0 = case_d
    duration = 5.0  # 5000 RK4 steps: short enough for two correct implementations to agree
    runs = run_wave_pendulums(wave, phases, x0, duration_s=duration, variants=(0,), record=np.arange(4),
                              record_every=10)
    system = wave_pendulum_system(WaveForcing.from_wave(wave, phases[0]))
    wn = wave.natural_frequency
    ens = simulate_ensemble(system, wave_pendulum_state(x0[:, 0], x0[:, 1], natural_frequency=wn), (0.0, duration),
                            1e-3, params=wave_forcing_rows(system, phases), save_every=10)
    assert np.max(np.abs(runs.records[:, 0, :, 0].T - ens.x[:, :, THETA])) < 1e-9
    assert np.max(np.abs(runs.records[:, 0, :, 1].T - ens.x[:, :, OMEGA] / wn)) < 1e-9


def test_lane_loop_is_fourth_order_against_scipy_on_the_nondimensional_equation(case_d):
    wave, phases, x0 = case_d
    b, nu = wave.components.amplitude, wave.components.frequency

    def rhs(tau, s):
        ydd = -np.sum(b * nu**2 * np.cos(nu * tau + phases[0]))
        return [s[1], -0.01 * s[1] - (1 + ydd) * math.sin(s[0])]

    errors = []
    for step in (2e-3, 1e-3):
        runs = run_wave_pendulums(wave, phases[:1], x0[:1], duration_s=2.0, step_s=step, variants=(0,),
                                  record=[0], record_every=int(round(0.1 / step)))
        ref = solve_ivp(rhs, (0.0, runs.tau[-1]), x0[0], method="DOP853", rtol=1e-13, atol=1e-13, t_eval=runs.tau)
        errors.append(np.max(np.abs(runs.records[0, 0, :, :2] - ref.y.T)))
    assert errors[1] < 1e-8
    assert 12 < errors[0] / errors[1] < 20  # RK4: halving the step divides the error by 16


def test_initial_states_are_seeded_by_member_and_independent_of_the_wave():
    a = initial_states(9, [0, 1, 2, 3])
    b = initial_states(9, [2, 3])
    assert np.array_equal(a[2:], b)
    assert np.all(np.abs(a[:, 0]) <= math.pi) and np.all(np.abs(a[:, 1]) <= 2.0)
    many = initial_states(9, np.arange(4000))
    assert abs(np.corrcoef(many[:, 0], member_phases(9, np.arange(4000), 1)[:, 0])[0, 1]) < 0.05
    assert INITIAL_ANGLE_STREAM != PHASE_STREAM
    assert np.array_equal(initial_states(9, [0, 1], "rotating"), [[0.0, 2.0], [0.0, 2.0]])
    assert not initial_states(9, [0], "rest").any()


def test_bad_input_names_the_field():
    with pytest.raises(ConfigError, match="forcing.amplitude"):
        WaveForcing(amplitude=(1.0, 2.0), frequency=(1.0,), phase=(0.0,))
    with pytest.raises(ConfigError, match="initial"):
        initial_states(0, [0], "spinning")
    wave = table_6_1()["d"].wave()
    with pytest.raises(ConfigError, match="phases"):
        run_wave_pendulums(wave, np.zeros((2, 3)), np.zeros((2, 2)))
    with pytest.raises(ConfigError, match="duration_s"):
        run_wave_pendulums(wave, np.zeros((1, 10)), np.zeros((1, 2)), duration_s=0.0001, step_s=0.001)
