"""The bouncing ball up to and past its Zeno time, on both engines: no run passes through the floor.

Dropped from h0 with restitution e, the ball's impacts accumulate at
t_Z = t0 + 2 t0 e / (1 - e), t0 = sqrt(2 h0 / g) (infinitely many impacts before t_Z). A run to t_end
< t_Z must succeed with the ball above the floor; a run past t_Z cannot resolve every impact and must
end with EVENT_CAP at an impact just before t_Z (or at rest, where the system has a rest mode), never
with SUCCESS and the ball below the floor. The guard (the height, direction -1) may only fire with the
ball moving down, and each located impact lies at most one event-time tolerance past the floor.
"""

import math
from dataclasses import dataclass

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigdyn.core.system import Guard, Mode, Params, System, Variable
from rigdyn.errors import Status
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.numerics import EVENT_WINDOW, ROOT_RTOL
from rigdyn.integrate.solve import solve
from systems import BallParams, bouncing_ball

G = 9.81  # [m/s^2]
EPS = np.finfo(float).eps


@dataclass(frozen=True)
class ReadmeBallParams(Params):
    gravity: float = G  # [m/s^2]
    restitution: float = 0.9  # coefficient of restitution [1]


@numba.njit
def flight(t, x, u, p, dx):
    dx[0] = x[1]
    dx[1] = -p[0]


@numba.njit
def height(t, x, u, z, p):
    return x[0]


@numba.njit
def bounce(t, x, u, z, p):
    x[1] = -p[1] * x[1]


# the README's ball: one mode, no rest mode, so nothing but the event logic keeps it above the floor
BALL = System("ball", (Variable("height", "m"), Variable("velocity", "m/s")), ReadmeBallParams(),
              modes=(Mode("flight", flight),), guards=(Guard("impact", height, direction=-1, reset=bounce),))


def zeno_time(h0: float, e: float) -> float:
    t0 = math.sqrt(2 * h0 / G)
    return t0 + 2 * t0 * e / (1 - e)


def depth_allowed(h0: float, time_tol: float) -> float:
    """How far below the floor [m] a located impact may lie: the located time is at most time_tol
    after the crossing, at an impact speed of at most sqrt(2 g h0); plus rounding of heights of
    magnitude h0 (a few ulps)."""
    return math.sqrt(2 * G * h0) * time_tol + 16 * EPS * max(h0, 1.0)


def last_impact_bound(e: float, window: float) -> float:
    """The longest time [s] from the last impact to t_Z at a cap: the run stops when EVENT_WINDOW
    impacts fall within `window` seconds, so the next flight is shorter than `window`, and the flights
    that remain (a geometric series of ratio e) add up to less than window / (1 - e)."""
    return window / (1 - e)


def check_adaptive(e, h0, t_end, max_rate, **options):
    system = BALL.with_params(ReadmeBallParams(restitution=e))
    sol = solve(system, [h0, 0.0], (0.0, t_end), max_event_rate=max_rate, **options)
    t_z = zeno_time(h0, e)
    depth = depth_allowed(h0, options.get("event_tol", 1e-12))
    assert sol.status in (Status.SUCCESS, Status.EVENT_CAP), sol.status.message
    assert np.all(sol.event_x_before[:, 1] < 0), "an impact fired with the ball moving up"
    assert np.all(sol.event_x_before[:, 0] >= -depth)
    assert np.all(sol.x[:, 0] >= -depth), f"the ball went {-sol.x[:, 0].min():.3g} m below the floor"
    if sol.status == Status.SUCCESS:
        assert t_end < t_z
        assert len(sol.t) == 1001
    else:
        # stopped by the event rate, or by an impact whose next flight is shorter than the re-arming
        # nudge (templates/adaptive.py)
        event_tol = options.get("event_tol", 1e-12)
        nudge = max(100 * event_tol, 1e-12 * t_z)
        early = last_impact_bound(e, max(EVENT_WINDOW / max_rate, nudge))
        # each impact is placed up to event_tol late, a depth from which the ball needs up to
        # event_tol / e to climb back through the floor: the impact times drift by as much per impact
        drift = len(sol.event_t) * event_tol * (1 + 1 / e)
        assert t_end > t_z - early - drift
        assert t_z - early - drift < sol.event_t[-1] < t_z + drift
        assert sol.event_x_after[-1, 0] >= -depth
    return sol


