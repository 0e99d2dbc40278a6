"""Delays as data: vector fields that read delayed states, lags that are parameter values.

A delay differential equation is written as printed, rhs(t, x, xd, u, p, dx), and its lag is a
parameter read at run time: a new lag, or members with different lags in one ensemble, compile
nothing. Both integrators against closed forms from the method of steps.
"""

import math
from dataclasses import dataclass

import numba
import numpy as np
import pytest
from numba.core import event

from rigdyn.core.system import Delay, Mode, Params, System, Variable
from rigdyn.errors import ConfigError
from rigdyn.integrate.assemble import compiled
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.solve import solve
from systems import DelayParams, delay_equation, delay_solution, exp_delay_equation


def compilations(recorder) -> int:
    return sum(1 for _, e in recorder.buffer if e.is_start)


def test_delayed_feedback_read_by_the_vector_field_matches_the_method_of_steps():
    """y'(t) = -y(t - 1), y = 1 before 0, on [0, 3]: y = 1 - t, then 1 - t + (t - 1)^2 / 2, then
    ... - (t - 2)^3 / 6 (piecewise polynomials, which RK4 with the Hermite history integrates exactly)."""
    times = np.linspace(0.0, 3.0, 61)
    exact = np.array([delay_solution(t) for t in times])
    assert exact[20] == pytest.approx(0.0) and exact[40] == pytest.approx(-0.5) and exact[60] == pytest.approx(-1 / 6)
    sol = solve(delay_equation(), [1.0], (0.0, 3.0), save_at=times, rtol=1e-12, atol=1e-13)
    assert np.max(np.abs(sol.x[:, 0] - exact)) < 1e-10
    ens = simulate_ensemble(delay_equation(), [[1.0]], (0.0, 3.0), 0.05, save_every=1)
    assert np.max(np.abs(ens.x[:, 0, 0] - exact)) < 1e-11


@dataclass(frozen=True)
class LinearDelayParams(Params):
    a: float = -0.5  # rate of the present state [1/s]
    b: float = -1.0  # rate of the delayed state [1/s]
    tau: float = 1.0  # lag [s]


@numba.njit
def linear_delay_rhs(t, x, xd, u, p, dx):
    dx[0] = p[0] * x[0] + p[1] * xd[0]  # x'(t) = a x(t) + b x(t - tau)


def linear_delay(params: LinearDelayParams | None = None) -> System:
    return System("linear_delay", (Variable("x", "1"),), params or LinearDelayParams(),
                  (Mode("run", linear_delay_rhs),), delays=(Delay(0, lag="tau"),))


def linear_delay_solution(t, a: float, b: float, tau: float):
    """x' = a x + b x(t - tau), x = 1 before 0, on [0, 2 tau] by the method of steps:
    x = (1 + b/a) e^(a t) - b/a on [0, tau]; with s = t - tau, x = C e^(a s) + b (1 + b/a) s e^(a s)
    + b^2/a^2 on [tau, 2 tau], C from continuity at tau."""
    t = np.asarray(t, dtype=float)
    first = (1 + b / a) * np.exp(a * t) - b / a
    s = t - tau
    c = (1 + b / a) * math.exp(a * tau) - b / a - b ** 2 / a ** 2
    second = c * np.exp(a * s) + b * (1 + b / a) * s * np.exp(a * s) + b ** 2 / a ** 2
    return np.where(t <= tau, first, second)


def test_the_lag_is_a_parameter_value_read_at_run_time():
    """x' = a x + b x(t - tau) for three tau: each against the closed form on [0, 2 tau], by solve()
    and in one ensemble whose members differ in tau; no tau after the first compiles anything."""
    taus = (0.5, 1.0, 1.7)
    system = linear_delay()
    solve(system, [1.0], (0.0, 0.2))  # both integrators compiled (or loaded) once
    simulate_ensemble(system, [[1.0]], (0.0, 0.2), 0.01)
    with event.install_recorder("numba:compile") as recorder:
        for tau in taus:
            run = system.with_params(LinearDelayParams(tau=tau))
            times = np.linspace(0.0, 2 * tau, 41)
            sol = solve(run, [1.0], (0.0, 2 * tau), save_at=times, rtol=1e-12, atol=1e-13)
            assert np.max(np.abs(sol.x[:, 0] - linear_delay_solution(times, -0.5, -1.0, tau))) < 1e-10
        rows = np.array([LinearDelayParams(tau=tau).to_array() for tau in taus])
        ens = simulate_ensemble(system, [[1.0]] * 3, (0.0, 3.4), 0.01, params=rows)
    assert compilations(recorder) == 0
    for j, tau in enumerate(taus):
        inside = ens.t <= 2 * tau + 1e-9
        exact = linear_delay_solution(ens.t[inside], -0.5, -1.0, tau)
        assert np.max(np.abs(ens.x[inside, j, 0] - exact)) < 1e-9  # RK4 at 0.01 s: ~1e-10
    assert np.all(ens.status == 0)


