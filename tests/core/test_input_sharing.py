"""The fixed-step engine's shortcuts for closed loops change no numbers.

A delayed or held command reads the loop state only through its delayed copies (or the held value),
so closed_loop declares ``inputs_read_state`` / ``inputs_read_delays`` False and the engine computes
the inputs once per time point, locates a shared lag once for all delays, and looks the delays of a
held command up only at the samples. The same loop with the flags set back (and a lags kernel, which
makes the engine locate every delay on its own) runs the plain path: every stage computes everything.
"""

import dataclasses
from dataclasses import dataclass

import numba
import numpy as np

from rigdyn.core.closed_loop import Controller, closed_loop
from rigdyn.core.system import Delay, Mode, Params, System, Variable
from rigdyn.drillstring.control import SlidingModeParams, drill_loop, loop_initial_state
from rigdyn.drillstring.presets import ACTUATOR_DELAY, ACTUATOR_FLOOR, fig_4_8_params, smc_case
from rigdyn.integrate.assemble import shared_lag_index
from rigdyn.integrate.ensemble import simulate_ensemble


@numba.njit
def actuator_lags(t, x, z, p, out):
    for i in range(out.shape[0]):
        out[i] = 0.4


def test_delayed_command_computed_once_per_time_point_gives_the_same_run():
    """Two W5 members over 40 s (stick-slip events, switch-on at 30 s, the delay acting from 30.4 s)."""
    loop = drill_loop(fig_4_8_params(), smc_case(1, floor=ACTUATOR_FLOOR), delay=ACTUATOR_DELAY)
    assert not loop.inputs_read_state and loop.inputs_read_delays
    assert shared_lag_index(loop) == loop.params.index("actuator.delay")
    assert loop.params.to_array()[shared_lag_index(loop)] == ACTUATOR_DELAY
    plain = dataclasses.replace(loop, inputs_read_state=True, lags=actuator_lags)
    assert shared_lag_index(plain) == -1
    rows = np.repeat(loop.params.to_array()[None, :], 2, axis=0)
    offset = len(loop.params.plant.to_array())
    rows[:, offset + SlidingModeParams.index("target_speed")] = [3.1, 5.0]
    rows[:, offset + SlidingModeParams.index("surface_gain")] = [0.8, 1.0]
    x0 = np.repeat(loop_initial_state(loop)[None, :], 2, axis=0)
    fast, slow = (simulate_ensemble(s, x0, (0.0, 40.0), 1e-3, params=rows, save_every=100) for s in (loop, plain))
    assert np.all(fast.n_events == slow.n_events) and np.all(fast.n_events >= 8)
    assert np.array_equal(fast.mode, slow.mode) and np.all(fast.status == 0)
    # the end-of-step inputs serve at t_a + (t_b - t_a), which may differ from t_b in the last bit
    assert np.max(np.abs(fast.x - slow.x)) < 1e-12


@dataclass(frozen=True)
class EchoParams(Params):
    gain: float = 1.0  # [1/s]


@numba.njit
def integrator_rhs(t, x, u, p, dx):
    dx[0] = u[0]


@numba.njit
def echo_command(t, y, yd, xc, zc, pc, out):
    out[0] = -pc[0] * yd[0]


def test_held_command_reads_its_delays_only_at_the_samples_and_gives_the_same_run():
    """x' = u with u = -x(t - 0.5), sampled every 0.1 s: the delay serves only the sample."""
    plant = System("integrator", (Variable("x", "1"),), EchoParams(), (Mode("run", integrator_rhs),),
                   inputs=(Variable("rate", "1/s"),))
    controller = Controller("echo", EchoParams(), echo_command, delays=(Delay(0, 0.5),), sample_period=0.1)
    loop = closed_loop(plant, controller)
    assert not loop.inputs_read_state and not loop.inputs_read_delays
    plain = dataclasses.replace(loop, inputs_read_state=True, inputs_read_delays=True)
    fast, slow = (simulate_ensemble(s, [[1.0], [0.5]], (0.0, 5.0), 0.01) for s in (loop, plain))
    assert np.array_equal(fast.x, slow.x) and np.all(fast.status == 0)
    assert abs(fast.x_final[0, 0]) < 1.0  # the delayed feedback acted
