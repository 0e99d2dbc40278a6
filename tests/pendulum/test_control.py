"""The rotation controllers on cases with a known outcome: TDF vanishes on the period-1 orbit,
bang-bang adds energy at the rate k |theta'|, velocity comparison settles with u -> 0, the switch-off
rules, the lag that follows the forcing period, and seeded bounded noise."""

import math

import numpy as np
import pytest

from rigdyn.errors import ConfigError
from rigdyn.pendulum import presets
from rigdyn.pendulum.control import (LAST_BOTTOM, LAST_TOP, LATEST_AT_TOP, OFF, Law, RotationControlParams,
                                     controlled_pendulum, rotation_command, rotation_lags)
from rigdyn.pendulum.model import (EFFORT, FORCING, OMEGA, THETA, HarmonicForcing, PendulumParams,
                                   forcing_profile, harmonic_forcing)
from rigdyn.pendulum.orbits import find_rotating_orbit
from rigdyn.pendulum.trials import initiated, mean_abs_u, motor_command, run_trials

TWO_PI = 2 * math.pi


@pytest.fixture(scope="module")
def orbit():
    pendulum = presets.rig(0.03)
    return find_rotating_orbit(pendulum, harmonic_forcing(0.2, frequency=2.0, pendulum=pendulum))


def _state(theta, omega, phase, rate):
    return np.array([theta, omega, 0.0, 0.0, phase, rate, 0.0])


def _command(params, y, theta_delayed=0.0, zc=None):
    out = np.zeros(2)
    zc = np.zeros(6) if zc is None else zc
    rotation_command(0.0, y, np.array([theta_delayed]), np.zeros(0), zc, params.to_array(), out)
    return out[0]


def test_tdf_is_zero_on_the_period_1_orbit(orbit):
    """The command on the orbit, with theta(t - T) read off the orbit one period earlier: zero for the
    symmetric law in both senses; Eq. 6.10 as printed is zero only anticlockwise."""
    symmetric, literal = presets.controller("tdf"), presets.controller("tdf_literal")
    rate = TWO_PI * orbit.forcing.frequency
    for i in range(0, orbit.t.size, 37):
        t, theta, omega = orbit.t[i], orbit.theta[i], orbit.omega[i]
        y = _state(theta, omega, rate * t, rate)
        assert abs(_command(symmetric, y, theta - TWO_PI)) < 1e-12
        assert abs(_command(literal, y, theta - TWO_PI)) < 1e-12
        mirror = _state(-theta, -omega, rate * t, rate)
        assert abs(_command(symmetric, mirror, -theta + TWO_PI)) < 1e-12
        assert _command(literal, mirror, -theta + TWO_PI) == pytest.approx(-0.3)  # 4 pi k, saturated: runaway


def test_tdf_switches_itself_off_on_the_orbit(orbit):
    """Closed loop started on the orbit: after the first period (history = start continued at its initial
    velocity) the pendulum settles back and u decays to zero; the rotation is kept."""
    pendulum, forcing = orbit.pendulum, orbit.forcing
    run = run_trials(pendulum, [forcing], [presets.controller("tdf")], np.array([[orbit.theta0, orbit.omega0]]),
                     12.0, seed=0, save_interval=0.001)
    u = motor_command(run)[:, 0]
    assert np.all(run.x[:, 0, OMEGA] > 0)
    assert np.max(np.abs(u[run.t[1:] > 10.0])) < 1e-4
    assert initiated(run, [forcing.frequency])[0][0]


def test_bang_bang_adds_energy_at_the_rate_k_times_the_speed():
    """No forcing, no damping: d/dt (theta_t^2 / (2 w_n^2) + 1 - cos theta) = u theta_t = k |theta_t|."""
    pendulum = PendulumParams(damping=0.0)
    forcing = HarmonicForcing(amplitude=0.0, frequency=2.0)
    w_n = pendulum.natural_frequency
    laws = [presets.controller("bang_bang", gain=0.2, revolutions=100.0),
            presets.controller("bang_bang", gain=1.0, revolutions=100.0)]  # k above the limit: 0.3 |theta_t|
    run = run_trials(pendulum, [forcing] * 2, laws, np.array([[0.3, 0.0]] * 2), 6.0, seed=0, save_interval=0.001)
    theta, omega = run.x[:, :, THETA], run.x[:, :, OMEGA]
    energy = 0.5 * (omega / w_n) ** 2 + 1 - np.cos(theta)
    for j, rate in enumerate((0.2, 0.3)):
        gained = energy[-1, j] - energy[0, j]
        expected = rate * np.trapezoid(np.abs(omega[:, j]), run.t)
        assert gained > 1.0
        assert gained == pytest.approx(expected, rel=2e-3)  # the 1 ms hold lags sgn(theta_t) at reversals


