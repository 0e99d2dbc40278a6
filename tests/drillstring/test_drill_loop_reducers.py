"""The delayed sliding-mode loop (workload W5's members) summarised in the engine: the same limit-cycle
range, event counts and stick times as post-processing its saved trajectory."""

import numpy as np

from rigdyn.drillstring.control import SlidingModeParams, drill_loop, loop_initial_state
from rigdyn.drillstring.presets import ACTUATOR_DELAY, ACTUATOR_FLOOR, fig_4_8_params, smc_case
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.reducers import EventCounts, ModeTimes, Window


def test_loop_summaries_equal_the_saved_trajectorys():
    loop = drill_loop(fig_4_8_params(), smc_case(1, floor=ACTUATOR_FLOOR), delay=ACTUATOR_DELAY)
    rows = np.repeat(loop.params.to_array()[None, :], 4, axis=0)
    offset = len(loop.params.plant.to_array())
    rows[:, offset + SlidingModeParams.index("target_speed")] = [2.5, 3.5, 4.5, 6.0]
    x0 = np.repeat(loop_initial_state(loop)[None, :], 4, axis=0)
    start, every, duration, dt = 30.5, 10, 34.0, 1e-3
    reducers = [Window("bit_speed", start=start, every=every), ModeTimes(start=start), EventCounts()]
    ens = simulate_ensemble(loop, x0, (0.0, duration), dt, params=rows, reducers=reducers, save_every=1)
    tail = ens["bit_speed"][ens.t >= start - 1e-9][::every]
    s = ens.summaries
    assert np.array_equal(s["bit_speed_max"].values - s["bit_speed_min"].values, tail.max(axis=0) - tail.min(axis=0))
    assert np.array_equal(s["event_count"].values.sum(axis=1), ens.n_events)
    # time stuck from the saved modes: within a step per stick phase of the exact (event-timed) one
    stuck = (ens.mode[ens.t >= start - 1e-9][:-1] == loop.mode_index("stick")).sum(axis=0) * dt
    phases = s["event_count"].values[:, [g.name for g in loop.guards].index("stop")] + 1
    assert np.all(np.abs(s["mode_time"].values[:, 0] - stuck) <= phases * dt)
    np.testing.assert_allclose(s["mode_time"].values.sum(axis=1), duration - start, rtol=1e-12)
