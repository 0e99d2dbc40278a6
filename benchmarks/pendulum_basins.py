"""Pendulum basins of attraction: a 500 x 500 grid at p = 0.2 on the ensemble engine, next to scipy.

    python benchmarks/pendulum_basins.py [--n 500] [--p 0.2] [--periods 100] [--steps 100]
                                         [--scipy-members 20] [--workers N]

The grid is Fig. 6.3's (w = 2, gamma = 0.01; theta in [-pi, pi), theta' = omega / w_n in [-3, 3]) at
forcing phase 0. The engine is rigdyn's fixed-step RK4 ensemble (``steps`` steps per forcing period),
through :func:`rigdyn.analysis.basins.basins_of_attraction`, with the stroboscopic samples classified
by :mod:`rigdyn.analysis.rotation` (no continuation rounds, so the run is exactly ``periods`` periods).
The reference is what a user would write with scipy: ``solve_ivp`` (RK45, rtol 1e-8, atol 1e-10, dense
at the strobe times) on the nondimensional Eq. 6.3, one member at a time, timed on a few members and
extrapolated linearly to the grid; the labels of those members are compared. Compile time is measured
separately. Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from rigdyn.analysis.basins import basins_of_attraction
from rigdyn.analysis.rotation import MOTION_NAMES, classify_motion, motion_features
from rigdyn.pendulum import presets
from rigdyn.pendulum.basins import cell_centres
from rigdyn.pendulum.model import (OMEGA, THETA, PendulumRigParams, harmonic_forcing, initial_state,
                                   nondimensional_rhs, pendulum_system, to_nondimensional)


def grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    return cell_centres(n, n, 3.0)


def engine(n, p, periods, steps, workers):
    pendulum = presets.rig(0.01)
    forcing = harmonic_forcing(p, w=2.0, pendulum=pendulum)
    w_n, period = pendulum.natural_frequency, 1.0 / forcing.frequency
    theta, velocity = grid(n)
    system = pendulum_system(pendulum, forcing)

    def run(axis_theta, axis_velocity):
        return basins_of_attraction(
            system, initial_state(0.0, 0.0, forcing), {OMEGA: axis_velocity * w_n, THETA: axis_theta},
            (0.0, periods * period), period / steps,
            featurize=lambda t, x: motion_features(x[..., THETA], x[..., OMEGA], w_n), group=classify_motion,
            names=MOTION_NAMES, save_every=steps, record=17, params=PendulumRigParams(pendulum, forcing).to_array(),
            workers=workers)

    start = time.perf_counter()
    run(theta[:2], velocity[:2])
    compile_s = time.perf_counter() - start
    start = time.perf_counter()
    basins = run(theta, velocity)
    return basins, compile_s, time.perf_counter() - start


def scipy_loop(states, p, periods):
    """solve_ivp per member on Eq. 6.3; the same classifier on the same strobe samples."""
    pendulum = presets.rig(0.01)
    nd = to_nondimensional(pendulum, harmonic_forcing(p, w=2.0, pendulum=pendulum))
    period = 2 * math.pi / nd.w
    strobe = period * np.arange(periods - 16, periods + 1)
    labels = []
    start = time.perf_counter()
    for theta, velocity in states:
        sol = solve_ivp(nondimensional_rhs, (0.0, periods * period), [theta, velocity], args=(nd.gamma, nd.p, nd.w),
                        t_eval=strobe, rtol=1e-8, atol=1e-10)
        labels.append(classify_motion(motion_features(sol.y[0][:, None], sol.y[1][:, None], 1.0))[0])
    return np.array(labels), (time.perf_counter() - start) / len(states)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=500)
    parser.add_argument("--p", type=float, default=0.2)
    parser.add_argument("--periods", type=int, default=100)
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--scipy-members", type=int, default=20)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    basins, compile_s, engine_s = engine(args.n, args.p, args.periods, args.steps, args.workers)
    members = args.n * args.n
    steps = members * args.periods * args.steps
    print(f"grid {args.n} x {args.n} = {members} members, {args.periods} periods x {args.steps} RK4 steps")
    print(f"engine: {engine_s:.1f} s ({1e9 * engine_s / steps:.1f} ns per member-step, compile {compile_s:.1f} s)")
    shares = {name: float(np.mean(basins.labels == k)) for k, name in enumerate(MOTION_NAMES)}
    shares["other"] = float(np.mean(basins.labels == -1))
    print("labels: " + ", ".join(f"{k} {v:.3f}" for k, v in shares.items()))
    rng = np.random.default_rng(0)
    picks = rng.choice(members, size=min(args.scipy_members, members), replace=False)
    theta, velocity = grid(args.n)
    rows, cols = np.unravel_index(picks, basins.labels.shape)
    labels, per_member = scipy_loop(np.column_stack([theta[cols], velocity[rows]]), args.p, args.periods)
    agree = float(np.mean(labels == basins.labels[rows, cols]))
    print(f"scipy solve_ivp loop: {per_member * 1e3:.1f} ms per member -> {per_member * members:.0f} s for the grid "
          f"(estimate from {len(picks)} members; engine is {per_member * members / engine_s:.0f}x faster); "
          f"labels agree on {agree:.0%} of them")


if __name__ == "__main__":
    main()
