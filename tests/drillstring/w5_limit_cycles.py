"""Writes w5_limit_cycles.json: limit cycles of W5 members, for test_w5_regression.py.

    python tests/drillstring/w5_limit_cycles.py [--out tests/drillstring/w5_limit_cycles.json]

W5 is the drill-string ensemble of ``benchmarks/drill_ensemble.py``: the Fig. 4.8 rig under the
sliding-mode controller (case 1 gains, on at 30 s) with the motor's 0.4 s delay and 22.62 N m floor,
members differing in w_d and lambda. For four members of its grid this records the peak-to-peak bit
speed [rad/s] over 70-90 s from the fixed-step engine at the spec's step, 1e-3 s, and at a quarter of
it; their difference estimates the discretisation error of the 1e-3 s values, from which the test
takes its tolerance.

The reference was generated once, with the engine as it was before the W5 speed-up (every loop state
delayed through its own ring-buffer lookup, the command evaluated at every stage). Rerunning this
script on later code shows what the later code gives; it does not update the reference unless you
copy its output over the file.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from rigdyn.drillstring.control import SlidingModeParams, drill_loop, loop_initial_state
from rigdyn.drillstring.presets import ACTUATOR_DELAY, ACTUATOR_FLOOR, fig_4_8_params, smc_case
from rigdyn.integrate.ensemble import simulate_ensemble

MEMBERS = ((2.5, 0.3), (3.1, 0.8), (5.0, 1.0), (6.0, 1.5))  # (w_d [rad/s], lambda [1/s])
DURATION_S, WINDOW_S, STEP_S, SAVE_S = 90.0, 20.0, 1e-3, 0.01


def limit_cycles(members=MEMBERS, step_s: float = STEP_S) -> dict:
    """Peak-to-peak bit speed [rad/s] over the last WINDOW_S of each member, and the run's statuses."""
    loop = drill_loop(fig_4_8_params(), smc_case(1, floor=ACTUATOR_FLOOR), delay=ACTUATOR_DELAY)
    rows = np.repeat(loop.params.to_array()[None, :], len(members), axis=0)
    offset = len(loop.params.plant.to_array())
    rows[:, offset + SlidingModeParams.index("target_speed")] = [m[0] for m in members]
    rows[:, offset + SlidingModeParams.index("surface_gain")] = [m[1] for m in members]
    x0 = np.repeat(loop_initial_state(loop)[None, :], len(members), axis=0)
    ens = simulate_ensemble(loop, x0, (0.0, DURATION_S), step_s, params=rows,
                            save_every=int(round(SAVE_S / step_s)))
    wb = ens["bit_speed"][ens.t >= DURATION_S - WINDOW_S - 1e-9]
    return {"peak_to_peak": (wb.max(axis=0) - wb.min(axis=0)).tolist(), "status": ens.status.tolist()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).with_name("w5_limit_cycles.json"))
    args = parser.parse_args()
    values = {
        "provenance": {
            "generated_by": "tests/drillstring/w5_limit_cycles.py",
            "code": "rigdyn 0.1.0 before the W5 speed-up of the fixed-step engine (per-state delay lookups)",
            "members": [list(m) for m in MEMBERS], "duration_s": DURATION_S, "window_s": WINDOW_S,
            "save_s": SAVE_S, "units": {"peak_to_peak": "rad/s"},
        },
        "step_s": {str(STEP_S): limit_cycles(step_s=STEP_S), str(STEP_S / 4): limit_cycles(step_s=STEP_S / 4)},
    }
    args.out.write_text(json.dumps(values, indent=1) + "\n")


if __name__ == "__main__":
    main()
