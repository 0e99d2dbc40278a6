"""Make the synthetic stick-slip record ``src/rigdyn/data/records/stick_slip_2dof.csv``.

The 2-DOF drill-string model of Fig. 4.8 (thesis Eqs 4.16-4.18; every setting the fig4.8 default)
with the BHA inertia J = 1.13 kg m^2 runs from rest under the constant motor torque 39.57 N m. The
record keeps 60 s of the settled stick-slip (model time 100-160 s, written as record time 0-60 s)
at 100 Hz, with independent Gaussian measurement noise on each channel (standard deviations
0.05 rad/s on the bit speed, 0.01 rad/s on the top speed) drawn from ``numpy.random.default_rng``
seeded with ``--seed``. The `#` lines of the file give the provenance, the truth and the seed.

    python examples/records/make_stick_slip_record.py [--seed 20260417] [--out PATH]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from rigdyn.drillstring.control import SlidingModeParams
from rigdyn.scenarios.drill_common import simulate_loop
from rigdyn.scenarios.drill_open_loop import TwoDofConfig

TRUE_J = 1.13  # BHA inertia of the record [kg m^2]
SETTLE_S = 100.0  # model time dropped before the record starts [s]
DURATION_S = 60.0  # record length [s]
STEP_S = 0.01  # sampling step [s] (100 Hz)
NOISE_RAD_S = {"bit_speed": 0.05, "top_speed": 0.01}  # measurement noise standard deviations [rad/s]
SEED = 20260417
OUT = Path(__file__).resolve().parents[2] / "src" / "rigdyn" / "data" / "records" / "stick_slip_2dof.csv"


def make_record(seed: int = SEED, noise: dict[str, float] = NOISE_RAD_S, *, inertia: float = TRUE_J,
                settle: float = SETTLE_S, duration: float = DURATION_S, step: float = STEP_S):
    """The record as (time [s] from 0, {variable: noisy series [rad/s]}).

    ``noise`` gives each variable's noise standard deviation [rad/s]; ``inertia`` the BHA inertia
    [kg m^2]; ``settle``, ``duration`` and ``step`` [s] the dropped transient, the length and the
    sampling step.
    """
    config = TwoDofConfig.from_dict({"plant": {"bha_inertia_kgm2": inertia}})
    open_loop = SlidingModeParams(open_loop_torque=config.motor_torque_nm)  # no window: the motor gives T_t
    run = simulate_loop(config.plant.params(), open_loop, settle + duration, save_step=step, rtol=config.rtol)
    if run.attrs["status"] != "SUCCESS":
        raise RuntimeError(f"the model run ended with {run.attrs['status']}")
    t = run["time"].values
    kept = t >= settle - 1e-9
    rng = np.random.default_rng(seed)
    series = {name: run[name].values[kept] + rng.normal(0.0, sigma, kept.sum()) for name, sigma in noise.items()}
    return np.round(t[kept] - settle, 9), series


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    t, series = make_record(args.seed)
    header = [
        "Synthetic stick-slip record of the 2-DOF drill-string model (thesis Eqs 4.16-4.18), fig4.8 defaults",
        f"truth: plant.bha_inertia_kgm2 = {TRUE_J} kg m^2; every other setting the fig4.8 default "
        "(motor torque 39.57 N m, W_b = 1.76 kN, Table 3.3 row 1.88 kN in the rad/s reading, J_t = 13.93 kg m^2, "
        "c_t = 11.38 N m s/rad, k = 10 N m/rad, c = 0.005 N m s/rad)",
        f"run from rest; model time {SETTLE_S:g}-{SETTLE_S + DURATION_S:g} s kept and written as time "
        f"0-{DURATION_S:g} s, sampled every {STEP_S:g} s; event-accurate integration, rtol 1e-10",
        "noise: independent Gaussian, standard deviation "
        + ", ".join(f"{sigma:g} rad/s on {name}" for name, sigma in NOISE_RAD_S.items())
        + f"; numpy.random.default_rng(seed), seed = {args.seed}",
        "made by examples/records/make_stick_slip_record.py",
    ]
    lines = [f"# {line}" for line in header]
    lines.append("time [s],bit_speed [rad/s],top_speed [rad/s]")
    lines += [f"{ti:.2f},{wb:.5f},{wt:.5f}" for ti, wb, wt in zip(t, series["bit_speed"], series["top_speed"])]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out} ({len(t)} samples)")


if __name__ == "__main__":
    main()
