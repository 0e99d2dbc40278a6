"""A sweep over the drill-string's actuator delay compiles once (issue 13, "delays as data").

The delay is a parameter value of the loop ("actuator.delay"), read at run time: after the first
run, 20 delays on both integrators compile nothing (numba's compile events) and build no new module.
A delay of 0 is one of the values: the integrators then read the present state, and the loop runs
as the one built without a delay, bit for bit.
"""

import numpy as np
from numba.core import event

from rigdyn.core.closed_loop import Actuator, closed_loop
from rigdyn.drillstring.control import (drill_loop, loop_initial_discrete, loop_initial_state, switching_times,
                                        top_drive_controller)
from rigdyn.drillstring.models import two_dof
from rigdyn.drillstring.presets import ACTUATOR_FLOOR, fig_4_8_params, smc_case
from rigdyn.integrate import assemble
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.solve import solve

DELAYS = np.roll(np.linspace(0.0, 1.0, 20), -1)  # [s]: 0.0526 ... 1.0, then 0
DURATION = 3.0  # [s]; the controller switches on at 0.5 s


def _runs(delay: float, loop=None):
    controller = smc_case(1, switch_on=0.5, floor=ACTUATOR_FLOOR)
    loop = loop or drill_loop(fig_4_8_params(), controller, delay=delay)
    x0 = loop_initial_state(loop, (1.0, 0.0, 1.0))
    z0 = loop_initial_discrete(controller)
    stops = [s for s in switching_times(controller, delay) if 0 < s < DURATION]
    sol = solve(loop, x0, (0.0, DURATION), save_at=[DURATION], z0=z0, tstops=stops, rtol=1e-8, atol=1e-10)
    ens = simulate_ensemble(loop, x0, (0.0, DURATION), 1e-3, z0=z0, save_every=1000)
    return sol, ens


def test_a_sweep_over_the_actuator_delay_compiles_once():
    _runs(DELAYS[0])
    modules = len(assemble._MODULES)
    with event.install_recorder("numba:compile") as recorder:
        finals = [_runs(d) for d in DELAYS[1:]]
    assert sum(1 for _, e in recorder.buffer if e.is_start) == 0
    assert len(assemble._MODULES) == modules
    adaptive = np.array([sol.x[-1, :3] for sol, _ in finals])
    fixed = np.array([ens.x_final[0, :3] for _, ens in finals])
    assert all(sol.status == 0 for sol, _ in finals) and all(ens.status[0] == 0 for _, ens in finals)
    assert np.max(np.abs(adaptive - fixed)) < 1e-4  # the engines agree on every delay
    assert len(np.unique(adaptive[:, 0].round(6))) == len(DELAYS) - 1  # and every delay acts on the motor


def test_no_delay_on_the_delayed_loop_is_the_loop_without_one():
    shared = drill_loop(fig_4_8_params(), smc_case(1, switch_on=0.5, floor=ACTUATOR_FLOOR), delay=0.0)
    undelayed = closed_loop(two_dof(), top_drive_controller(), Actuator(delay=0.0)).with_params(shared.params)
    assert shared.delays and not undelayed.delays and shared.structure() != undelayed.structure()
    (sol_a, ens_a), (sol_b, ens_b) = _runs(0.0, shared), _runs(0.0, undelayed)
    assert len(sol_a.event_t) >= 2 and sol_a.ok and np.all(ens_a.status == 0)
    assert np.array_equal(sol_a.x, sol_b.x) and np.array_equal(sol_a.event_t, sol_b.event_t)
    assert sol_a.n_steps == sol_b.n_steps
    assert np.array_equal(ens_a.x, ens_b.x) and np.array_equal(ens_a.n_events, ens_b.n_events)
