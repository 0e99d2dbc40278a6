"""Writes regression_values.json: reference numbers of the pendulum ensembles, for test_regression.py.

    python tests/pendulum/regression_values.py [--out tests/pendulum/regression_values.json]

The values were generated once, before the vector-lane basins and the lane-module split, at commit
a28420a: the wave-excited pendulum through ``run_wave_pendulums`` (Fig. 6.23 case c wave, 32 members,
20 s at 1 ms, both variants), and the Fig. 6.3 basin labels through the generic ensemble engine
(``rigdyn.analysis.basins.basins_of_attraction`` on the SI model, 24 x 24 grid, 150 periods x 100 RK4
steps, 16 + 1 stroboscopic samples, 2 extension rounds). Rerunning this script on later code shows
what the later code gives; it does not update the reference unless you copy its output over the file.
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import numpy as np

from rigdyn.analysis.basins import basins_of_attraction
from rigdyn.analysis.rotation import MOTION_NAMES, classify_motion, motion_features
from rigdyn.pendulum import presets
from rigdyn.pendulum.basins import cell_centres
from rigdyn.pendulum.model import OMEGA, THETA, PendulumRigParams, harmonic_forcing, initial_state, pendulum_system
from rigdyn.pendulum.predictive import run_wave_pendulums
from rigdyn.pendulum.study import WaveStudyConfig
from rigdyn.pendulum.waves import initial_states, member_phases

WAVE = {"case": "c", "members": 32, "duration_s": 20.0, "step_s": 1e-3, "seed": 0}
BASINS = {"n": 24, "gamma": 0.01, "w": 2.0, "p_values": [0.08, 0.2], "periods": 150, "steps_per_period": 100,
          "record": 17, "extend": 2, "rest_amplitude": 0.1, "velocity_max": 3.0}


def wave_values() -> dict:
    config = WaveStudyConfig(duration_s=WAVE["duration_s"], step_s=WAVE["step_s"], seed=WAVE["seed"])
    case = config.case_config(WAVE["case"])
    wave = case.wave()
    index = np.arange(WAVE["members"])
    runs = run_wave_pendulums(wave, member_phases(WAVE["seed"], index, wave.components.components),
                              initial_states(WAVE["seed"], index), case.controller(), step_s=WAVE["step_s"],
                              duration_s=WAVE["duration_s"])
    return {"rotation": runs.rotation.tolist(), "theta_end": runs.theta_end.tolist(),
            "pushes": runs.pushes.tolist()}


def basin_values() -> dict:
    pendulum = presets.rig(BASINS["gamma"])
    w_n = pendulum.natural_frequency
    theta, velocity = cell_centres(BASINS["n"], BASINS["n"], BASINS["velocity_max"])
    labels = {}
    for p in BASINS["p_values"]:
        forcing = harmonic_forcing(p, w=BASINS["w"], pendulum=pendulum)
        period = 1.0 / forcing.frequency
        basins = basins_of_attraction(
            pendulum_system(pendulum, forcing), initial_state(0.0, 0.0, forcing),
            {OMEGA: velocity * w_n, THETA: theta}, (0.0, BASINS["periods"] * period),
            period / BASINS["steps_per_period"],
            featurize=lambda t, x: motion_features(x[..., THETA], x[..., OMEGA], w_n),
            group=lambda f: classify_motion(f, rest_amplitude=BASINS["rest_amplitude"]), names=MOTION_NAMES,
            save_every=BASINS["steps_per_period"], record=BASINS["record"],
            params=PendulumRigParams(pendulum, forcing).to_array(), extend=BASINS["extend"])
        labels[str(p)] = basins.labels.tolist()
    return labels


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).with_name("regression_values.json"))
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).parent).stdout.strip()
    values = {"provenance": {"generated_by": "tests/pendulum/regression_values.py", "commit": commit,
                             "wave": WAVE, "basins": BASINS,
                             "units": {"rotation": "1", "theta_end": "rad", "labels": "basin label, -1 other"}},
              "wave": wave_values(), "basins": basin_values()}
    args.out.write_text(json.dumps(values, indent=1) + "\n")


if __name__ == "__main__":
    main()
