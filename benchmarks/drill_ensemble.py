"""Drill-string ensemble: the 2-DOF rig under delayed sliding-mode control over a (w_d, lambda) grid.

    python benchmarks/drill_ensemble.py [--speeds 40] [--gains 25] [--duration 90] [--dt 1e-3]
                                        [--scipy-members 2] [--workers N]

Each member is the Fig. 4.8 rig (stick and slip as modes) with the sliding-mode controller of section
4.4.2 switched on at 30 s, the motor's 0.4 s delay and 22.62 N m floor; members differ in the target
speed w_d and the surface gain lambda. The engine is rigdyn's fixed-step RK4 ensemble at the spec's
1e-3 s (located stick/slip events, ring-buffer delay). The reference is what a user would write with
scipy: ``solve_ivp`` (RK45, rtol 1e-8) per member, the delay by the method of steps (segments of one
delay, the delayed state from the previous segment's dense output), stick/slip as terminal events.
It runs on a few members and its time is extrapolated linearly to the grid. The limit-cycle
amplitude (peak-to-peak bit speed over the last 20 s) of those members is compared between the two.
Compile time is measured separately. Not a test: nothing here asserts a time.

The default grid, 40 w_d x 25 lambda = 1000 members over 90 s, is workload W5 (90 M member-steps);
:func:`run_w5` runs it for other scripts (``benchmarks/run.py``).
"""

from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np

from rigdyn.drillstring.control import SlidingModeParams, drill_loop, loop_initial_state
from rigdyn.drillstring.presets import ACTUATOR_DELAY, ACTUATOR_FLOOR, fig_4_8_params, smc_case
from rigdyn.drillstring.torque import breakaway_torque, slip_torque
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.reducers import Window

SWITCH_ON = 30.0
W5_DT = 1e-3  # the spec's step [s]
SAVE_S = 0.01  # the bit speed's range is taken over samples every SAVE_S [s]
TAIL_S = 20.0  # the limit-cycle amplitude is taken over the last TAIL_S [s]


def grid(n_speeds: int, n_gains: int) -> np.ndarray:
    speeds, gains = np.linspace(2.5, 6.0, n_speeds), np.linspace(0.3, 1.5, n_gains)
    return np.array([(w, g) for w in speeds for g in gains])


def w5_grid(members: int) -> np.ndarray:
    """The first ``members`` settings of the W5 grid: 25 lambda per w_d (40 x 25 for 1000)."""
    n_gains = min(25, members)
    return grid(math.ceil(members / n_gains), n_gains)[:members]


def run_w5(members: int = 1000, duration: float = 90.0, workers: int | None = 2) -> dict:
    """Workload W5: ``members`` of the delayed sliding-mode grid for ``duration`` [s] at dt = 1e-3 s.

    Returns
    -------
    dict
        wall_s: the engine run [s] (compiled code ready); compile_s: the first call [s] (loading the
        cached kernels, or compiling them); member_steps: members x steps; result: limit-cycle
        peak-to-peak bit speed [rad/s] of each member over the last 20 s (the whole run if shorter);
        settings: the (w_d [rad/s], lambda [1/s]) of each member.
    """
    settings = w5_grid(members)
    amplitude, compile_s, wall_s = engine(settings, duration, W5_DT, workers)
    return {"wall_s": wall_s, "compile_s": compile_s, "member_steps": len(settings) * int(round(duration / W5_DT)),
            "result": amplitude, "settings": settings}


def members(settings: np.ndarray):
    """The loop, its parameter rows and initial states for the (w_d, lambda) settings (the members
    the engine and the C reference integrate)."""
    base = smc_case(1, floor=ACTUATOR_FLOOR)
    loop = drill_loop(fig_4_8_params(), base, delay=ACTUATOR_DELAY)
    rows = np.repeat(loop.params.to_array()[None, :], len(settings), axis=0)
    offset = len(loop.params.plant.to_array())
    rows[:, offset + SlidingModeParams.index("target_speed")] = settings[:, 0]
    rows[:, offset + SlidingModeParams.index("surface_gain")] = settings[:, 1]
    x0 = np.repeat(loop_initial_state(loop)[None, :], len(settings), axis=0)
    return loop, rows, x0


def engine(settings: np.ndarray, duration: float, dt: float, workers: int | None) -> tuple[np.ndarray, float, float]:
    """Peak-to-peak bit speed [rad/s] over the last 20 s of each member, the first call's time and the
    run's time [s]."""
    loop, rows, x0 = members(settings)
    start = time.perf_counter()
    simulate_ensemble(loop, x0[:2], (0.0, 10 * dt), dt, params=rows[:2])
    compile_s = time.perf_counter() - start
    # the bit speed's range over the tail, sampled every SAVE_S, computed in the engine (no trajectory)
    tail = Window("bit_speed", start=max(duration - TAIL_S, 0.0), every=int(round(SAVE_S / dt)))
    # a few chunks per thread, so that a small grid still keeps every thread busy (the results do
    # not depend on the chunks)
    chunk = max(1, min(64, math.ceil(len(settings) / (4 * (workers or numba.get_num_threads())))))
    start = time.perf_counter()
    ens = simulate_ensemble(loop, x0, (0.0, duration), dt, params=rows, reducers=[tail], workers=workers,
                            chunk_size=chunk)
    run_s = time.perf_counter() - start
    return (ens.summaries["bit_speed_max"] - ens.summaries["bit_speed_min"]).values, compile_s, run_s


