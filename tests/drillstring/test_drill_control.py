"""Top-drive controllers: the sliding-mode law against its formulas, restart at switch-on, windows,
the actuator delay and floor seen in the dynamics, and closed-form steady states of the baselines."""

import math

import numpy as np
import pytest

from rigdyn.drillstring import measures
from rigdyn.drillstring.control import (PISpeedParams, SlidingModeParams, SoftTorqueParams, drill_loop,
                                        loop_initial_state, top_drive_command, window_fields)
from rigdyn.drillstring.models import STICK, TwoDofParams
from rigdyn.drillstring.presets import ACTUATOR_FLOOR, fig_4_8_params, smc_case
from rigdyn.drillstring.torque import slip_torque
from rigdyn.errors import ConfigError
from rigdyn.integrate.solve import solve
from rigdyn.scenarios.drill_common import simulate_loop

KINETIC = TwoDofParams(wob=1760.0, lambda_s=0.0044, lambda_k=0.0044, lambda_d=0.0, lambda_str=0.0)


def smc_formula(p: SlidingModeParams, x1, x2, x3, xc):
    """Eqs 4.22-4.27 written out once more, independently of the kernel."""
    lam, wd = p.surface_gain, p.target_speed
    s = (x1 - wd) + lam * xc[0] + lam * xc[1]
    t_eq = ((p.c_hat + p.ct_hat) * x1 - p.c_hat * x3 + p.k_hat * x2 - p.jt_hat * lam * (x1 - wd)
            - p.jt_hat * lam * (x1 - x3))
    terms = [(p.m_c, abs(x1 - x3)), (p.m_ct, abs(x1)), (p.m_k, abs(x2)), (p.m_jt, lam * abs(x1 - wd)),
             (p.m_jt, lam * abs(x1 - x3))]
    t_sw = -sum(m * q * s / (abs(s) + p.delta1 * math.exp(-p.delta2 * xc[2 + i])) for i, (m, q) in enumerate(terms))
    return t_eq + t_sw - p.kappa * s


def test_sliding_mode_kernel_is_eqs_4_22_to_4_27():
    p = smc_case(1)
    rng = np.random.default_rng(0)
    out = np.empty(1)
    for _ in range(20):
        y, xc = rng.normal(size=3) + [3.0, 0.5, 2.0], rng.normal(size=7) * [0.2, 0.2, 50, 50, 20, 10, 10]
        xc[2:] = np.abs(xc[2:])
        top_drive_command(40.0, y, np.empty(0), xc, np.zeros(1), p.to_array(), out)
        assert out[0] == pytest.approx(smc_formula(p, *y, xc), rel=1e-12, abs=1e-12)
    top_drive_command(10.0, y, np.empty(0), xc, np.zeros(1), p.to_array(), out)  # before switch-on
    assert out[0] == p.open_loop_torque


def test_parameter_layout_is_shared_and_named():
    for cls in (SlidingModeParams, PISpeedParams, SoftTorqueParams):
        assert len(cls().to_array()) == len(cls.names()) == 25
        assert cls.index("target_speed") == 12 and cls.index("floor") == 9
        assert cls().to_array()[cls.index("law")] == cls.LAW
    assert SoftTorqueParams.index("filter_time") == 16


def test_ideal_sliding_mode_reaches_w_d_with_the_steady_drilling_torque():
    plant = fig_4_8_params()
    ds = simulate_loop(plant, smc_case(1), 90.0)
    wd = 3.1
    assert abs(ds["bit_speed"].values[-1] - wd) < 1e-3 and abs(ds["top_speed"].values[-1] - wd) < 1e-3
    expected = plant.motor_damping * wd + float(slip_torque(wd, plant.law))
    assert abs(ds["motor_torque"].values[-1] - expected) < 0.01


def test_states_restart_at_each_switch_on_and_freeze_while_off():
    controller = SlidingModeParams(**window_fields([(20.0, 40.0), (60.0, math.inf)]))
    loop = drill_loop(fig_4_8_params(), controller)
    sol = solve(loop, loop_initial_state(loop), (0.0, 80.0), save_at=[39.99, 50.0, 59.99], rtol=1e-10, atol=1e-12)
    switch = [i for i, g in enumerate(sol.event_guard) if loop.guards[g].name == "switch"]
    assert np.allclose(sol.event_t[switch], [20.0, 40.0, 60.0], atol=1e-9)
    on2 = switch[2]
    assert np.all(sol.event_x_after[on2, 3:] == 0.0) and np.any(sol.event_x_before[on2, 3:] != 0.0)
    frozen = sol.event_x_after[switch[1], 3:]
    assert np.allclose(sol.x[1, 3:], frozen) and np.allclose(sol.x[2, 3:], frozen)
    assert sol.z[0] == 3.0


