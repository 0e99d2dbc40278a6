"""Wall time of the Table 5.3 sweep (workload W4) on the compiled event-accurate integrator, against scipy.

    python benchmarks/rotor_sweep.py [--quick] [--workers N] [--scipy-steps 75.0,82.3,84.5]

1. Runs ``rigdyn reproduce table5.3`` (upward and downward sweeps, default or quick config) in this
   process, after a one-step sweep that compiles or loads the kernels (timed apart as the compile time),
   and prints the wall and CPU time, the number of sweep steps, the time per step and the windows.
   ``run_w4`` is the same measurement as a function, for ``benchmarks/run.py``.
2. Integrates a few single steps (300 + 100 forcing periods from the linear steady state) both with
   ``rigdyn.solve`` and with scipy ``solve_ivp`` events (``tests/rotor/scipy_rotor.py``, RK45 at the
   same tolerances, the same physics and switching rule), and extrapolates scipy's time to the whole
   sweep by the ratio of the two on those steps. Nothing here is asserted; see the printed table.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "rotor"))

import scipy_rotor  # noqa: E402

from rigdyn.integrate.solve import solve  # noqa: E402
from rigdyn.rotor import jeffcott_rotor, linear_steady_state, table_5_2  # noqa: E402
from rigdyn.scenarios import registry  # noqa: E402
from rigdyn.rotor.twin import twin_lyapunov  # noqa: E402
from rigdyn.scenarios.rotor_fig5_14 import grid  # noqa: E402

WINDOW_ENDS = ("no_impact_to", "period3_from", "period3_to", "period2_from", "period2_to", "period1_from",
               "period1_to", "down_period3_lowest", "down_period3_highest", "down_period2_lowest",
               "down_period2_highest", "down_period1_lowest", "down_period1_highest")


def _cpu_s() -> float:
    """CPU time [s] of this process and of its finished children (the sweep's workers)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def compile_kernels() -> None:
    """Compile (or load from the cache) the sweep's two integrators: the rotor's and its twin's."""
    params = table_5_2(omega=82.2)
    T = 2 * math.pi / params.omega
    x0 = linear_steady_state(params)
    solve(jeffcott_rotor(params), x0, (0.0, T), save_at=[T])
    twin_lyapunov(jeffcott_rotor(params), x0, T, 1, states=("x_r", "y_r"), scales=(params.gamma, params.gamma))


def run_w4(quick: bool, workers: int | None = None) -> dict:
    """W4: ``rigdyn reproduce table5.3`` (``--quick`` if ``quick``) in this process.

    Returns
    -------
    dict
        wall_s: the reproduce run [s] (kernels compiled or loaded beforehand); compile_s: a one-step
        sweep with the scenario's settings that compiles or loads the kernels [s]; cpu_s: CPU time of the
        run, workers included [s]; steps: sweep steps (both directions); result: the window ends
        [rad/s] (``WINDOW_ENDS``) and the gap's chaotic fraction, from the run's summary.
    """
    from rigdyn.cli import cli

    scenario = registry.get("table5.3")
    config = scenario.quick_config() if quick else scenario.Config()
    start = time.perf_counter()
    compile_kernels()
    compile_s = time.perf_counter() - start
    out = Path(tempfile.mkdtemp(prefix="rigdyn-w4-"))
    argv = ["reproduce", "table5.3", "--out", str(out)] + (["--quick"] if quick else [])
    argv += ["--workers", str(workers)] if workers else []
    cpu = _cpu_s()
    start = time.perf_counter()
    try:
        cli.main(argv, standalone_mode=False)
    finally:
        wall = time.perf_counter() - start
        cpu = _cpu_s() - cpu
    quantities = json.loads((out / "summary.json").read_text())["scenarios"]["table5.3"]["quantities"]
    shutil.rmtree(out, ignore_errors=True)
    result = {name: quantities[f"{name}_rad_s"]["reproduced"] for name in WINDOW_ENDS}
    result["gap_chaotic_fraction"] = quantities["gap_chaotic_fraction"]["reproduced"]
    return {"wall_s": wall, "compile_s": compile_s, "cpu_s": cpu, "steps": 2 * grid(config.segments).size,
            "result": result}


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
    w4 = run_w4(args.quick, args.workers)
    wall, n_steps = w4["wall_s"], w4["steps"]
    print(f"table5.3 ({'quick' if args.quick else 'default'} config) through rigdyn reproduce, up and down: "
          f"{n_steps} steps, {args.workers} workers, wall {wall:.1f} s, CPU {w4['cpu_s']:.1f} s "
          f"({wall / n_steps * 1e3:.1f} ms wall and {w4['cpu_s'] / n_steps * 1e3:.1f} ms CPU per step, incl. "
          f"Lyapunov exponents, the dataset, the figure and the report); compile/load {w4['compile_s']:.1f} s")
    print("windows [rad/s]: " + ", ".join(f"{k} {v:.2f}" for k, v in w4["result"].items() if k in WINDOW_ENDS)
          + f"; gap chaotic fraction {w4['result']['gap_chaotic_fraction']:.3f}")
    rows = one_step_times([float(w) for w in args.scipy_steps.split(",")], config)
    print(f"\none step = {config.sweep.transient_periods} + {config.sweep.sampling_periods} periods, "
          f"rtol {config.sweep.rtol:g}, atol {config.sweep.atol:g}")
    print(f"{'omega':>8} {'rigdyn [s]':>11} {'scipy [s]':>10} {'ratio':>7} {'events':>7} {'scipy ev':>8}")
    for w, a, b, na, nb in rows:
        print(f"{w:8.2f} {a:11.3f} {b:10.2f} {b / a:7.0f} {na:7d} {nb:8d}")
    ours = sum(r[1] for r in rows) / len(rows)
    theirs = sum(r[2] for r in rows) / len(rows)
    print(f"\nmean per full step on these speeds: rigdyn {ours * 1e3:.0f} ms, scipy {theirs:.2f} s "
          f"({theirs / ours:.0f}x)")
    print(f"extrapolated to the {n_steps} steps: scipy {theirs * n_steps / 60:.0f} min on one core "
          f"({theirs * n_steps / 60 / args.workers:.0f} min on {args.workers}), rigdyn {wall:.0f} s measured "
          f"on {args.workers} workers (the sweep ends the transient of settled steps early; the single steps "
          "here run the whole transient and window)")


if __name__ == "__main__":
    main()