def scipy_member(w_d: float, lam: float, duration: float) -> float:
    """One member with solve_ivp: method of steps for the delay, events for stick and slip."""
    from scipy.integrate import solve_ivp  # here: the engine's process does not load it

    plant = fig_4_8_params()
    ctl = smc_case(1, floor=ACTUATOR_FLOOR).replace(target_speed=w_d, surface_gain=lam)
    law, d = plant.law, ACTUATOR_DELAY
    t_cf = breakaway_torque(law)
    Jt, ct, J, c, k = (plant.motor_inertia, plant.motor_damping, plant.bha_inertia, plant.string_damping,
                       plant.string_stiffness)

    def command(t, y):  # y = plant (3) + controller (7) states, at the delayed time t
        if t < SWITCH_ON:
            return ctl.open_loop_torque
        x1, x2, x3 = y[:3]
        s = (x1 - w_d) + lam * y[3] + lam * y[4]
        t_eq = (ctl.c_hat + ctl.ct_hat) * x1 - ctl.c_hat * x3 + ctl.k_hat * x2 - ctl.jt_hat * lam * (2 * x1 - w_d - x3)
        qs = (ctl.m_c * abs(x1 - x3), ctl.m_ct * abs(x1), ctl.m_k * abs(x2), ctl.m_jt * lam * abs(x1 - w_d),
              ctl.m_jt * lam * abs(x1 - x3))
        t_sw = -sum(q * s / (abs(s) + ctl.delta1 * math.exp(-ctl.delta2 * y[5 + i])) for i, q in enumerate(qs))
        return max(t_eq + t_sw - ctl.kappa * s, ACTUATOR_FLOOR)

    def rhs(t, y, stuck, past):
        torque = command(t - d, past(t - d) if t - d > 0 else y0)
        x1, x2, x3 = y[:3]
        string = c * (x1 - x3) + k * x2
        dy = np.zeros(10)
        dy[0] = (torque - ct * x1 - string) / Jt
        dy[1] = x1 - x3
        dy[2] = 0.0 if stuck else (string - float(slip_torque(max(x3, 0.0), law))) / J
        if t >= SWITCH_ON:
            dy[3:] = [x1 - w_d, x1 - x3, abs(x1 - x3), abs(x1), abs(x2), lam * abs(x1 - w_d), lam * abs(x1 - x3)]
        return dy

    def breakaway(t, y, stuck, past):
        return c * (y[0] - y[2]) + k * y[1] - t_cf

    def stop(t, y, stuck, past):
        return y[2]

    breakaway.terminal, breakaway.direction = True, 1
    stop.terminal, stop.direction = True, -1
    y0 = np.zeros(10)
    y, t, stuck = y0.copy(), 0.0, True
    segments = []  # dense outputs of finished pieces, for the delayed state

    def past(s):
        for a, b, f in reversed(segments):
            if a <= s <= b:
                return f(s)
        return y0

    samples_t, samples_w = [], []
    for k_seg in range(int(round(duration / d))):
        end = (k_seg + 1) * d
        while t < end - 1e-12:
            r = solve_ivp(rhs, (t, end), y, args=(stuck, past), rtol=1e-8, atol=1e-10, dense_output=True,
                          events=breakaway if stuck else stop)
            segments.append((t, r.t[-1], r.sol))
            samples_t.extend(r.t)
            samples_w.extend(r.y[2])
            t, y = r.t[-1], r.y[:, -1].copy()
            if r.status == 1:  # an event: switch the mode
                if not stuck:
                    y[2] = 0.0
                    stuck = c * (y[0] - y[2]) + k * y[1] < t_cf
                else:
                    stuck = False
        if abs(end - SWITCH_ON) < 1e-9:
            y[3:] = 0.0  # the controller's states restart at switch-on
        segments = [s for s in segments if s[1] >= t - 2 * d]
    ts, ws = np.array(samples_t), np.array(samples_w)
    last = ts >= duration - 20.0
    return float(ws[last].max() - ws[last].min())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speeds", type=int, default=40)
    parser.add_argument("--gains", type=int, default=25)
    parser.add_argument("--duration", type=float, default=90.0)
    parser.add_argument("--dt", type=float, default=1e-3)
    parser.add_argument("--scipy-members", type=int, default=2)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()

    settings = grid(args.speeds, args.gains)
    amplitude, compile_s, engine_s = engine(settings, args.duration, args.dt, args.workers)
    picks = np.linspace(0, len(settings) - 1, args.scipy_members).round().astype(int)
    start = time.perf_counter()
    reference = [scipy_member(*settings[i], args.duration) for i in picks]
    scipy_s = (time.perf_counter() - start) * len(settings) / max(len(picks), 1)

    steps = len(settings) * args.duration / args.dt
    print(f"workload: 2-DOF drill-string + delayed sliding mode, {len(settings)} members "
          f"({args.speeds} w_d x {args.gains} lambda), {args.duration} s at dt = {args.dt} s")
    print(f"compile (first call):           {compile_s:8.2f} s")
    print(f"rigdyn ensemble engine:         {engine_s:8.2f} s   ({steps / engine_s / 1e6:.2f} M member-steps/s)")
    if len(picks):
        print(f"scipy solve_ivp loop (extrap.): {scipy_s:8.2f} s   (from {len(picks)} members)")
    for i, ref in zip(picks, reference):
        print(f"  w_d = {settings[i, 0]:.2f} rad/s, lambda = {settings[i, 1]:.2f}: limit-cycle peak-to-peak "
              f"engine {amplitude[i]:.4f}, scipy {ref:.4f} rad/s")
    print(f"members without a limit cycle (peak-to-peak < 0.01 rad/s): {int(np.sum(amplitude < 0.01))}")


if __name__ == "__main__":
    main()