def test_delay_and_floor_act_on_the_motor_as_the_dynamics_show():
    """The motor torque recovered from the top's equation of motion (J_t w_t' + (c_t + c) w_t - c w_b +
    k x2) is the open-loop torque during [t0, t0 + 0.4], then the law on the states 0.4 s earlier,
    clipped at the floor."""
    plant, controller, d = fig_4_8_params(), smc_case(1, floor=ACTUATOR_FLOOR), 0.4
    loop = drill_loop(plant, controller, delay=d)
    h = 1e-3
    t = np.round(np.arange(0, 45001) * h, 10)
    sol = solve(loop, loop_initial_state(loop), (0.0, 45.0), save_at=t, rtol=1e-11, atol=1e-13, tstops=[30.0 + d])
    x = sol.x
    acc = np.gradient(x[:, 0], h, edge_order=2)
    recovered = (plant.motor_inertia * acc + (plant.motor_damping + plant.string_damping) * x[:, 0]
                 - plant.string_damping * x[:, 2] + plant.string_stiffness * x[:, 1])
    lag = int(round(d / h))
    law = np.array([max(smc_formula(controller, *x[i - lag, :3], x[i - lag, 3:]), ACTUATOR_FLOOR)
                    for i in range(lag, t.size)])
    expected = np.concatenate([np.full(lag, controller.open_loop_torque), law])
    expected[t < 30.0 + d] = controller.open_loop_torque
    # central differences err by h^2/6 times the torque's third derivative where it is steep (s crossing
    # the boundary layer switches T_sw within milliseconds): compare where it moves < 0.05 N m per step
    smooth = np.ones(t.size, dtype=bool)
    steep = np.flatnonzero(np.abs(np.diff(expected)) > 0.05) + 1
    for j in np.concatenate([steep, [int(round((30.0 + d) / h))]]):
        smooth[max(j - 5, 0):j + 5] = False
    assert np.mean(smooth) > 0.8
    assert np.max(np.abs(recovered - expected)[smooth]) < 1e-3
    assert np.any(expected[t > 30.0 + d] == ACTUATOR_FLOOR)  # the floor is reached and holds


def test_delayed_sliding_mode_limit_cycle_and_the_floor_alone_converges():
    plant = fig_4_8_params()
    delayed = simulate_loop(plant, smc_case(1, floor=ACTUATOR_FLOOR), 90.0, delay=0.4)
    floor_only = simulate_loop(plant, smc_case(1, floor=ACTUATOR_FLOOR), 90.0)
    t = delayed["time"].values
    assert measures.stick_stats(t, delayed["stuck"].values > 0.5, 30.4).fraction == 0.0
    assert measures.peak_to_peak(t, delayed["bit_speed"].values, 70.0) > 1.0
    assert abs(floor_only["bit_speed"].values[-1] - 3.1) < 1e-3


@pytest.mark.parametrize("controller", [
    PISpeedParams(**window_fields([(0.0, math.inf)]), target_speed=3.0, proportional_gain=20.0, integral_gain=5.0),
    SoftTorqueParams(**window_fields([(0.0, math.inf)]), target_speed=3.0)])
def test_baselines_hold_w_d_on_a_linear_plant(controller):
    """Constant kinetic friction: the loop is linear and stable; integral action gives w_t = w_b = w_d
    and the torque c_t w_d + T_k exactly."""
    ds = simulate_loop(KINETIC, controller, 400.0)
    assert abs(ds["bit_speed"].values[-1] - 3.0) < 1e-6
    t_k = 2 / 3 * KINETIC.lambda_k * KINETIC.wob
    assert ds["motor_torque"].values[-1] == pytest.approx(KINETIC.motor_damping * 3.0 + t_k, abs=1e-5)
    assert np.all(ds["stuck"].values[ds["time"].values > 1.0] == 0)


def test_open_loop_stick_slip_is_what_the_controllers_start_from():
    ds = simulate_loop(fig_4_8_params(), SlidingModeParams(), 60.0)
    assert ds.attrs["status"] == "SUCCESS"
    assert measures.stick_stats(ds["time"].values, ds["stuck"].values > 0.5, 30.0).fraction > 0
    assert np.all(ds["motor_torque"].values == 39.57)
    assert STICK == 0


def test_bad_controller_settings_raise_config_error():
    with pytest.raises(ConfigError, match="ceiling"):
        SlidingModeParams(floor=50.0, ceiling=40.0)
    with pytest.raises(ConfigError, match="windows"):
        SlidingModeParams(**window_fields([(50.0, 40.0)]))
    with pytest.raises(ConfigError, match="windows"):
        window_fields([(1.0, 2.0)] * 5)
    with pytest.raises(ConfigError, match="delay"):
        drill_loop(fig_4_8_params(), SlidingModeParams(), delay=-1.0)
