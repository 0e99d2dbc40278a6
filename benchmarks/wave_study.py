"""The full Fig. 6.23 study (6 cases x 1000 realisations x uncontrolled and controlled, 100 s at 1 ms) against
a scipy estimate for the same trajectories.

    python benchmarks/wave_study.py [--realisations 1000] [--scipy-members 2] [--workers N] [--rtol 1e-8]

rigdyn: :func:`rigdyn.pendulum.study.run_study` in memory (chunked jobs, on-the-fly summaries, no time
series kept), after a small call that compiles or loads the kernels (timed separately). Cost per
trajectory is the wall time over the 12 000 trajectories; per step it counts every RK4 step the lanes
integrated (the controlled runs' predictions and repeated push intervals included).

scipy: what a user would write, ``solve_ivp`` (RK45) on the non-dimensional Eq. 6.15 with the wave summed
with ``cos`` per component, for the first ``--scipy-members`` realisations of each case (their phases and
initial states are the study's), uncontrolled, over the full 100 s. Its time per trajectory is
extrapolated to the study: x 1000 uncontrolled plus x 1000 controlled, the controlled ones weighted by
the study's own ratio of integrated steps (controlled / uncontrolled: the predictions), as if scipy ran
each prediction as one more solve. Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np
from scipy.integrate import solve_ivp

from rigdyn.pendulum.study import CASES, WaveStudyConfig, run_study
from rigdyn.pendulum.waves import initial_states, member_phases


def nondimensional_wave_rhs(gamma: float, amp2: np.ndarray, nu: np.ndarray, phi: np.ndarray):
    """Eq. 6.15 uncontrolled, y''(tau) = -sum A_k cos(nu_k tau + phi_k) summed with cos: a user's rhs."""
    def rhs(tau, s):
        return [s[1], -gamma * s[1] - (1.0 - np.dot(amp2, np.cos(nu * tau + phi))) * math.sin(s[0])]
    return rhs


def scipy_seconds(config: WaveStudyConfig, case: str, members: int, rtol: float) -> tuple[float, float]:
    """Mean wall time [s] of one uncontrolled 100 s trajectory with solve_ivp, and its mean R."""
    case_config = config.case_config(case)
    wave = case_config.wave()
    b, nu = wave.components.amplitude, wave.components.frequency
    index = np.arange(members)
    phases, x0 = member_phases(config.seed, index, b.size), initial_states(config.seed, index)
    tau2 = wave.natural_frequency * config.duration_s
    amp2 = b * nu**2
    start = time.perf_counter()
    rotation = []
    for phi, x in zip(phases, x0):
        sol = solve_ivp(nondimensional_wave_rhs(config.gamma, amp2, nu, phi), (0.0, tau2), x, rtol=rtol, atol=rtol * 1e-2, t_eval=[tau2])
        rotation.append(abs(sol.y[0, -1] - x[0]) / (2.0 * tau2))
    return (time.perf_counter() - start) / members, float(np.mean(rotation))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--realisations", type=int, default=1000)
    parser.add_argument("--scipy-members", type=int, default=2)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--rtol", type=float, default=1e-8)
    args = parser.parse_args()
    workers = args.workers or numba.config.NUMBA_NUM_THREADS
    config = WaveStudyConfig(realisations=args.realisations, examples=0)

    start = time.perf_counter()
    run_study(WaveStudyConfig(realisations=2, duration_s=0.1, examples=0, bootstrap=10), workers=workers)
    compile_s = time.perf_counter() - start

    start = time.perf_counter()
    ds = run_study(config, workers=workers)
    wall = time.perf_counter() - start
    trajectories = 2 * len(CASES) * args.realisations
    steps = ds["steps"].sum(("member",))  # (case, variant)
    total_steps = int(steps.sum())

    print(f"workload: Fig. 6.23 study, {len(CASES)} cases x {args.realisations} realisations x 2 (uncontrolled, "
          f"controlled), {config.duration_s:.0f} s at {config.step_s * 1e3:g} ms, {workers} threads")
    print(f"compile or load (first call):  {compile_s:8.2f} s")
    print(f"rigdyn study, wall:            {wall:8.2f} s   (jobs {float(ds['seconds'].sum()):.2f} s; "
          f"summaries, PDFs and bootstrap the rest)")
    print(f"per trajectory:                {wall / trajectories * 1e3:8.3f} ms wall "
          f"({wall * workers / trajectories * 1e3:.3f} ms of one core)")
    print(f"RK4 steps integrated:          {total_steps / 1e9:8.3f} G  "
          f"({total_steps / wall / 1e6:.0f} M steps/s, {wall * workers / total_steps * 1e9:.1f} ns per step per core)")
    scipy_total = 0.0
    for case in CASES:
        per, mean_r = scipy_seconds(config, case, args.scipy_members, args.rtol)
        ratio = float(steps.sel(case=case, variant="controlled") / steps.sel(case=case, variant="uncontrolled"))
        case_total = per * args.realisations * (1.0 + ratio)
        scipy_total += case_total
        print(f"  case {case}: rigdyn {float(ds['seconds'].sel(case=case)):6.2f} s; scipy RK45 rtol {args.rtol:g}: "
              f"{per:6.2f} s per trajectory (R = {mean_r:.3f} over {args.scipy_members}), controlled/uncontrolled "
              f"steps {ratio:.3f} -> {case_total / 60:7.1f} min for the case")
    print(f"scipy solve_ivp loop (extrap.):{scipy_total:8.0f} s   ({scipy_total / 3600:.2f} h on one core; "
          f"{scipy_total / trajectories:.2f} s per trajectory)")
    print(f"ratio scipy (one core) / rigdyn wall: {scipy_total / wall:8.0f}")


if __name__ == "__main__":
    main()