def check_fixed_step(e, h0, t_end, max_rate, dt):
    system = BALL.with_params(ReadmeBallParams(restitution=e))
    r = simulate_ensemble(system, [[h0, 0.0]], (0.0, t_end), dt, max_event_rate=max_rate)
    t_z = zeno_time(h0, e)
    # RK4 integrates the parabola exactly; the crossing is located to ROOT_RTOL max(1, t) seconds
    depth = depth_allowed(h0, ROOT_RTOL * max(1.0, t_end))
    status = Status(r.status[0])
    saved = r.x[:, 0, 0]
    reached = saved[np.isfinite(saved)]
    assert status in (Status.SUCCESS, Status.EVENT_CAP), status.message
    assert np.all(reached >= -depth), f"the ball went {-reached.min():.3g} m below the floor"
    assert r.x_final[0, 0] >= -depth
    if status == Status.SUCCESS:
        assert r.t_final < t_z
    else:
        # stopped by the event rate or by more than MAX_EVENTS_PER_STEP events in one step (then the
        # flights are shorter than dt); its last saved row is at most one step after the last impact
        stop = r.t[np.isfinite(saved)][-1]
        assert stop > t_z - last_impact_bound(e, max(EVENT_WINDOW / max_rate, dt)) - dt
        assert stop < t_z + dt
    return r


@settings(max_examples=12, deadline=None)
@given(e=st.floats(0.2, 0.95), h0=st.floats(0.05, 2.0), zeno_fraction=st.floats(0.3, 1.6),
       max_rate=st.sampled_from([1e6, 1e15]))
def test_ball_never_ends_below_the_floor_adaptive(e, h0, zeno_fraction, max_rate):
    """max_rate 1e15 never caps on the rate: only the re-arming rule stops the run near t_Z."""
    check_adaptive(e, h0, zeno_fraction * zeno_time(h0, e), max_rate)


@settings(max_examples=12, deadline=None)
@given(e=st.floats(0.2, 0.95), h0=st.floats(0.05, 2.0), zeno_fraction=st.floats(0.3, 1.6),
       max_rate=st.sampled_from([1e6, 1e15]), dt=st.sampled_from([1e-3, 1e-2]))
def test_ball_never_ends_below_the_floor_fixed_step(e, h0, zeno_fraction, max_rate, dt):
    check_fixed_step(e, h0, zeno_fraction * zeno_time(h0, e), max_rate, dt)


@pytest.mark.parametrize("options", [{}, {"max_step": 1e-3}, {"rtol": 1e-12}, {"event_tol": 1e-15}])
def test_readme_ball_at_9_s_ends_at_the_cap_above_the_floor(options):
    """The README's ball (e = 0.9 from 1 m, t_Z = 8.5789 s) to 9 s: formerly SUCCESS at -0.916 m."""
    sol = check_adaptive(0.9, 1.0, 9.0, 1e6, **options)
    assert sol.status == Status.EVENT_CAP
    assert sol.event_x_after[-1, 0] >= -options.get("event_tol", 1e-12)
    assert sol.x[-1, 0] >= -options.get("event_tol", 1e-12)


@pytest.mark.parametrize("dt", [1e-2, 1e-3, 1e-4])
def test_readme_ball_at_9_s_fixed_step(dt):
    r = check_fixed_step(0.9, 1.0, 9.0, 1e6, dt)
    assert r.status[0] == Status.EVENT_CAP
    assert r.x_final[0, 0] >= -ROOT_RTOL * 9.0


def test_with_a_rest_mode_the_ball_ends_at_rest_on_the_floor():
    system = bouncing_ball(BallParams(restitution=0.9, rest_speed=1e-3))
    sol = solve(system, [1.0, 0.0], (0.0, 9.0))
    assert sol.status == Status.SUCCESS and sol.mode[-1] == system.mode_index("rest")
    assert sol.x[-1, 0] == 0.0
    r = simulate_ensemble(system, [[1.0, 0.0]], (0.0, 9.0), 1e-3)
    assert r.status[0] == Status.SUCCESS and r.mode_final[0] == system.mode_index("rest")
    assert r.x_final[0, 0] == 0.0