def test_bang_bang_switches_off_after_one_revolution():
    pendulum = presets.rig(0.03)
    forcing = harmonic_forcing(0.2, frequency=2.0, pendulum=pendulum, phase=1.0)
    run = run_trials(pendulum, [forcing], [presets.controller("bang_bang")], np.array([[0.03, 0.0]]), 20.0,
                     seed=0, save_interval=0.001)
    theta, effort = run.x[:, 0, THETA], run.x[:, 0, EFFORT]
    assert run.z_final[0, OFF] == 1.0
    full_turn = np.argmax(np.abs(theta) >= TWO_PI)
    assert full_turn > 0
    assert effort[-1] == pytest.approx(effort[full_turn], abs=0.3 * 0.002)  # no effort after the switch-off


def test_velocity_comparison_signs():
    """Slower than the reference: the working law pushes along the motion, Eq. 6.7 as printed brakes."""
    params = RotationControlParams(law=float(Law.VELOCITY_COMPARISON), gain=0.3, v_ref_bottom=16.0, v_ref_top=10.0,
                                   natural_frequency=6.0)
    printed = RotationControlParams(law=float(Law.VELOCITY_COMPARISON_LITERAL), gain=0.3, v_ref_bottom=16.0,
                                    v_ref_top=10.0, natural_frequency=6.0)
    zc = np.zeros(6)
    zc[LAST_BOTTOM], zc[LAST_TOP] = 15.4, 11.2
    y_low = _state(-0.5, 12.0, 0.0, 12.0)  # theta in [-pi, 0): compares the last speed at the bottom
    y_high = _state(0.5, 12.0, 0.0, 12.0)  # theta in [0, pi): the last speed at the top
    assert _command(params, y_low, zc=zc) == pytest.approx(0.3 * 0.6 / 6.0)
    assert _command(params, y_high, zc=zc) == pytest.approx(-0.3 * 1.2 / 6.0)
    assert _command(printed, y_low, zc=zc) == pytest.approx(-0.3 * 0.6 / 6.0)
    mirror = _state(0.5, -12.0, 0.0, 12.0)
    assert _command(params, mirror, zc=zc) == pytest.approx(0.3 * 1.2 / 6.0)


def test_latest_passage_rule_picks_the_latest_speed():
    params = RotationControlParams(law=float(Law.VELOCITY_COMPARISON), gain=0.3, v_ref_bottom=16.0, v_ref_top=10.0,
                                   natural_frequency=6.0, speed_rule=1.0)
    zc = np.zeros(6)
    zc[LAST_BOTTOM], zc[LAST_TOP] = 15.4, 11.2
    y = _state(-0.5, 12.0, 0.0, 12.0)
    zc[LATEST_AT_TOP] = 1.0  # came over the top last: compare the top speed even though theta < 0
    assert _command(params, y, zc=zc) == pytest.approx(-0.3 * 1.2 / 6.0)
    zc[LATEST_AT_TOP] = 0.0
    assert _command(params, y, zc=zc) == pytest.approx(0.3 * 0.6 / 6.0)


def test_mirror_symmetry_of_the_laws(orbit):
    """The plant and the forcing are symmetric under theta -> -theta, so a symmetric law turns mirrored
    starts into mirrored runs. The spec's halves rule for velocity comparison is not symmetric."""
    pendulum, forcing = orbit.pendulum, orbit.forcing.replace(phase=0.4)
    starts = np.array([[0.03, 0.0], [-0.03, 0.0]])
    gap = {}
    for name, rule in (("tdf", "halves"), ("velocity_comparison", "latest"), ("velocity_comparison", "halves")):
        law = presets.controller(name, orbit=orbit if name != "tdf" else None, speed_rule=rule)
        run = run_trials(pendulum, [forcing] * 2, [law] * 2, starts, 15.0, seed=0, save_interval=0.01)
        gap[name, rule] = np.max(np.abs(run.x[:, 0, THETA] + run.x[:, 1, THETA]))
    assert gap["tdf", "halves"] < 1e-8
    assert gap["velocity_comparison", "latest"] < 1e-8
    assert gap["velocity_comparison", "halves"] > 1.0


def test_velocity_comparison_settles_on_the_orbit_with_u_to_zero(orbit):
    pendulum, forcing = orbit.pendulum, orbit.forcing
    law = presets.controller("velocity_comparison", orbit=orbit)
    run = run_trials(pendulum, [forcing.replace(phase=0.7)], [law], np.array([[0.02, 0.0]]), 30.0, seed=0,
                     save_interval=0.01)
    success, _ = initiated(run, [forcing.frequency])
    assert success[0]
    assert np.max(np.abs(motor_command(run)[run.t[1:] > 25.0, 0])) < 1e-3
    assert run.z_final[0, LAST_BOTTOM] == pytest.approx(orbit.velocity_at_bottom, rel=1e-4)
    assert run.z_final[0, LAST_TOP] == pytest.approx(orbit.velocity_at_top, rel=1e-4)


