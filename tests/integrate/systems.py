"""Small systems with closed-form answers, shared by the integrator tests."""

import math
from dataclasses import dataclass

import numba

from rigdyn.core.system import Delay, Guard, Mode, Params, System, Variable


@dataclass(frozen=True)
class OscillatorParams(Params):
    omega: float = 2.0  # natural frequency [rad/s]


@numba.njit
def oscillator_rhs(t, x, u, p, dx):
    dx[0] = x[1]
    dx[1] = -p[0] ** 2 * x[0]


def oscillator() -> System:
    """x'' = -omega^2 x: x(t) = cos(omega t) from (1, 0)."""
    return System("oscillator", (Variable("x", "m"), Variable("v", "m/s")), OscillatorParams(),
                  (Mode("free", oscillator_rhs),))


@dataclass(frozen=True)
class BallParams(Params):
    gravity: float = 9.81  # [m/s^2]
    restitution: float = 0.8  # coefficient of restitution [1]
    rest_speed: float = 0.0  # impact speed below which the ball sticks [m/s]


@numba.njit
def ball_flight(t, x, u, p, dx):
    dx[0] = x[1]
    dx[1] = -p[0]


@numba.njit
def ball_rest(t, x, u, p, dx):
    dx[0] = 0.0
    dx[1] = 0.0


@numba.njit
def ball_height(t, x, u, z, p):
    return x[0]


@numba.njit
def ball_bounce(t, x, u, z, p):
    """Reverse and scale the velocity; come to rest (index 1 of the targets) when it is too slow."""
    x[1] = -p[1] * x[1]
    if abs(x[1]) <= p[2]:
        x[0] = 0.0
        x[1] = 0.0
        return 1
    return 0


def bouncing_ball(params: BallParams | None = None) -> System:
    return System(
        "bouncing_ball", (Variable("height", "m"), Variable("velocity", "m/s")), params or BallParams(),
        (Mode("flight", ball_flight), Mode("rest", ball_rest)),
        guards=(Guard("impact", ball_height, -1, ball_bounce, active_in=("flight",), target=("flight", "rest")),),
    )


def ball_impact_times(h0: float, g: float, e: float, n: int) -> list[float]:
    """Closed form: first fall sqrt(2 h0 / g), then flights of 2 v_k / g with v_k = e^k v_0."""
    v = math.sqrt(2 * g * h0)
    t = [v / g]
    for _ in range(n - 1):
        v *= e
        t.append(t[-1] + 2 * v / g)
    return t


@numba.njit
def clock(t, x, u, p, dx):
    dx[0] = 1.0


@numba.njit
def at_first(t, x, u, z, p):
    return t - 0.3


@numba.njit
def at_second(t, x, u, z, p):
    return x[0] - 0.31


def two_guards() -> System:
    """Two guards that cross 0.01 s apart, inside one step of a large maximum step."""
    return System("two_guards", (Variable("clock", "s"),), OscillatorParams(), (Mode("run", clock),),
                  guards=(Guard("late", at_second, +1), Guard("early", at_first, +1)))


@dataclass(frozen=True)
class DelayParams(Params):
    lag: float = 1.0  # tau in y'(t) = -y(t - tau) [s]


@numba.njit
def delay_rhs(t, x, xd, u, p, dx):
    dx[0] = -xd[0]


def delay_equation() -> System:
    """y'(t) = -y(t - 1), y = 1 for t <= 0, as printed: the vector field reads y(t - lag), the lag a
    parameter."""
    return System("delay", (Variable("y", "1"),), DelayParams(), (Mode("run", delay_rhs),),
                  delays=(Delay(0, lag="lag"),))


def delay_solution(t: float) -> float:
    """Method of steps: y = sum_{k=0}^{n} (-1)^k (t - (k - 1))^k / k! on [n - 1, n]."""
    n = math.floor(t) + 1
    return sum((-1) ** k * (t - (k - 1)) ** k / math.factorial(k) for k in range(n + 1))


@dataclass(frozen=True)
class ExpDelayParams(Params):
    gain: float = -math.exp(-1.0)  # a in y' = a y(t - 1) [1/s]


@numba.njit
def exp_delay_rhs(t, x, xd, u, p, dx):
    dx[0] = p[0] * xd[0]


@numba.njit
def exp_history(t, t0, x0, p, out):
    out[0] = math.exp(-t)


def exp_delay_equation() -> System:
    """y'(t) = -e^-1 y(t - 1) with y = e^-t before 0: the solution is e^-t, smooth everywhere (the lag
    given as a number)."""
    return System("exp_delay", (Variable("y", "1"),), ExpDelayParams(), (Mode("run", exp_delay_rhs),),
                  delays=(Delay(0, lag=1.0),), history=exp_history)


@numba.njit
def near_miss(t, x, u, z, p):
    return (x[0] - 0.5) ** 2 - 1e-4


@numba.njit
def at_half(t, x, u, z, p):
    return x[0] - 0.5


def clock_guards() -> System:
    """A guard that dips below zero for 0.02 s inside one step, and one with an identity reset."""
    return System("clock_guards", (Variable("clock", "s"),), OscillatorParams(), (Mode("run", clock),),
                  guards=(Guard("dip", near_miss, 0), Guard("half", at_half, 0)))


@numba.njit
def at_one(t, x, u, z, p):
    return t - 1.0


def tick() -> System:
    """A clock with a guard at t = 1, to land an event on a stop."""
    return System("tick", (Variable("clock", "s"),), OscillatorParams(), (Mode("run", clock),),
                  guards=(Guard("tick", at_one, +1),))


@numba.njit
def narrow_bump(t, x, u, z, p):
    return 1e-6 - (x[0] - 0.3) ** 2


def clock_bump() -> System:
    """A guard positive only on (0.299, 0.301): between two checkpoints of a 1 s step."""
    return System("clock_bump", (Variable("clock", "s"),), OscillatorParams(), (Mode("run", clock),),
                  guards=(Guard("bump", narrow_bump, 0),))
