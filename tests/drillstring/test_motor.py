"""Motor identification (Eqs 4.10-4.15) on the thesis tables and on synthetic run-up records, and the
shaft's free decay through the shared core routine."""

import numpy as np
import pytest

from rigdyn.drillstring.motor import (damping_from_pair, first_order_response, fit_run_up, half_step,
                                      identify_run_up_two_point, identify_shaft_free_decay, motor_torque_at_request,
                                      motor_torque_from_estimate, motor_torque_from_pair, requested_torque_percent,
                                      rounding_envelope, two_point_bias)
from rigdyn.drillstring.presets import TABLE_4_1, load_table
from rigdyn.errors import ConfigError

JT, CT, TORQUE = 13.93, 11.38, 28.414


def test_eq_4_10_recovers_the_torque_of_two_steady_runs():
    """Two runs of J_t w' + c_t w = T_t - T_b at steady state: T_b = T_t - c_t w."""
    w1, w2 = 3.1, 2.4
    t1, t2 = TORQUE - CT * w1, TORQUE - CT * w2
    assert motor_torque_from_pair(w1, t1, w2, t2) == pytest.approx(TORQUE, rel=1e-14)
    assert damping_from_pair(w1, t1, w2, t2) == pytest.approx(CT, rel=1e-14)
    with pytest.raises(ConfigError):
        motor_torque_from_pair(1.0, 2.0, 1.0, 3.0)


def test_table_4_1_pairs_and_their_rounding_envelopes():
    """The rounded table gives 45.16, 47.64, 45.17, 38.58 N m (spec); the thesis' 45.29, 47.52,
    45.30, 38.33 lie inside the envelope of its rounding."""
    t = load_table(TABLE_4_1)
    w, tob = t["speed_rad_s"], t["tob_nm"]
    nominal = motor_torque_from_pair(w[0::2], tob[0::2], w[1::2], tob[1::2])
    assert np.allclose(nominal, [45.16, 47.64, 45.17, 38.58], atol=0.005)
    for i, thesis in zip(range(0, 8, 2), (45.29, 47.52, 45.30, 38.33)):
        values = [w[i], tob[i], w[i + 1], tob[i + 1]]
        steps = [half_step(t.text[c][j]) for c, j in (("speed_rad_s", i), ("tob_nm", i),
                                                       ("speed_rad_s", i + 1), ("tob_nm", i + 1))]
        low, high = rounding_envelope(motor_torque_from_pair, values, steps)
        assert low <= thesis <= high


def test_half_step_reads_the_printed_digits():
    assert half_step("2.86") == 0.005 and half_step("20.8") == 0.05 and half_step("3") == 0.5


def test_eq_4_11_maps_and_the_actuator_floor():
    assert motor_torque_at_request(0.0) == pytest.approx(22.620, abs=5e-4)  # T_c = 0 %: the floor
    assert requested_torque_percent(motor_torque_at_request(-3.0)) == pytest.approx(-3.0)
    assert motor_torque_from_estimate(-0.655) == pytest.approx(28.414, abs=5e-3)  # Table 4.2 row 1


def test_two_point_method_on_a_noise_free_run_up():
    t = np.arange(0, 15.0, 0.001)
    w = first_order_response(t, TORQUE, JT, CT)
    est = identify_run_up_two_point(t, w, TORQUE)
    assert est.damping == pytest.approx(CT, rel=1e-4)  # settled after 15 s = 12 time constants
    assert est.inertia > JT  # the initial slope is flattened by the damping it neglects
    assert est.bias == pytest.approx(float(two_point_bias(est.damping, est.inertia)))


def test_first_order_fit_recovers_jt_and_ct_within_their_uncertainties():
    t = np.arange(0, 12.0, 0.01)
    rng = np.random.default_rng(11)
    w = first_order_response(t, TORQUE, JT, CT) + rng.normal(0, 0.01, t.size)
    fit = fit_run_up(t, w, TORQUE)
    assert abs(fit.inertia - JT) <= 3 * fit.inertia_stderr and fit.inertia_stderr < 0.05
    assert abs(fit.damping - CT) <= 3 * fit.damping_stderr and fit.damping_stderr < 0.01


def test_first_order_fit_with_a_recorded_torque():
    t = np.arange(0, 12.0, 0.01)
    torque = 28.0 + 2.0 * np.sin(0.7 * t)
    exact = first_order_response(t, torque, JT, CT)
    fit = fit_run_up(t, exact, torque)
    assert fit.inertia == pytest.approx(JT, rel=1e-6) and fit.damping == pytest.approx(CT, rel=1e-6)


def test_shaft_stiffness_and_damping_from_a_free_decay():
    J, k, c = 1.13, 10.0, 0.05
    sigma, wd = c / (2 * J), np.sqrt(k / J - (c / (2 * J)) ** 2)
    t = np.arange(0, 20.0, 0.005)
    twist = 0.3 * np.exp(-sigma * t) * np.cos(wd * t)
    res = identify_shaft_free_decay(t, twist + np.random.default_rng(2).normal(0, 1e-4, t.size), J)
    assert abs(res.stiffness - k) <= 3 * res.stiffness_stderr and abs(res.damping - c) <= 3 * res.damping_stderr
    assert res.units == ("kg m^2", "N m/rad", "N m s/rad")