def test_tdf_lag_is_the_current_forcing_period():
    forcing = HarmonicForcing(amplitude=0.01, frequency=2.5, hold=1.0, ramp_down=2.0, low_frequency=1.4, ramp_up=2.0)
    pc = presets.controller("tdf").to_array()
    fixed = presets.controller("tdf", lag="fixed", fixed_lag=0.45).to_array()
    out = np.zeros(1)
    for t in (0.5, 1.7, 3.0, 4.2, 6.0):
        phase, rate, _ = forcing_profile(t, forcing.to_array())
        y = _state(0.0, 1.0, phase, rate)
        rotation_lags(t, y, np.zeros(0), np.zeros(6), pc, out)
        assert out[0] == pytest.approx(TWO_PI / rate)
        rotation_lags(t, y, np.zeros(0), np.zeros(6), fixed, out)
        assert out[0] == 0.45


def test_tdf_lag_is_read_at_run_time_never_compiled_in():
    """The delayed angle's lag comes from the lags kernel (the forcing period or the fixed lag, both
    values): loops for other forcings and fixed lags share one structure, hence one compilation."""
    slow = HarmonicForcing(amplitude=0.01, frequency=2.5, hold=1.0, ramp_down=2.0, low_frequency=1.4, ramp_up=2.0)
    a = controlled_pendulum(presets.rig(0.03), slow, presets.controller("tdf"))
    b = controlled_pendulum(presets.rig(0.03), HarmonicForcing(frequency=1.2),
                            presets.controller("tdf", lag="fixed", fixed_lag=0.45))
    assert a.delays[0].lag is None and a.lags is not None and not a.inputs_read_delays
    assert a.structure() == b.structure() and a.max_lag != b.max_lag


def test_noise_is_seeded_and_bounded():
    pendulum = presets.rig(0.03)
    forcing = harmonic_forcing(0.2, frequency=2.0, pendulum=pendulum)
    law = presets.controller("none", control_noise=0.03)
    starts = np.array([[0.5, 0.0]] * 3)
    a, b, c = (run_trials(pendulum, [forcing] * 3, [law] * 3, starts, 2.0, seed=s, save_interval=0.001)
               for s in (5, 5, 6))
    assert np.array_equal(a.x, b.x) and not np.array_equal(a.x, c.x)
    u = motor_command(a)
    assert np.max(np.abs(u)) <= 0.03 + 1e-12
    assert np.std(u) == pytest.approx(0.03 / math.sqrt(3), rel=0.05)  # uniform on [-0.03, 0.03]
    assert not np.array_equal(u[:, 0], u[:, 1])  # members draw from their own streams
    assert mean_abs_u(a) == pytest.approx(np.mean(np.abs(u), axis=0), rel=1e-9)


def test_excitation_noise_moves_the_pendulum_only_through_the_pivot():
    pendulum = presets.rig(0.03)
    forcing = harmonic_forcing(0.2, frequency=2.0, pendulum=pendulum)
    quiet, noisy = presets.controller("none"), presets.controller("none", excitation_noise=0.03)
    run = run_trials(pendulum, [forcing] * 3, [quiet, noisy, noisy], np.array([[0.5, 0.0], [0.5, 0.0], [0.0, 0.0]]),
                     3.0, seed=1, save_interval=0.01)
    assert not np.allclose(run.x[:, 0, THETA], run.x[:, 1, THETA])
    assert np.all(run.x[:, 2, THETA] == 0.0)  # hanging at rest: (1 + y'' + d) sin 0 = 0
    assert np.all(run.x[:, :, EFFORT] == 0.0)  # no motor


@pytest.mark.parametrize("bad", [dict(law=9.0), dict(gain=-1.0), dict(switch_off=3.0), dict(orbit=(0.0,))])
def test_bad_controller_parameters(bad):
    with pytest.raises(ConfigError):
        RotationControlParams(**bad)


def test_orbit_laws_need_the_orbit():
    with pytest.raises(ConfigError):
        presets.controller("velocity_comparison")
    with pytest.raises(ConfigError):
        presets.controller("bang-bang")


def test_orbit_matched_switch_off_fires_near_the_orbit(orbit):
    """Uncontrolled from 0.5 rad off the stable orbit: the state relaxes onto it (multipliers 0.956 per
    period) and the switch-off fires once the distance falls below the tolerance, in either sense."""
    from rigdyn.pendulum.control import SwitchOff

    pendulum, forcing = orbit.pendulum, orbit.forcing
    watch = presets.controller("none").replace(switch_off=float(SwitchOff.ORBIT), orbit=orbit.fourier)
    starts = np.array([[orbit.theta0 + 0.5, orbit.omega0], [-orbit.theta0 - 0.5, -orbit.omega0], [0.01, 0.0]])
    run = run_trials(pendulum, [forcing] * 3, [watch] * 3, starts, 12.0, seed=0, save_interval=0.01)
    assert list(run.z_final[:, OFF]) == [1.0, 1.0, 0.0]
    assert run.x[-1, 0, FORCING] == pytest.approx(TWO_PI * forcing.frequency * 12.0)