def test_structure_holds_where_a_lag_is_read_never_its_value():
    a, b = (linear_delay(LinearDelayParams(tau=tau)) for tau in (0.3, 2.0))
    assert a.structure() == b.structure()
    assert "'tau'" in repr(a.structure()) and "0.3" not in repr(a.structure())
    assert compiled(a, "fixed_step") is compiled(b, "fixed_step")
    # a lag given as a number is a value too: appended to p, read from its slot
    numbers = [System("n", (Variable("y", "1"),), DelayParams(), exp_delay_equation().modes, delays=(Delay(0, lag),))
               for lag in (0.5, 0.9)]
    assert numbers[0].structure() == numbers[1].structure()
    assert numbers[0].run_params(np.zeros((1, 1)))[0, -1] == 0.5


def test_history_is_kept_as_long_as_the_lag_of_the_run():
    """A lag far beyond the system's declared max_lag: the history length follows the run's value."""
    long = delay_equation().with_params(DelayParams(lag=7.5))
    assert long.max_lag == 0.0
    sol = solve(long, [1.0], (0.0, 9.0), save_at=[7.0, 9.0], rtol=1e-12, atol=1e-13)
    ens = simulate_ensemble(long, [[1.0]], (0.0, 9.0), 0.05)
    # y = 1 - t until 7.5, then 1 - t + (t - 7.5)^2 / 2
    assert sol.x[0, 0] == pytest.approx(-6.0, abs=1e-10) and ens.x_final[0, 0] == pytest.approx(-8.0 + 1.125, abs=1e-10)
    assert sol.x[1, 0] == pytest.approx(-8.0 + 1.125, abs=1e-10)


def test_a_lag_of_zero_reads_the_present_state():
    """tau = 0 makes x' = a x + b x(t - tau) the ODE x' = (a + b) x, x = e^((a + b) t), on the same
    compiled integrators, also beside members with tau > 0 in one ensemble."""
    system = linear_delay()
    solve(system, [1.0], (0.0, 0.2))
    simulate_ensemble(system, [[1.0]], (0.0, 0.2), 0.01)
    times = np.linspace(0.0, 2.0, 41)
    with event.install_recorder("numba:compile") as recorder:
        sol = solve(system.with_params(LinearDelayParams(tau=0.0)), [1.0], (0.0, 2.0), save_at=times,
                    rtol=1e-12, atol=1e-13)
        rows = np.array([LinearDelayParams(tau=tau).to_array() for tau in (0.0, 1.0)])
        ens = simulate_ensemble(system, [[1.0]] * 2, (0.0, 2.0), 0.01, params=rows)
    assert compilations(recorder) == 0
    assert sol.ok and np.all(ens.status == 0)
    assert np.max(np.abs(sol.x[:, 0] - np.exp(-1.5 * times))) < 1e-11
    assert np.max(np.abs(ens.x[:, 0, 0] - np.exp(-1.5 * ens.t))) < 1e-9  # RK4 at 0.01 s: ~1e-10
    assert np.max(np.abs(ens.x[:, 1, 0] - linear_delay_solution(ens.t, -0.5, -1.0, 1.0))) < 1e-9


def test_bad_lags_and_kernels_name_the_field():
    with pytest.raises(ConfigError, match="tau"):
        solve(linear_delay(LinearDelayParams(tau=-0.5)), [1.0], (0.0, 1.0))
    rows = np.array([LinearDelayParams(tau=tau).to_array() for tau in (1.0, -1.0)])
    with pytest.raises(ConfigError, match="tau"):
        simulate_ensemble(linear_delay(), [[1.0]] * 2, (0.0, 1.0), 0.01, params=rows)
    with pytest.raises(ConfigError, match="parameter"):
        System("x", (Variable("x", "1"),), LinearDelayParams(), (Mode("run", linear_delay_rhs),),
               delays=(Delay(0, lag="lag_s"),))
    with pytest.raises(ConfigError, match="delays"):
        System("x", (Variable("x", "1"),), LinearDelayParams(), (Mode("run", linear_delay_rhs),))
    with pytest.raises(ConfigError, match="arguments"):
        Mode("run", numba.njit(lambda t, x, p, dx: None))
    with pytest.raises(ConfigError, match="lag"):
        System("x", (Variable("x", "1"),), LinearDelayParams(), (Mode("run", linear_delay_rhs),),
               delays=(Delay(0, lag=-1.0),))
