"""A sweep over the drill-string's actuator delay compiles once (issue 13, "delays as data").

The delay is a parameter value of the loop ("actuator.delay"), read at run time: after the first
run, 20 delays on both integrators compile nothing (numba's compile events) and build no new module.
"""

import numpy as np
from numba.core import event

from rigdyn.drillstring.control import drill_loop, loop_initial_discrete, loop_initial_state, switching_times
from rigdyn.drillstring.presets import ACTUATOR_FLOOR, fig_4_8_params, smc_case
from rigdyn.integrate import assemble
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.solve import solve

DELAYS = np.linspace(0.05, 1.0, 20)  # [s]
DURATION = 3.0  # [s]; the controller switches on at 0.5 s


def _runs(delay: float):
    controller = smc_case(1, switch_on=0.5, floor=ACTUATOR_FLOOR)
    loop = drill_loop(fig_4_8_params(), controller, delay=delay)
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
