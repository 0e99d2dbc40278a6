"""Wall time of the Table 5.3 sweep on the compiled event-accurate integrator, against scipy.

    python benchmarks/rotor_sweep.py [--quick] [--workers N] [--scipy-steps 75.0,82.3,84.5]

1. Runs the ``table5.3`` scenario's sweeps (upward and downward, default or quick config) and prints
   the wall time, the number of steps and the time per step.
2. Integrates a few single steps (300 + 100 forcing periods from the linear steady state) both with
   ``rigdyn.solve`` and with scipy ``solve_ivp`` events (``tests/rotor/scipy_rotor.py``, RK45 at the
   same tolerances, the same physics and switching rule), and extrapolates scipy's time to the whole
   sweep by the ratio of the two on those steps. Nothing here is asserted; see the printed table.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "rotor"))

import scipy_rotor  # noqa: E402

from rigdyn.integrate.solve import solve  # noqa: E402
from rigdyn.rotor import jeffcott_rotor, linear_steady_state, table_5_2  # noqa: E402
from rigdyn.scenarios import registry  # noqa: E402
from rigdyn.scenarios.rotor_fig5_14 import grid  # noqa: E402


def one_step_times(omegas, config) -> list[tuple[float, float, float, int]]:
    """(omega, rigdyn seconds, scipy seconds, events) for one sweep step at each omega."""
    s = config.sweep
    rows = []
    for w in omegas:
        p = table_5_2(omega=w)
        T = 2 * math.pi / w
        t_end = (s.transient_periods + s.sampling_periods) * T
        x0 = linear_steady_state(p)
        system = jeffcott_rotor(p)
        solve(system, x0, (0, T), save_at=[T])  # compiled (or loaded) outside the timing
        start = time.perf_counter()
        ours = solve(system, x0, (0, t_end), save_at=T * np.arange(s.transient_periods + 1,
                                                                  s.transient_periods + s.sampling_periods + 1),
                     rtol=s.rtol, atol=s.atol)
        t_ours = time.perf_counter() - start
        start = time.perf_counter()
        times, kinds, _, _ = scipy_rotor.run(p, x0[:4], t_end, ring0=x0[4:6], t_sep=-x0[6], rtol=s.rtol,
                                             atol=s.atol, method="RK45")
        t_scipy = time.perf_counter() - start
        rows.append((w, t_ours, t_scipy, len(ours.event_t), len(times)))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the scenario's quick config")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scipy-steps", default="75.0,82.3,84.5", help="speeds [rad/s] timed with scipy")
    args = parser.parse_args()
    scenario = registry.get("table5.3")
    config = scenario.quick_config() if args.quick else scenario.Config()
    n_steps = 2 * grid(config.segments).size
    start = time.perf_counter()
    scenario.run(config, workers=args.workers)
    wall = time.perf_counter() - start
    print(f"table5.3 sweep ({'quick' if args.quick else 'default'} config), up and down: {n_steps} steps, "
          f"{args.workers} workers, wall {wall:.1f} s ({wall / n_steps * 1e3:.1f} ms per step, incl. "
          "Lyapunov exponents of the non-periodic steps)")
    rows = one_step_times([float(w) for w in args.scipy_steps.split(",")], config)
    print(f"\none step = {config.sweep.transient_periods} + {config.sweep.sampling_periods} periods, "
          f"rtol {config.sweep.rtol:g}, atol {config.sweep.atol:g}")
    print(f"{'omega':>8} {'rigdyn [s]':>11} {'scipy [s]':>10} {'ratio':>7} {'events':>7} {'scipy ev':>8}")
    for w, a, b, na, nb in rows:
        print(f"{w:8.2f} {a:11.3f} {b:10.2f} {b / a:7.0f} {na:7d} {nb:8d}")
    ours = sum(r[1] for r in rows) / len(rows)
    theirs = sum(r[2] for r in rows) / len(rows)
    print(f"\nmean per step on these speeds: rigdyn {ours * 1e3:.0f} ms, scipy {theirs:.2f} s "
          f"({theirs / ours:.0f}x)")
    print(f"extrapolated to the {n_steps} steps: scipy {theirs * n_steps / 60:.0f} min on one core "
          f"({theirs * n_steps / 60 / args.workers:.0f} min on {args.workers}), rigdyn {wall:.0f} s measured "
          f"on {args.workers} workers (rigdyn's sweep also stores dense output and Lyapunov exponents)")


if __name__ == "__main__":
    main()
