"""The event-accurate integrator: order, events, sticking, delays, and scipy as a cross-check."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.errors import ConfigError, Status
from rigdyn.examples.driven_pendulum import driven_pendulum
from rigdyn.integrate.solve import solve
from systems import (BallParams, ball_impact_times, bouncing_ball, delay_equation, delay_solution,
                     clock_bump, clock_guards, exp_delay_equation, oscillator, tick, two_guards)


def test_fifth_order_convergence():
    """With a fixed step (tolerances too loose to reject), the error slope is the method's order 5.

    The error is the distance in the phase plane (amplitude and phase), since x alone can pass near
    the exact value by chance at one time."""
    steps = np.array([0.16, 0.08, 0.04, 0.02])
    errors = []
    for h in steps:
        sol = solve(oscillator(), [1.0, 0.0], (0.0, 4.0), save_at=[4.0], rtol=1e3, atol=1e3, first_step=h, max_step=h)
        errors.append(np.hypot(sol.x[-1, 0] - np.cos(8.0), sol.x[-1, 1] / 2.0 + np.sin(8.0)))
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(slope - 5.0) < 0.2


def test_matches_scipy_on_the_driven_pendulum():
    sol = solve(driven_pendulum(), [0.3, 0.0], (0.0, 20.0), save_at=[20.0], rtol=1e-11, atol=1e-12)
    p = driven_pendulum().params
    ref = solve_ivp(lambda t, x: [x[1], -p.damping * x[1] - p.stiffness * np.sin(x[0])
                                  + p.drive_amplitude * np.cos(p.drive_frequency * t)],
                    (0, 20), [0.3, 0.0], method="DOP853", rtol=1e-12, atol=1e-13)
    assert np.allclose(sol.x[-1], ref.y[:, -1], atol=1e-8)


def test_bouncing_ball_impacts_match_closed_form():
    sol = solve(bouncing_ball(BallParams(restitution=0.9)), [1.0, 0.0], (0.0, 8.0), rtol=1e-10, atol=1e-12)
    expected = ball_impact_times(1.0, 9.81, 0.9, len(sol.event_t))
    assert len(sol.event_t) >= 20
    assert np.max(np.abs(sol.event_t - expected)) < 1e-9
    assert np.all(sol.event_x_before[:, 1] < 0) and np.all(sol.event_x_after[:, 1] > 0)
    assert sol.status == Status.SUCCESS


def test_a_later_run_leaves_an_earlier_solution_as_it_was():
    """solve keeps its event-log buffers between calls: a Solution must own its arrays."""
    ball = bouncing_ball(BallParams(restitution=0.9))
    first = solve(ball, [1.0, 0.0], (0.0, 3.0), rtol=1e-10, atol=1e-12)
    kept = {name: getattr(first, name).copy() for name in ("event_t", "event_guard", "event_x_before",
                                                           "event_x_after", "event_mode_after", "x")}
    second = solve(ball, [2.0, 0.0], (0.0, 5.0), rtol=1e-10, atol=1e-12)
    assert second.event_t.size > 0 and not np.array_equal(second.event_t[:3], first.event_t[:3])
    for name, values in kept.items():
        assert np.array_equal(getattr(first, name), values), name


def test_zeno_ball_ends_with_event_cap_not_a_hang():
    sol = solve(bouncing_ball(), [1.0, 0.0], (0.0, 10.0), rtol=1e-10, atol=1e-12, max_event_rate=1e3)
    assert sol.status == Status.EVENT_CAP
    v0, g, e = np.sqrt(2 * 9.81), 9.81, 0.8
    accumulation = v0 / g + 2 * v0 * e / (g * (1 - e))  # 4.06 s: infinitely many impacts before it
    assert sol.event_t[-1] <= accumulation


def test_ball_on_a_sticking_surface_stays_at_rest():
    system = bouncing_ball(BallParams(rest_speed=0.5))
    sol = solve(system, [1.0, 0.0], (0.0, 10.0), rtol=1e-10, atol=1e-12)
    assert sol.status == Status.SUCCESS
    assert sol.mode[-1] == system.mode_index("rest")
    at_rest = sol.t > sol.event_t[-1]
    assert np.all(sol.x[at_rest] == 0.0)
    assert len(sol.event_t) < 20


def test_two_guards_in_one_step_fire_in_time_order():
    sol = solve(two_guards(), [0.0], (0.0, 1.0), first_step=1.0, max_step=1.0)
    assert list(sol.event_guard) == [1, 0]  # "early" (t = 0.3) before "late" (x = 0.31)
    assert np.allclose(sol.event_t, [0.3, 0.31], atol=1e-12)


def test_guard_dipping_inside_one_step_is_found_and_none_refires():
    """Step 1 s: the dip (0.49 to 0.51) is seen from the dense output; the guard at 0.5 fires once
    although its reset leaves the state on the surface."""
    sol = solve(clock_guards(), [0.0], (0.0, 1.0), first_step=1.0, max_step=1.0)
    assert list(sol.event_guard) == [0, 1, 0]
    assert np.allclose(sol.event_t, [0.49, 0.5, 0.51], atol=1e-12)


def test_narrow_bump_between_checkpoints_is_found():
    sol = solve(clock_bump(), [0.0], (0.0, 1.0), first_step=1.0, max_step=1.0)
    assert np.allclose(sol.event_t, [0.299, 0.301], atol=1e-12)


def test_event_on_a_stop_does_not_stall():
    sol = solve(tick(), [0.0], (0.0, 2.0), tstops=[1.0], save_at=[2.0])
    assert sol.status == Status.SUCCESS and np.allclose(sol.event_t, [1.0]) and sol.x[-1, 0] == pytest.approx(2.0)


def test_delay_equation_matches_method_of_steps():
    times = np.linspace(0.0, 4.0, 81)
    sol = solve(delay_equation(), [1.0], (0.0, 4.0), save_at=times, rtol=1e-12, atol=1e-13)
    exact = np.array([delay_solution(t) for t in times])
    assert np.max(np.abs(sol.x[:, 0] - exact)) < 1e-8


def test_smooth_delay_equation():
    times = np.linspace(0.0, 10.0, 101)
    sol = solve(exp_delay_equation(), [1.0], (0.0, 10.0), save_at=times, rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(sol.x[:, 0] - np.exp(-times))) < 1e-10


def test_bad_arguments_name_the_field():
    with pytest.raises(ConfigError, match="t_span"):
        solve(oscillator(), [1.0, 0.0], (1.0, 0.0))
    with pytest.raises(ConfigError, match="x0"):
        solve(oscillator(), [1.0], (0.0, 1.0))
    with pytest.raises(ConfigError, match="rtol"):
        solve(oscillator(), [1.0, 0.0], (0.0, 1.0), rtol=-1.0)
