"""The wait-and-act controller: e and u on hand-built cases, the peak schedule, and the prediction."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.errors import ConfigError
from rigdyn.pendulum.predictive import (
    DECISION_FIELDS, PredictiveControl, major_extrema, phase_error, push_torque, run_wave_pendulums,
    smoothing_mask, wave_schedule,
)
from rigdyn.pendulum.waves import initial_states, member_phases
from rigdyn.waves import elevation, table_6_1

WN = math.sqrt(9.81 / 0.271)


@pytest.mark.parametrize(("theta_v", "velocity", "expected"), [
    (math.pi, 1.0, 0.0),  # on time: upright at the valley
    (math.pi - 0.3, 1.0, -0.3),  # lagging
    (math.pi + 0.3, 1.0, 0.3),  # ahead
    (3 * math.pi - 0.3, 0.5, -0.3),  # a revolution later, same phase
    (-(math.pi - 0.3), -2.0, -0.3),  # clockwise motion, lagging
    (0.0, 1.0, -math.pi),  # hanging at the valley: the worst lag
])
def test_phase_error(theta_v, velocity, expected):
    assert phase_error(theta_v, velocity) == pytest.approx(expected, abs=1e-12)


def test_push_along_the_motion_in_the_window_only():
    control = PredictiveControl()
    k_nd = 10.0 / WN**2
    assert control.nondimensional_gain(WN) == pytest.approx(0.2762, abs=1e-4)
    assert push_torque(-0.3, 1.0, 1.5, control, WN) == pytest.approx(k_nd * 0.3 / 1.5)
    assert push_torque(-0.3, -1.0, 1.5, control, WN) == pytest.approx(-k_nd * 0.3 / 1.5)
    assert push_torque(0.1, 1.0, 1.5, control, WN) == 0.0  # ahead: left alone
    assert push_torque(-2.0, 1.0, 1.5, control, WN) == 0.0  # below e_min = -pi/2: not worth it
    assert push_torque(-math.pi / 2, 1.0, 1.5, control, WN) == 0.0  # e_min itself is outside
    assert push_torque(-0.3, 0.0, 1.5, control, WN) == 0.0  # no motion, no sense to push along
    literal = PredictiveControl(push="literal")
    assert push_torque(-0.3, 1.0, 1.5, literal, WN) == pytest.approx(-k_nd * 0.3 / 1.5)  # Eq. 6.18 brakes
    per_wn = PredictiveControl(gain_reading="k_over_wn")
    assert push_torque(-0.3, 1.0, 1.5, per_wn, WN) == pytest.approx(10.0 / WN * 0.3 / 1.5)
    wide = PredictiveControl(e_min=-math.pi, motor_limit=0.1)
    assert push_torque(-3.0, 1.0, 1.0, wide, WN) == 0.1


def test_bad_controller_settings():
    for bad in (dict(e_min=0.5), dict(push="backwards"), dict(gain_reading="k_over_wn3"), dict(hysteresis=-1.0),
                dict(motor_limit=0.0)):
        with pytest.raises(ConfigError):
            PredictiveControl(**bad)


def test_major_extrema_of_a_sine_with_wiggles():
    tau = np.linspace(0.0, 20 * math.pi, 20001)
    clean = np.sin(tau)
    peaks, valleys = major_extrema(clean, 0.1)
    # the first excursion (and the unfinished last one) left out, every crest pairs with the trough after it
    assert np.allclose(tau[peaks], math.pi / 2 + 2 * math.pi * np.arange(1, 9), atol=2e-3)
    assert np.allclose(tau[valleys], 3 * math.pi / 2 + 2 * math.pi * np.arange(1, 9), atol=2e-3)
    wiggly = clean + 0.05 * np.sin(40 * tau)  # zero crossings multiply, but within the 0.1 band
    p2, v2 = major_extrema(wiggly, 0.1)
    assert p2.size == peaks.size and np.all(np.abs(p2 - peaks) < 100)
    assert np.all(peaks < valleys) and np.all(valleys[:-1] < peaks[1:])


def test_compiled_schedule_equals_the_reference_on_the_smoothed_wave():
    wave = table_6_1()["a"].wave()
    control = PredictiveControl()
    keep = smoothing_mask(wave, control)
    assert keep.sum() < keep.size and np.all(wave.components.frequency[keep] <= 6.0)
    phases = member_phases(2, np.arange(3), wave.components.components)
    h, n = WN * 1e-3, 20_000
    peaks, valleys, pairs = wave_schedule(wave, phases, control, step_tau=h, n_steps=n)
    b = wave.components.amplitude[keep]
    threshold = 0.1 * math.sqrt(np.sum(b**2) / 2)
    from rigdyn.waves import WaveComponents
    smooth = WaveComponents(b, wave.components.frequency[keep], "1", "1")
    for m in range(3):
        y = elevation(smooth, phases[m, keep], np.arange(n + 1) * h)
        ref_peaks, ref_valleys = major_extrema(y, threshold)
        assert pairs[m] == ref_peaks.size > 20
        assert np.array_equal(peaks[m, :pairs[m]], ref_peaks) and np.array_equal(valleys[m, :pairs[m]], ref_valleys)


@pytest.fixture(scope="module")
def controlled_case_d():
    wave = table_6_1()["d"].wave()
    members = np.arange(8)
    phases = member_phases(4, members, 10)
    runs = run_wave_pendulums(wave, phases, initial_states(4, members), duration_s=30.0, record=members,
                              record_every=1)
    return wave, phases, runs


def test_prediction_equals_a_direct_solve_of_the_uncontrolled_model(controlled_case_d):
    wave, phases, runs = controlled_case_d
    b, nu = wave.components.amplitude, wave.components.frequency
    log = dict(zip(DECISION_FIELDS, runs.decision_log[0].T))
    checked = 0
    for q in np.flatnonzero(np.isfinite(log["peak_step"]))[:6]:
        tau_p, tau_v = log["peak_step"][q] * runs.step_tau, log["valley_step"][q] * runs.step_tau

        def rhs(tau, s):
            ydd = -np.sum(b * nu**2 * np.cos(nu * tau + phases[0]))
            return [s[1], -0.01 * s[1] - (1 + ydd) * math.sin(s[0])]

        ref = solve_ivp(rhs, (tau_p, tau_v), [log["theta_peak"][q], log["velocity_peak"][q]], method="DOP853",
                        rtol=1e-12, atol=1e-12)
        assert log["theta_valley_predicted"][q] == pytest.approx(ref.y[0, -1], abs=1e-8)
        assert log["error"][q] == pytest.approx(phase_error(log["theta_valley_predicted"][q], log["velocity_peak"][q]))
        duration = tau_v - tau_p
        assert log["u"][q] == pytest.approx(push_torque(log["error"][q], log["velocity_peak"][q], duration,
                                                        PredictiveControl(), WN), abs=1e-15)
        checked += 1
    assert checked == 6


def test_controlled_run_holds_each_push_from_peak_to_valley(controlled_case_d):
    _, _, runs = controlled_case_d
    pushed = 0
    for slot in range(runs.recorded.size):
        u = runs.records[slot, 1, :, 2]
        log = dict(zip(DECISION_FIELDS, runs.decision_log[slot].T))
        expected = np.zeros_like(u)
        for a, b, v in zip(log["peak_step"], log["valley_step"], log["u"]):
            if np.isfinite(a) and v != 0:
                expected[int(a):int(b)] = v
                pushed += 1
        assert np.array_equal(u, expected)
        assert runs.effort[slot] == pytest.approx(np.mean(np.abs(u[:-1])), rel=1e-12)
        assert runs.pushes[slot] == np.count_nonzero(log["u"][np.isfinite(log["u"])])
    assert pushed > 20


def test_zero_gain_controller_reproduces_the_uncontrolled_run_bitwise():
    wave = table_6_1()["e"].wave()
    members = np.arange(20)
    phases, x0 = member_phases(8, members, 10), initial_states(8, members)
    runs = run_wave_pendulums(wave, phases, x0, PredictiveControl(gain=0.0), duration_s=20.0)
    assert np.array_equal(runs.theta_end[:, 0], runs.theta_end[:, 1])
    assert runs.decisions.min() > 0 and runs.pushes.max() == 0
    assert np.array_equal(runs.steps[:, 0], runs.steps[:, 1])  # the prediction is the run: nothing repeated


def test_lanes_and_threads_do_not_change_a_member():
    wave = table_6_1()["b"].wave()
    members = np.arange(37)  # not a multiple of the 16 lanes
    phases, x0 = member_phases(1, members, 15), initial_states(1, members)
    whole = run_wave_pendulums(wave, phases, x0, duration_s=10.0, workers=2)
    part = run_wave_pendulums(wave, phases[5:9], x0[5:9], duration_s=10.0, workers=1)
    assert np.array_equal(whole.theta_end[5:9], part.theta_end)
    assert np.array_equal(whole.effort[5:9], part.effort)


def test_a_pushed_interval_equals_a_direct_solve_with_the_constant_torque(controlled_case_d):
    wave, phases, runs = controlled_case_d
    b, nu = wave.components.amplitude, wave.components.frequency
    log = dict(zip(DECISION_FIELDS, runs.decision_log[0].T))
    pushed = np.flatnonzero(np.isfinite(log["u"]) & (log["u"] != 0))[:3]
    assert pushed.size == 3
    for q in pushed:
        a, v, u = int(log["peak_step"][q]), int(log["valley_step"][q]), log["u"][q]

        def rhs(tau, s):
            ydd = -np.sum(b * nu**2 * np.cos(nu * tau + phases[0]))
            return [s[1], u - 0.01 * s[1] - (1 + ydd) * math.sin(s[0])]

        start = runs.records[0, 1, a, :2]  # the controlled state at the peak (every step recorded)
        assert np.array_equal(start, [log["theta_peak"][q], log["velocity_peak"][q]])
        ref = solve_ivp(rhs, (a * runs.step_tau, v * runs.step_tau), start, method="DOP853", rtol=1e-12, atol=1e-12)
        assert runs.records[0, 1, v, :2] == pytest.approx(ref.y[:, -1], abs=1e-8)
