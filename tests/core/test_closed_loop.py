"""Closed loops: delay, saturation, zero-order hold and controller states against closed forms."""

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.core.closed_loop import Actuator, Controller, Sensor, closed_loop, initial_state
from rigdyn.core.system import Mode, Params, System, Variable
from rigdyn.errors import ConfigError
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.solve import solve

sys.path.insert(0, str(Path(__file__).parents[1] / "integrate"))
from systems import delay_solution  # noqa: E402


@dataclass(frozen=True)
class MotorParams(Params):
    inertia: float = 2.0  # [kg m^2]
    damping: float = 1.0  # [N m s/rad]


@numba.njit
def motor_rhs(t, x, u, p, dx):
    dx[0] = (u[0] - p[1] * x[0]) / p[0]


def motor() -> System:
    return System("motor", (Variable("speed", "rad/s"),), MotorParams(), (Mode("run", motor_rhs),),
                  inputs=(Variable("torque", "N m"),))


@dataclass(frozen=True)
class PIParams(Params):
    kp: float = 4.0  # [N m s/rad]
    ki: float = 3.0  # [N m/rad]
    target: float = 1.0  # [rad/s]


@numba.njit
def pi_command(t, y, yd, xc, zc, pc, out):
    out[0] = pc[0] * (pc[2] - y[0]) + pc[1] * xc[0]


@numba.njit
def pi_integral(t, y, xc, pc, dxc):
    dxc[0] = pc[2] - y[0]


def pi_controller(**kw) -> Controller:
    return Controller("pi", PIParams(), pi_command, states=(Variable("error_integral", "rad"),),
                      derivative=pi_integral, **kw)


def test_pi_loop_matches_the_closed_form_ode():
    loop = closed_loop(motor(), pi_controller())
    sol = solve(loop, initial_state([0.0], pi_controller()), (0.0, 10.0), save_at=[10.0], rtol=1e-11, atol=1e-12)
    J, c, kp, ki, wd = 2.0, 1.0, 4.0, 3.0, 1.0
    ref = solve_ivp(lambda t, x: [(kp * (wd - x[0]) + ki * x[1] - c * x[0]) / J, wd - x[0]], (0, 10), [0, 0],
                    rtol=1e-12, atol=1e-13)
    assert np.allclose(sol.x[-1], ref.y[:, -1], atol=1e-8)


@dataclass(frozen=True)
class GainParams(Params):
    gain: float = 1.0  # [1/s]


@numba.njit
def integrator_rhs(t, x, u, p, dx):
    dx[0] = u[0]


@numba.njit
def proportional(t, y, yd, xc, zc, pc, out):
    out[0] = -pc[0] * y[0]


def integrator() -> System:
    return System("integrator", (Variable("x", "1"),), GainParams(), (Mode("run", integrator_rhs),),
                  inputs=(Variable("rate", "1/s"),))


def test_actuator_delay_gives_the_delay_equation():
    """x' = u, u = -x commanded, applied 1 s late: x' = -x(t - 1), x = 1 before 0."""
    controller = Controller("p", GainParams(), proportional)
    loop = closed_loop(integrator(), controller, Actuator(delay=1.0))
    times = np.linspace(0, 4, 41)
    sol = solve(loop, [1.0], (0.0, 4.0), save_at=times, rtol=1e-12, atol=1e-13)
    assert np.max(np.abs(sol.x[:, 0] - [delay_solution(t) for t in times])) < 1e-8
    ens = simulate_ensemble(loop, [[1.0]], (0.0, 4.0), 0.01)
    assert abs(ens.x_final[0, 0] - delay_solution(4.0)) < 1e-8


def test_saturation_limits_the_applied_input():
    controller = Controller("p", GainParams(gain=10.0), proportional)
    loop = closed_loop(integrator(), controller, Actuator(floor=-0.5, ceiling=0.5))
    sol = solve(loop, [1.0], (0.0, 3.0), save_at=[1.0, 3.0], rtol=1e-12, atol=1e-13)
    assert abs(sol.x[0, 0] - 0.5) < 1e-10  # clipped at -0.5 until 10 x < 0.5 (t = 1.9)
    assert abs(sol.x[1, 0] - 0.05 * math.exp(-10 * 1.1)) < 1e-9


def test_zero_order_hold_is_the_exact_discrete_update():
    """u = -x held for 0.1 s: x_{k+1} = 0.9 x_k exactly."""
    controller = Controller("p", GainParams(), proportional, sample_period=0.1)
    loop = closed_loop(integrator(), controller)
    sol = solve(loop, [1.0], (0.0, 1.0), save_at=[1.0], rtol=1e-12, atol=1e-13)
    ens = simulate_ensemble(loop, [[1.0]], (0.0, 1.0), 0.01)
    assert abs(sol.x[-1, 0] - 0.9 ** 10) < 1e-12
    assert abs(ens.x_final[0, 0] - 0.9 ** 10) < 1e-12


def test_sensor_noise_is_seeded_and_bounded():
    controller = Controller("p", GainParams(), proportional, sample_period=0.1)
    loop = closed_loop(integrator(), controller, sensor=Sensor(noise=0.01))
    a, b, c = (simulate_ensemble(loop, [[1.0]] * 3, (0.0, 1.0), 0.01, seed=s) for s in (1, 1, 2))
    assert np.array_equal(a.x, b.x) and not np.array_equal(a.x, c.x)
    assert np.all(np.abs(a.x_final[:, 0] - 0.9 ** 10) < 10 * 0.1 * 0.01)


def test_noise_without_sampling_is_refused():
    with pytest.raises(ConfigError, match="sampled"):
        closed_loop(integrator(), Controller("p", GainParams(), proportional), sensor=Sensor(noise=0.1))


@numba.njit
def after_five(t, y, xc, zc, pc):
    return t - 5.0


@numba.njit
def restart_integral(t, y, xc, zc, pc):
    xc[0] = 0.0
    zc[0] += 1.0


def test_controller_guard_restarts_its_state():
    """A timed guard of the controller (switch-on) resets its integral and counts in its discrete state."""
    from rigdyn.core.system import Guard

    controller = pi_controller(guards=(Guard("switch_on", after_five, +1, restart_integral),),
                               discrete=(Variable("switch_ons", "1"),))
    loop = closed_loop(motor(), controller)
    sol = solve(loop, initial_state([0.0], controller), (0.0, 10.0), save_at=[10.0], rtol=1e-11, atol=1e-12)
    assert np.allclose(sol.event_t, [5.0], atol=1e-12)
    assert sol.event_x_after[0, 1] == 0.0 and sol.event_x_before[0, 1] > 0.0
    assert sol.z[0] == 1.0
