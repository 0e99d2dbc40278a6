"""The fixed-step ensemble engine: order, events, delays, agreement with solve(), determinism."""

import numba
import numpy as np
import pytest

from rigdyn.core.random import uniform
from rigdyn.core.system import System, Variable
from rigdyn.errors import ConfigError, Status
from rigdyn.examples.driven_pendulum import driven_pendulum
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.solve import solve
from systems import (BallParams, bouncing_ball, delay_equation, delay_solution, exp_delay_equation,
                     oscillator)


def _order(steps, errors):
    return np.polyfit(np.log(steps), np.log(errors), 1)[0]


def test_rk4_fourth_order_convergence():
    steps = np.array([0.1, 0.05, 0.025, 0.0125])
    errors = []
    for h in steps:
        r = simulate_ensemble(oscillator(), [[1.0, 0.0]], (0.0, 4.0), h, save_every=int(round(4.0 / h)))
        errors.append(np.hypot(r.x_final[0, 0] - np.cos(8.0), r.x_final[0, 1] / 2 + np.sin(8.0)))
    assert abs(_order(steps, errors) - 4.0) < 0.2


def test_delay_equation_at_the_fixed_steps_order():
    """On y' = -e^-1 y(t - 1), y = e^-t, history interpolation included, the error falls as h^4.

    (On y' = -y(t - 1) with y = 1 before 0 RK4 is exact: the solution is piecewise cubic on [0, 4]
    at most up to the degree RK4 and the Hermite history integrate exactly; checked too.)"""
    steps = np.array([0.2, 0.1, 0.05, 0.025])
    errors = [abs(simulate_ensemble(exp_delay_equation(), [[1.0]], (0.0, 4.0), h).x_final[0, 0] - np.exp(-4.0))
              for h in steps]
    assert abs(_order(steps, errors) - 4.0) < 0.2
    piecewise = simulate_ensemble(delay_equation(), [[1.0]], (0.0, 4.0), 0.05)
    assert abs(piecewise.x_final[0, 0] - delay_solution(4.0)) < 1e-8


def test_impacts_located_inside_steps():
    r = simulate_ensemble(bouncing_ball(BallParams(restitution=0.9)), [[1.0, 0.0]], (0.0, 8.0), 0.01)
    assert r.n_events[0] >= 20
    # between impacts the flight is a parabola, which RK4 integrates exactly: the located times are exact
    sol = solve(bouncing_ball(BallParams(restitution=0.9)), [1.0, 0.0], (0.0, 8.0), rtol=1e-10, atol=1e-12)
    assert r.n_events[0] == len(sol.event_t)
    assert abs(r.x_final[0, 0] - sol.x[-1, 0]) < 1e-8


def test_ensemble_reproduces_solve_on_the_driven_pendulum():
    """100 random members, 20 s: RK4 at 1 ms against DP5 at tight tolerance."""
    rng = np.random.default_rng(1)
    x0 = np.column_stack([rng.uniform(-np.pi, np.pi, 100), rng.uniform(-1, 1, 100)])
    r = simulate_ensemble(driven_pendulum(), x0, (0.0, 20.0), 1e-3, save_every=20000)
    reference = np.array([solve(driven_pendulum(), x, (0.0, 20.0), save_at=[20.0], rtol=1e-11, atol=1e-12).x[-1]
                          for x in x0])
    assert np.max(np.abs(r.x_final - reference)) < 1e-7  # RK4 global error ~ (1e-3)^4 times growth


@numba.njit
def noisy_inputs(t, x, xd, z, p, u):
    u[0] = z[0]


@numba.njit
def noisy_sample(k, t, x, xd, z, p, key):
    z[0] = 0.1 * (2.0 * uniform(key, 0, k) - 1.0)  # torque noise refreshed every sample


def noisy_pendulum() -> System:
    base = driven_pendulum()
    return System(base.name + "_noisy", base.states, base.params, base.modes, inputs=base.inputs,
                  discrete=(Variable("noise", "rad/s^2"),), input_law=noisy_inputs, sample=noisy_sample,
                  sample_period=0.01)


@pytest.mark.parametrize("workers,chunk", [(1, 7), (2, 1), (2, 64)])
def test_same_seed_same_arrays_whatever_threads_and_chunks(workers, chunk):
    x0 = np.column_stack([np.linspace(-1, 1, 50), np.zeros(50)])
    reference = simulate_ensemble(noisy_pendulum(), x0, (0.0, 10.0), 1e-3, seed=7, save_every=1000,
                                  workers=1, chunk_size=50)
    other = simulate_ensemble(noisy_pendulum(), x0, (0.0, 10.0), 1e-3, seed=7, save_every=1000,
                              workers=workers, chunk_size=chunk)
    assert np.array_equal(reference.x, other.x)
    different = simulate_ensemble(noisy_pendulum(), x0, (0.0, 10.0), 1e-3, seed=8, save_every=1000)
    assert not np.array_equal(reference.x, different.x)


def test_a_chunk_draws_what_the_whole_ensemble_draws():
    x0 = np.column_stack([np.linspace(-1, 1, 20), np.zeros(20)])
    whole = simulate_ensemble(noisy_pendulum(), x0, (0.0, 5.0), 1e-3, seed=3, save_every=5000)
    part = simulate_ensemble(noisy_pendulum(), x0[12:], (0.0, 5.0), 1e-3, seed=3, save_every=5000,
                             member_index=np.arange(12, 20))
    assert np.array_equal(whole.x_final[12:], part.x_final)


def test_member_status_and_dataset():
    r = simulate_ensemble(bouncing_ball(), [[1.0, 0.0], [2.0, 0.0]], (0.0, 10.0), 1e-3, save_every=100,
                          max_event_rate=1e3)
    assert list(r.status) == [Status.EVENT_CAP, Status.EVENT_CAP]
    ds = r.to_xarray()
    assert ds["height"].attrs["units"] == "m" and ds["time"].attrs["units"] == "s"
    assert ds.attrs["seed"] == 0 and "restitution" in ds.attrs["parameters"]


def test_bad_ensemble_arguments():
    with pytest.raises(ConfigError, match="dt"):
        simulate_ensemble(oscillator(), [[1.0, 0.0]], (0.0, 1.0), -1.0)
    with pytest.raises(ConfigError, match="chunk_size"):
        simulate_ensemble(oscillator(), [[1.0, 0.0]], (0.0, 1.0), 0.1, chunk_size=0)
    with pytest.raises(ConfigError, match="x0"):
        simulate_ensemble(oscillator(), [[1.0]], (0.0, 1.0), 0.1)
