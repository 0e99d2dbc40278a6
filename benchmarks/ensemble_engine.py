"""Ensemble engine against a plain scipy loop: damped driven pendulum, 1000 members, 100 000 RK4 steps.

    python benchmarks/ensemble_engine.py [--members 1000] [--steps 100000] [--scipy-members 5] [--workers N]

The scipy reference is what a user would write: ``solve_ivp`` (RK45, rtol 1e-8) once per member. It
runs on a subset of members and its time is extrapolated linearly to the full ensemble (members are
independent, so the cost is proportional to their number). Compile time is measured separately.
Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from rigdyn.core.random import member_keys, uniforms
from rigdyn.examples.driven_pendulum import driven_pendulum
from rigdyn.integrate.ensemble import simulate_ensemble


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--members", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--scipy-members", type=int, default=5)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()

    system = driven_pendulum()
    dt = 0.01
    t_end = args.steps * dt
    keys = member_keys(0, args.members)
    x0 = np.column_stack([uniforms(keys, 0, 0, -np.pi, np.pi), uniforms(keys, 1, 0, -1.0, 1.0)])

    start = time.perf_counter()
    simulate_ensemble(system, x0[:2], (0.0, 10 * dt), dt)
    compile_s = time.perf_counter() - start

    start = time.perf_counter()
    simulate_ensemble(system, x0, (0.0, t_end), dt, save_every=args.steps, workers=args.workers)
    engine_s = time.perf_counter() - start

    p = system.params

    def rhs(t, x):
        return [x[1], -p.damping * x[1] - p.stiffness * np.sin(x[0]) + p.drive_amplitude * np.cos(p.drive_frequency * t)]

    start = time.perf_counter()
    for x in x0[: args.scipy_members]:
        solve_ivp(rhs, (0.0, t_end), x, rtol=1e-8, atol=1e-10, t_eval=[t_end])
    scipy_s = (time.perf_counter() - start) * args.members / args.scipy_members

    member_steps = args.members * args.steps
    print(f"workload: driven pendulum, {args.members} members x {args.steps} RK4 steps (dt = {dt} s)")
    print(f"compile (first call):          {compile_s:8.2f} s")
    print(f"rigdyn ensemble engine:        {engine_s:8.2f} s   ({member_steps / engine_s / 1e6:.1f} M member-steps/s)")
    print(f"scipy solve_ivp loop (extrap.):{scipy_s:8.2f} s   (from {args.scipy_members} members)")
    print(f"ratio scipy / engine:          {scipy_s / engine_s:8.1f}")


if __name__ == "__main__":
    main()
