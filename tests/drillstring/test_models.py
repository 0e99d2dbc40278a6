"""Stick-slip models: located break-away and stop events against closed forms and scipy, the stick
mode, fixed points, and the fixed-step engine against the event-accurate integrator."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.drillstring import measures
from rigdyn.drillstring.control import SlidingModeParams, drill_loop, loop_initial_state
from rigdyn.drillstring.models import (STICK, OneDofParams, TwoDofParams, fixed_points_2dof, one_dof,
                                       steady_drilling_speeds, two_dof_slip)
from rigdyn.drillstring.presets import fig_4_3_params, fig_4_8_params
from rigdyn.drillstring.torque import breakaway_torque, slip_torque
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.solve import solve


def test_break_away_time_is_the_closed_form():
    """Constant top speed w_t from rest: T_st = c w_t + k w_t t reaches T_cf at (T_cf - c w_t) / (k w_t)."""
    p = fig_4_3_params().replace(top_amplitude=0.0)
    sol = solve(one_dof(p), [0.0, 0.0], (0.0, 3.0), rtol=1e-11, atol=1e-13)
    t_star = (breakaway_torque(p.law) - p.string_damping * p.top_speed) / (p.string_stiffness * p.top_speed)
    assert sol.event_t[0] == pytest.approx(t_star, abs=1e-10)
    assert sol.event_x_after[0, 1] == 0.0


def _scipy_cycles(p: OneDofParams, n_events: int):
    """The 1-DOF hybrid model written independently with solve_ivp events (DOP853)."""
    t_cf = breakaway_torque(p.law)

    def top(t):
        return p.top_speed + p.top_amplitude * math.sin(p.top_frequency * t + p.top_phase)

    def string(t, x):
        return p.string_damping * (top(t) - x[1]) + p.string_stiffness * x[0]

    def slip(t, x):
        return [top(t) - x[1], (string(t, x) - float(slip_torque(max(x[1], 0.0), p.law))) / p.bha_inertia]

    def stick(t, x):
        return [top(t), 0.0]

    def breakaway(t, x):
        return string(t, x) - t_cf

    def stop(t, x):
        return x[1]

    breakaway.terminal, breakaway.direction = True, 1
    stop.terminal, stop.direction = True, -1
    t, x, stuck, events = 0.0, np.array([0.0, 0.0]), True, []
    while len(events) < n_events:
        f, ev = (stick, breakaway) if stuck else (slip, stop)
        r = solve_ivp(f, (t, t + 50.0), x, method="DOP853", rtol=1e-12, atol=1e-14, events=ev)
        t, x = r.t_events[0][0], r.y_events[0][0].copy()
        if not stuck:
            x[1] = 0.0
        stuck = not stuck
        events.append((t, *x))
    return np.array(events)


def test_stick_slip_events_match_an_independent_scipy_model():
    p = fig_4_3_params()
    reference = _scipy_cycles(p, 12)
    sol = solve(one_dof(p), [0.0, 0.0], (0.0, reference[-1, 0] + 0.1), rtol=1e-11, atol=1e-13)
    assert np.allclose(sol.event_t[:12], reference[:, 0], atol=1e-7)
    assert np.allclose(sol.event_x_after[:12, 0], reference[:, 1], atol=1e-6)


def test_a_bit_below_break_away_stays_stuck_exactly():
    p = fig_4_3_params().replace(top_speed=0.0, top_amplitude=0.1)  # twist oscillates by 0.03 rad only
    sol = solve(one_dof(p), [0.0, 0.0], (0.0, 50.0), rtol=1e-10, atol=1e-12)
    assert sol.event_t.size == 0
    assert np.all(sol.mode == STICK) and np.all(sol["bit_speed"] == 0.0)


def test_the_bit_never_turns_backwards_and_sticks_at_exactly_zero():
    sol = solve(one_dof(fig_4_3_params()), [0.0, 0.0], (0.0, 60.0), save_at=np.arange(0, 60, 0.01), rtol=1e-10,
                atol=1e-12)
    wb = sol["bit_speed"]
    assert wb.min() >= 0.0
    assert np.all(wb[sol.mode == STICK] == 0.0) and np.any(sol.mode == STICK)


def test_fixed_points_are_equilibria_with_the_jacobian_eigenvalues():
    p, torque = fig_4_8_params(), 39.57
    points = fixed_points_2dof(p, torque)
    slip = [q for q in points if q.kind == "slip"]
    assert len(slip) == 1 and not points[0].exists  # 39.57 N m > T_cf: no stuck equilibrium
    x, arr, u = slip[0].state, p.to_array(), np.array([torque])
    dx = np.empty(3)
    two_dof_slip(0.0, x, u, arr, dx)
    assert np.max(np.abs(dx)) < 1e-10
    jac = np.empty((3, 3))
    for j in range(3):
        h = np.zeros(3)
        h[j] = 1e-6
        up, down = np.empty(3), np.empty(3)
        two_dof_slip(0.0, x + h, u, arr, up)
        two_dof_slip(0.0, x - h, u, arr, down)
        jac[:, j] = (up - down) / 2e-6
    assert np.allclose(np.sort_complex(np.linalg.eigvals(jac)), np.sort_complex(slip[0].eigenvalues), atol=1e-6)
    assert not slip[0].stable  # velocity weakening makes steady drilling unstable


def test_without_velocity_weakening_the_two_dof_model_settles_at_its_fixed_point():
    """Constant kinetic friction: the slip equations are linear and stable; the steady speed is
    (T_t - T_k) / c_t in closed form."""
    p = TwoDofParams(wob=1760.0, lambda_s=0.0044, lambda_k=0.0044, lambda_d=0.0, lambda_str=0.0)
    torque = 39.57
    closed_form = (torque - 2 / 3 * 0.0044 * 1760.0) / p.motor_damping
    assert steady_drilling_speeds(p, torque) == pytest.approx([closed_form], rel=1e-12)
    loop = drill_loop(p, SlidingModeParams(open_loop_torque=torque))
    sol = solve(loop, loop_initial_state(loop), (0.0, 800.0), save_at=[800.0], rtol=1e-10, atol=1e-12)  # decay 0.031/s
    assert np.allclose(sol.x[-1, :3], fixed_points_2dof(p, torque)[1].state, atol=1e-6)


def _statistics(t, x, start):
    wb = x[:, -1] if x.ndim == 2 else x
    return (measures.bit_speed_frequency(t, wb, start), measures.signal_range(t, wb, start)[1])


def test_fixed_step_engine_agrees_with_the_event_accurate_one_dof():
    """RK4 at the spec's 5e-3 s for open-loop models: same trajectory to 1e-5 rad/s over 100 s."""
    system = one_dof(fig_4_3_params())
    t = np.round(np.arange(0, 10001) * 0.01, 10)
    ref = solve(system, [0.0, 0.0], (0.0, 100.0), save_at=t, rtol=1e-11, atol=1e-13)
    ens = simulate_ensemble(system, [[0.0, 0.0]], (0.0, 100.0), 5e-3, save_every=2)
    wb = ens["bit_speed"][:, 0]
    assert np.max(np.abs(wb - ref["bit_speed"])) < 1e-5
    assert np.mean(ens.mode[:, 0] == STICK) == pytest.approx(np.mean(ref.mode == STICK), abs=2e-3)
    assert np.allclose(_statistics(ens.t, wb, 50.0), _statistics(ref.t, ref["bit_speed"], 50.0), atol=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("delay, dt", [(0.0, 5e-3), (0.4, 1e-3)])
def test_fixed_step_engine_agrees_with_the_event_accurate_controlled_loop(delay, dt):
    """The 2-DOF loop with sliding-mode control: RK4 at the spec's steps (5e-3 s open loop and
    ideal actuator, 1e-3 s with the delay) against DP5(4) over 90 s, through switch-on at 30 s."""
    from rigdyn.drillstring.control import switching_times
    from rigdyn.drillstring.presets import smc_case

    controller = smc_case(1, floor=22.62)
    loop = drill_loop(fig_4_8_params(), controller, delay=delay)
    t = np.round(np.arange(0, 9001) * 0.01, 10)
    ref = solve(loop, loop_initial_state(loop), (0.0, 90.0), save_at=t, rtol=1e-11, atol=1e-13,
                tstops=switching_times(controller, delay) if delay else ())
    ens = simulate_ensemble(loop, [loop_initial_state(loop)], (0.0, 90.0), dt, save_every=int(round(0.01 / dt)))
    wb = ens["bit_speed"][:, 0]
    assert np.max(np.abs(wb - ref["bit_speed"])) < 5e-3
    assert np.allclose(measures.signal_range(ens.t, wb, 70.0), measures.signal_range(ref.t, ref["bit_speed"], 70.0),
                       atol=1e-4)
