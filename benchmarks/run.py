"""rigdyn's ensemble workloads W1-W5 against a scipy loop and a hand-written C reference, in one run.

    python benchmarks/run.py [--quick] [--only W1,W2] [--workers N] [--json FILE] [--scaling]

Each measurement runs in a process of its own, so its peak memory (the process' maximum resident set)
is its own. Per workload the table gives wall time, trajectory-steps (RK4 steps of all members, or
the integrator's sweep steps for W4), steps per second, compile time (the first call of the same
kernels on a tiny input, timed apart; with numba's cache warm it is the cache load) and the ratio of
each reference's wall time to rigdyn's.

References
  scipy   what a user would write: ``solve_ivp`` (RK45) one member at a time, at tolerances that
          give the fixed-step engine's accuracy or better; always a subset, extrapolated linearly to
          the workload (said in the table).
  C       compiled here with ``gcc -O3 -march=native -fopenmp``; each integrates the same members
          as rigdyn and the agreement of the outputs is printed. Skipped, with a message, where no
          gcc exists.
          W1, W2: ``c_reference/pendulum_ensembles.c``, RK4 over structure-of-arrays members,
          members innermost, phasor recurrences for the multi-sine forcing (W1 reads rigdyn's waves,
          phases and initial states from a file).
          W5: ``c_reference/drill_delayed_smc.c``, rigdyn's fixed-step engine written out by hand for
          this one loop, operation for operation: RK4, the actuator delay from a ring of grid states
          and derivatives (cubic Hermite), stick/slip and the controller's switch-on as guards
          located within a step (Illinois on the step's Hermite interpolant, an RK4 sub-step to the
          crossing, re-armed a nudge later), one member at a time per thread (OpenMP). It reads
          rigdyn's parameter rows from a file and is built with ``-ffp-contract=off`` (numba fuses no
          multiply-adds either), so the two round alike: the limit-cycle amplitudes agree to the bit.
          W3: ``c_reference/wave_wait_act.c``, rigdyn's wait-and-act lane loop written out by hand: the
          schedule of major peaks and valleys of the smoothed wave (phasors, Schmitt trigger), then
          LANES members per block, members innermost, each lane its own step index and state machine
          (save at a peak, predict uncontrolled, at the valley keep the run or restore the peak and
          run the interval again with the push), phasor forcing and the polynomial sine, a lane that
          ends taking the next run. It reads every case's wave, kept components, controller settings,
          phases and initial states from a file and is built with ``-ffp-contract=off`` (and
          ``-fno-trapping-math``, which lets floor vectorise and changes no value), with the
          multiply-adds that numba's LLVM forms (fastmath "contract") written out as ``fma()``: the
          rotation numbers of all runs agree to the bit. rigdyn's time is the whole ``rigdyn
          reproduce`` (statistics, bootstrap, examples, figure, files); the C's the integration alone
          (the note gives the ratio to rigdyn's jobs too).
          There is no C reference for W4 (a whole study through ``rigdyn reproduce``).

Workloads (full size; ``--quick`` shrinks every one to seconds, for CI: nothing is asserted)
  W1  wave-excited pendulum, 1000 members, Table 6.1 case c wave (r = 10), 100 000 RK4 steps on
      tau in [0, 600], random phases and initial states, output R per member;
  W2  basins of the harmonically excited pendulum (gamma = 0.01, w = 2, p = 0.2), 200 x 200 grid,
      100 periods x 100 steps, a label per member;
  W3  the full Fig. 6.23 study through ``rigdyn reproduce fig6.23``;
  W4  the Table 5.3 rotor sweep through ``rigdyn reproduce table5.3``;
  W5  2-DOF drill-string with the delayed sliding-mode controller, 1000 members over (w_d, lambda),
      90 s at dt = 1 ms.

``--maps`` times the parameter maps (map.rotor, map.drill_delay, map.drill_stick_slip, map.wave_pendulum_rotation,
map.pendulum_rotation) at their full sizes (targets: 10 minutes each on 2 cores) or, with ``--quick``,
their quick variants (30 s), each in a fresh process from warm kernel caches, with its peak memory.

``--million`` runs case c of the Fig. 6.23 study (both runs of each realisation, the statistics and
the densities) through ``rigdyn run`` with 10^3 and with ``--million-members`` (default 10^6)
realisations, in-process and on ``--cluster local:N``, each in a fresh process writing its chunks to
a store as it goes: wall time, members per second of the case's job, the peak memory of the largest
process (the rigdyn process or a Dask worker) and whether the two executions gave the same numbers.
``--million-duration`` shortens each run's rig time (default the study's 100 s) to fit a session.

``--scaling`` adds W1's throughput at 250 ... 16 000 members and with 1 and 2 threads; ``--compile``
times ``rigdyn reproduce --quick`` with empty and with warm kernel caches (several minutes) and the
README's bouncing-ball example as a script in a first and a second process (``--only ''`` skips the
workloads).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

WORKLOADS = ("W1", "W2", "W3", "W4", "W5")
MAPS = ("map.rotor", "map.drill_delay", "map.drill_stick_slip", "map.pendulum_rotation", "map.wave_pendulum_rotation")
MAP_TARGET_S = {"full": 600.0, "quick": 30.0}
SIZES = {
    "full": {"W1": {"members": 1000, "steps": 100_000}, "W2": {"grid": 200, "periods": 100},
             "W5": {"members": 1000, "duration": 90.0}},
    "quick": {"W1": {"members": 64, "steps": 5_000}, "W2": {"grid": 24, "periods": 20},
              "W5": {"members": 16, "duration": 3.0}},
}
W1_TAU = 600.0  # tau span of the full W1; quick runs keep its step h = 0.006
W2_STEPS_PER_PERIOD, W2_RECORD = 100, 17
SCIPY_MEMBERS = {"full": 2, "quick": 1}


# --- W1: wave-excited pendulum ----------------------------------------------------------------------------

def w1_inputs(members: int, steps: int) -> dict:
    """The case c wave (b_k, nu_k), step and members' phases and initial states (rigdyn's seeded draws)."""
    from rigdyn.pendulum.study import WaveStudyConfig
    from rigdyn.pendulum.waves import initial_states, member_phases

    wave = WaveStudyConfig().case_config("c").wave()
    index = np.arange(members)
    h = W1_TAU / SIZES["full"]["W1"]["steps"]
    return {"wave": wave, "phases": member_phases(0, index, wave.components.components),
            "x0": initial_states(0, index), "h": h, "steps": steps}


def w1_rigdyn(members: int, steps: int, workers: int | None) -> dict:
    from rigdyn.pendulum.predictive import run_wave_pendulums

    inputs = w1_inputs(members, steps)
    wave, wn = inputs["wave"], inputs["wave"].natural_frequency
    step_s = inputs["h"] / wn

    def run(rows):
        return run_wave_pendulums(wave, inputs["phases"][rows], inputs["x0"][rows], step_s=step_s,
                                  duration_s=steps * step_s, variants=(0,), workers=workers)

    start = time.perf_counter()
    run(slice(0, 2))
    compile_s = time.perf_counter() - start
    start = time.perf_counter()
    runs = run(slice(None))
    wall = time.perf_counter() - start
    return {"wall_s": wall, "compile_s": compile_s, "steps": members * steps,
            "output": runs.rotation[:, 0].tolist()}


def w1_scipy(members: int, steps: int, size: str) -> dict:
    from scipy.integrate import solve_ivp
    from wave_study import nondimensional_wave_rhs

    from rigdyn.pendulum.waves import WAVE_GAMMA

    inputs = w1_inputs(SCIPY_MEMBERS[size], steps)
    c = inputs["wave"].components
    amp2 = c.amplitude * c.frequency**2
    tau_end = steps * inputs["h"]
    start = time.perf_counter()
    rotation = []
    for phi, x in zip(inputs["phases"], inputs["x0"]):
        sol = solve_ivp(nondimensional_wave_rhs(WAVE_GAMMA, amp2, c.frequency, phi), (0.0, tau_end), x,
                        rtol=1e-8, atol=1e-10, t_eval=[tau_end])
        rotation.append(abs(sol.y[0, -1] - x[0]) / (2.0 * tau_end))
    per_member = (time.perf_counter() - start) / len(rotation)
    return {"wall_s": per_member * members, "steps": members * steps, "extrapolated_from": len(rotation),
            "output": rotation}


def w1_c_input(members: int, steps: int, path: Path) -> dict:
    """Write W1's members in the C reference's input layout (see its header comment)."""
    from rigdyn.pendulum.waves import WAVE_GAMMA

    inputs = w1_inputs(members, steps)
    c = inputs["wave"].components
    header = [members, c.components, steps, steps * inputs["h"], WAVE_GAMMA]
    rows = np.column_stack([inputs["x0"], inputs["phases"]])
    data = np.concatenate([header, c.amplitude * c.frequency**2, c.frequency, rows.ravel()])
    data.astype(np.float64).tofile(path)
    return {"path": str(path)}


def c_on_input(binary: Path, workload: str, size: str, workers: int, work: Path, extra: list[str] = (),
               command: list[str] = ()) -> tuple[dict, np.ndarray | None]:
    """Write the workload's input file (``child`` "<workload>:c_input") and run the C reference on it:
    its result and output doubles (None, with the error, when the input could not be written).

    The input is written by a child process: the parent stays small, and a forked process' peak
    memory counts what it had before exec."""
    stem = work / workload.lower()
    made = measure(f"{workload}:c_input", size, None, [*extra, "--path", f"{stem}_in.bin"])
    if "error" in made:
        return made, None
    result = run_c(binary, [*command, f"{stem}_in.bin", f"{stem}_out.bin"], workers)
    return result, np.fromfile(f"{stem}_out.bin")


def w1_c(binary: Path, members: int, steps: int, workers: int, work: Path) -> dict:
    result, out = c_on_input(binary, "W1", "quick", workers, work, ["--members", str(members), "--steps", str(steps)],
                             ["w1"])
    if out is None:
        return result
    result["output"] = out.tolist()
    result["steps"] = members * steps
    return result


# --- W2: basins -------------------------------------------------------------------------------------------

def w2_sense(labels: np.ndarray) -> np.ndarray:
    """+1 anticlockwise, -1 clockwise, 0 anything else (the C reference's label)."""
    from rigdyn.analysis.rotation import Motion

    return np.where(labels == Motion.ANTICLOCKWISE, 1, np.where(labels == Motion.CLOCKWISE, -1, 0))


def w2_rigdyn(grid: int, periods: int, workers: int | None) -> dict:
    from rigdyn.pendulum import presets
    from rigdyn.pendulum.basins import cell_centres, pendulum_basins
    from rigdyn.pendulum.model import harmonic_forcing

    pendulum = presets.rig(0.01)
    forcing = harmonic_forcing(0.2, w=2.0, pendulum=pendulum)
    theta, velocity = cell_centres(grid, grid, 3.0)  # the C reference's grid

    def run(t, v, n_periods):
        return pendulum_basins(pendulum, forcing, t, v * pendulum.natural_frequency, periods=n_periods,
                               steps_per_period=W2_STEPS_PER_PERIOD, record=W2_RECORD, workers=workers)

    start = time.perf_counter()
    run(theta[:2], velocity[:2], W2_RECORD)
    compile_s = time.perf_counter() - start
    start = time.perf_counter()
    basins = run(theta, velocity, periods)
    wall = time.perf_counter() - start
    return {"wall_s": wall, "compile_s": compile_s, "steps": grid * grid * periods * W2_STEPS_PER_PERIOD,
            "output": w2_sense(basins.labels).ravel().tolist()}


def w2_scipy(grid: int, periods: int, size: str) -> dict:
    from pendulum_basins import scipy_loop

    from rigdyn.pendulum.basins import cell_centres

    theta, velocity = cell_centres(grid, grid, 3.0)
    picks = np.random.default_rng(0).choice(grid * grid, size=SCIPY_MEMBERS[size], replace=False)
    rows, cols = np.unravel_index(picks, (grid, grid))
    labels, per_member = scipy_loop(np.column_stack([theta[cols], velocity[rows]]), 0.2, periods)
    return {"wall_s": per_member * grid * grid, "steps": grid * grid * periods * W2_STEPS_PER_PERIOD,
            "extrapolated_from": len(picks), "output": w2_sense(labels).tolist(), "members": picks.tolist()}


def w2_c(binary: Path, grid: int, periods: int, workers: int, work: Path) -> dict:
    result = run_c(binary, ["w2", str(grid), str(periods), str(W2_STEPS_PER_PERIOD), str(work / "w2_out.bin")],
                   workers)
    result["output"] = np.fromfile(work / "w2_out.bin").astype(int).tolist()
    result["steps"] = grid * grid * periods * W2_STEPS_PER_PERIOD
    return result


# --- W3, W4, W5: through the scenarios and the rig benchmarks ------------------------------------------------

def w3_rigdyn(size: str, workers: int | None) -> dict:
    """``rigdyn reproduce fig6.23`` in this process after a tiny study that compiles or loads its kernels."""
    import xarray as xr

    from rigdyn.cli import cli
    from rigdyn.pendulum.study import WaveStudyConfig, run_study

    start = time.perf_counter()
    run_study(WaveStudyConfig(realisations=2, duration_s=0.1, examples=0, bootstrap=10), workers=workers)
    compile_s = time.perf_counter() - start
    out = Path(tempfile.mkdtemp(prefix="rigdyn-w3-"))
    argv = ["reproduce", "fig6.23", "--out", str(out)] + (["--quick"] if size == "quick" else [])
    argv += ["--workers", str(workers)] if workers else []
    start = time.perf_counter()
    try:
        cli.main(argv, standalone_mode=False)
    finally:
        wall = time.perf_counter() - start
    with xr.open_dataset(out / "fig6.23.nc") as ds:
        steps = int(ds["steps"].sum())
        mean_r = ds["mean_R"].sel(statistic="estimate").values.tolist()
        rotation = ds["rotation_number"].transpose("case", "member", "variant").values  # the C reference's order
        jobs = float(ds["seconds"].sum())
    shutil.rmtree(out, ignore_errors=True)
    return {"wall_s": wall, "compile_s": compile_s, "steps": steps, "mean_R": mean_r, "jobs_s": jobs,
            "output": rotation.ravel().tolist(), "note": f"its integration jobs {jobs:.2f} s"}


def w3_scipy(size: str) -> dict:
    from wave_study import scipy_seconds

    from rigdyn.pendulum.study import CASES
    from rigdyn.scenarios import registry

    scenario = registry.get("fig6.23")
    study = scenario.quick_config() if size == "quick" else scenario.Config()
    if size == "quick":  # a short stretch of one trajectory per case, extrapolated to the run length
        study = study.model_copy(update={"duration_s": 2.0})
    total = 0.0
    for case in CASES:
        per, _ = scipy_seconds(study, case, SCIPY_MEMBERS[size], 1e-8)
        length = (scenario.quick_config() if size == "quick" else scenario.Config()).duration_s / study.duration_s
        total += per * length * study.realisations * 2  # uncontrolled and controlled, predictions not counted
    return {"wall_s": total, "steps": None, "extrapolated_from": SCIPY_MEMBERS[size] * len(CASES),
            "note": "uncontrolled solve per trajectory x 2 (predictions not counted: a lower bound)"}


def w3_config(size: str):
    """The study ``rigdyn reproduce fig6.23`` runs (``--quick``: the scenario's quick config)."""
    from rigdyn.scenarios import registry

    scenario = registry.get("fig6.23")
    return scenario.quick_config() if size == "quick" else scenario.Config()


def w3_c_input(size: str, path: Path) -> dict:
    """Write W3's members in the C reference's input layout (see its header comment): per case the
    wave, the schedule's kept components and threshold, the controller's kernel array and the
    members' phases and initial states, all as run_wave_pendulums derives them."""
    from rigdyn.pendulum.predictive import smoothing_mask
    from rigdyn.pendulum.waves import PEAK_FREQUENCY, initial_states, member_phases, nondimensional_step

    study = w3_config(size)
    parts = [np.array([len(study.case_names()), study.gamma, PEAK_FREQUENCY])]
    for case in study.case_names():
        config = study.case_config(case)
        wave, control = config.wave(), config.controller()
        index = np.arange(study.realisations)
        phases = member_phases(study.seed, index, wave.components.components)
        x0 = initial_states(study.seed, index, config.initial)
        wn = wave.natural_frequency
        h, n_steps = nondimensional_step(config.step_s, config.duration_s, wn)
        nu, b = wave.components.frequency, wave.components.amplitude
        keep = smoothing_mask(wave, control, PEAK_FREQUENCY)
        threshold = control.hysteresis * math.sqrt(float(np.sum(b[keep] ** 2)) / 2)
        parts += [np.array([len(index), nu.size, n_steps, h, int(keep.sum()), threshold]),
                  control.kernel_array(wn), b * nu**2, np.cos(0.5 * h * nu), np.sin(0.5 * h * nu),
                  np.flatnonzero(keep), b[keep], nu[keep], np.column_stack([x0, phases]).ravel()]
    np.concatenate(parts).astype(np.float64).tofile(path)
    return {"path": str(path)}


def w3_c(binary: Path, size: str, workers: int, work: Path) -> dict:
    result, out = c_on_input(binary, "W3", size, workers, work)
    if out is None:
        return result
    # per case and member: R uncontrolled, R controlled, effort, pushes, decisions, steps (2), status (2)
    out = out.reshape(-1, 9)
    result["output"] = out[:, :2].ravel().tolist()
    result["steps"] = int(out[:, 5:7].sum())
    bad = int(np.sum(out[:, 7:9] != 0))
    if bad:
        result["note"] = f"{bad} runs ended non-finite"
    return result


def w4_rigdyn(size: str, workers: int | None) -> dict:
    from rotor_sweep import run_w4

    result = run_w4(size == "quick")
    return {"wall_s": result["wall_s"], "compile_s": result["compile_s"], "steps": result["steps"],
            "output": result["result"], "unit": "sweep steps"}


def w4_scipy(size: str) -> dict:
    from rotor_sweep import one_step_times

    from rigdyn.scenarios import registry
    from rigdyn.scenarios.rotor_fig5_14 import grid

    scenario = registry.get("table5.3")
    config = scenario.quick_config() if size == "quick" else scenario.Config()
    speeds = [82.3] if size == "quick" else [75.0, 82.3, 84.5]
    rows = one_step_times(speeds, config)
    n_steps = 2 * grid(config.segments).size
    per_step = sum(r[2] for r in rows) / len(rows)
    return {"wall_s": per_step * n_steps, "steps": n_steps, "extrapolated_from": len(rows), "unit": "sweep steps"}


def w5_rigdyn(members: int, duration: float, workers: int | None) -> dict:
    from drill_ensemble import run_w5

    result = run_w5(members, duration, workers)
    return {"wall_s": result["wall_s"], "compile_s": result["compile_s"], "steps": result["member_steps"],
            "output": np.asarray(result["result"]).tolist()}


def w5_scipy(members: int, duration: float, size: str) -> dict:
    from drill_ensemble import scipy_member, w5_grid

    settings = w5_grid(members)  # the settings run_w5 integrates
    picks = np.linspace(0, len(settings) - 1, SCIPY_MEMBERS[size]).round().astype(int)
    start = time.perf_counter()
    out = [scipy_member(*settings[i], duration) for i in picks]
    per_member = (time.perf_counter() - start) / len(picks)
    return {"wall_s": per_member * len(settings), "steps": int(round(len(settings) * duration / 1e-3)),
            "extrapolated_from": len(picks), "output": out, "members": picks.tolist()}


def w5_c_input(members: int, duration: float, path: Path) -> dict:
    """Write W5's members in the C reference's input layout (see its header comment): run_w5's
    members, parameter rows as the engine reads them, and the engine's grid, saving and ring."""
    from drill_ensemble import SAVE_S, TAIL_S, W5_DT, members as w5_members, w5_grid

    from rigdyn.integrate.assemble import history_span, lag_values, shared_lag_index

    loop, rows, x0 = w5_members(w5_grid(members))
    run_p = loop.run_params(rows)
    lag = shared_lag_index(loop)
    if lag < 0:
        raise ValueError("W5's delays do not share one lag: the C reference reads one")
    pc0 = len(loop.params.plant.to_array())
    pa0 = pc0 + len(loop.params.controller.to_array())
    save_every = int(round(SAVE_S / W5_DT))
    ring = int(math.ceil(history_span(loop, lag_values(loop, run_p)) / W5_DT)) + 3  # as the engine's run_chunk()
    header = [len(rows), run_p.shape[1], int(round(duration / W5_DT)), 0.0, W5_DT, save_every, W5_DT * save_every,
              duration - TAIL_S, ring, pc0, pa0, lag]
    np.concatenate([header, run_p.ravel(), x0.ravel()]).astype(np.float64).tofile(path)
    return {"path": str(path)}


def w5_c(binary: Path, size: str, workers: int, work: Path) -> dict:
    result, out = c_on_input(binary, "W5", size, workers, work)
    if out is None:
        return result
    out = out.reshape(-1, 14)  # peak-to-peak, final state (10), mode, events, status
    result["output"] = out[:, 0].tolist()
    result["steps"] = out.shape[0] * int(round(SIZES[size]["W5"]["duration"] / 1e-3))
    bad = int(np.sum(out[:, 13] != 0))
    if bad:
        result["note"] = f"{bad} members ended early (status != SUCCESS)"
    return result


# --- running and reporting ------------------------------------------------------------------------------------

def run_c(binary: Path, args: list[str], workers: int) -> dict:
    """Run the C reference; its own timing of the integration, and its peak memory (an upper bound:
    what the small parent had at fork counts too)."""
    env = dict(os.environ, OMP_NUM_THREADS=str(workers))
    start = time.perf_counter()
    proc = subprocess.Popen([str(binary), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    stdout, stderr = proc.stdout.read(), proc.stderr.read()
    if status != 0:
        raise RuntimeError(f"C reference {binary.name} {' '.join(args[:1])} failed: {stderr.strip()}")
    seconds = float(stdout.split()[1])
    return {"wall_s": seconds, "process_s": wall, "peak_mb": usage.ru_maxrss / 1024}


C_SOURCES = {  # binary: source, extra flags
    "pendulum_ensembles": ("pendulum_ensembles.c", []),
    # the drill reference reproduces the engine's rounding, so no fused multiply-adds (numba makes none)
    "drill_delayed_smc": ("drill_delayed_smc.c", ["-ffp-contract=off"]),
    # the wave reference writes rigdyn's fused multiply-adds out as fma() and lets gcc fuse no others
    "wave_wait_act": ("wave_wait_act.c", ["-ffp-contract=off", "-fno-trapping-math"]),  # the latter: floor vectorises
}


def build_c(work: Path) -> tuple[dict[str, Path], str]:
    """The compiled C references by name (none where gcc is missing or fails), and what happened."""
    gcc = shutil.which("gcc")
    if gcc is None:
        return {}, "C reference skipped: no gcc on this machine"
    binaries, said = {}, []
    for name, (source, extra) in C_SOURCES.items():
        binary = work / name
        cmd = [gcc, "-O3", "-march=native", *extra, "-fopenmp", str(HERE / "c_reference" / source), "-o",
               str(binary), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            said.append(f"{source} skipped: gcc failed ({proc.stderr.strip().splitlines()[-1:]})")
        else:
            binaries[name] = binary
    if binaries:
        said.insert(0, "C reference: gcc -O3 -march=native -fopenmp (W3's and W5's with -ffp-contract=off)")
    return binaries, "; ".join(said)


def map_run(id_: str, size: str, workers: int | None) -> dict:
    """One parameter map through its scenario (run, metrics), as ``rigdyn reproduce`` runs it."""
    from rigdyn.scenarios import registry

    scenario = registry.get(id_)
    config = scenario.quick_config() if size == "quick" else scenario.Config()
    start = time.perf_counter()
    ds = scenario.run(config, workers=workers or os.cpu_count() or 1)
    quantities = scenario.metrics(ds)
    held = sum(q.ok is True for q in quantities.values())
    judged = sum(q.ok is not None for q in quantities.values())
    return {"wall_s": time.perf_counter() - start, "note": f"claims {held} of {judged} hold"}


def maps(size: str, workers: int) -> None:
    """Wall time and peak memory of every map, each in its own process."""
    print(f"\nparameter maps ({size} sizes, target {MAP_TARGET_S[size]:.0f} s each, {workers} workers)")
    print(f"{'map':<24}{'wall s':>9}{'peak MB':>9}  note")
    for id_ in MAPS:
        r = measure(f"{id_}:map", size, workers)
        if "error" in r:
            print(f"{id_:<24}{'':>9}{'':>9}  failed: {r['error']}")
            continue
        within = "within" if r["wall_s"] <= MAP_TARGET_S[size] else "ABOVE"
        print(f"{id_:<24}{r['wall_s']:>9.1f}{r['peak_mb']:>9.0f}  {within} target; {r['note']}")


def child(task: str, size: str, workers: int | None, path: str | None = None) -> dict:
    """One measurement (run in its own process by :func:`measure`)."""
    workload, engine = task.rsplit(":", 1)
    if engine == "map":
        return map_run(workload, size, workers)
    s = SIZES[size]
    if engine == "c_input":
        if workload == "W3":
            return w3_c_input(size, Path(path))
        return (w1_c_input(**s["W1"], path=Path(path)) if workload == "W1"
                else w5_c_input(**s["W5"], path=Path(path)))
    if workload == "W1":
        return w1_rigdyn(**s["W1"], workers=workers) if engine == "rigdyn" else w1_scipy(**s["W1"], size=size)
    if workload == "W2":
        return w2_rigdyn(**s["W2"], workers=workers) if engine == "rigdyn" else w2_scipy(**s["W2"], size=size)
    if workload == "W3":
        return w3_rigdyn(size, workers) if engine == "rigdyn" else w3_scipy(size)
    if workload == "W4":
        return w4_rigdyn(size, workers) if engine == "rigdyn" else w4_scipy(size)
    if workload == "W5":
        return w5_rigdyn(**s["W5"], workers=workers) if engine == "rigdyn" else w5_scipy(**s["W5"], size=size)
    raise ValueError(task)


def peak_memory_mb() -> float:
    """This process' peak resident memory [MB] since exec (VmHWM; ru_maxrss where /proc is missing)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def measure(task: str, size: str, workers: int | None, extra: list[str] = ()) -> dict:
    """Run ``child(task)`` in a fresh interpreter; its JSON result, with its peak memory [MB]."""
    cmd = [sys.executable, __file__, "--child", task, "--size", size, *extra]
    if workers:
        cmd += ["--workers", str(workers)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        return {"error": (proc.stderr.strip().splitlines() or ["no output"])[-1]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def agreement(workload: str, rigdyn: dict, other: dict) -> str:
    """How well a reference's outputs match rigdyn's on the members both ran."""
    if "output" not in rigdyn or "output" not in other or workload not in ("W1", "W2", "W3", "W5"):
        return ""
    ours = np.asarray(rigdyn["output"], dtype=float)
    if "members" in other:  # the reference ran a subset: compare those members
        ours = ours[np.asarray(other["members"])]
    theirs = np.asarray(other["output"], dtype=float)
    ours = ours[: theirs.size]
    if workload == "W2":
        return f"labels agree on {np.mean(ours == theirs):.1%} of {theirs.size}"
    diff = np.abs(ours - theirs)
    if workload == "W1":
        return f"|dR| median {np.median(diff):.1e}, {np.mean(diff < 1e-6):.0%} of {theirs.size} within 1e-6"
    if workload == "W3":
        return (f"R per run (both variants) {int(np.sum(ours == theirs))} of {theirs.size} identical, "
                f"|dR| max {np.nanmax(diff):.1e}")
    return (f"|d p-p| max {np.nanmax(diff):.1e} rad/s over {theirs.size}, "
            f"{int(np.sum(ours == theirs))} of {theirs.size} identical")


def fmt(value, spec):
    return format(value, spec) if isinstance(value, (int, float)) else "-"


def print_table(rows: list[dict]) -> None:
    head = (f"{'load':4} {'engine':7} {'wall [s]':>9} {'compile':>8} {'steps':>10} {'steps/s':>9} "
            f"{'peak MB':>8} {'vs rigdyn':>9}  note")
    print(head)
    print("-" * len(head))
    for r in rows:
        ratio = r.get("ratio")
        rate = r["steps"] / r["wall_s"] if r.get("steps") and r.get("wall_s") else None
        note = r.get("note", "")
        if r.get("extrapolated_from"):
            note = f"extrapolated from {r['extrapolated_from']} {'members' if r['workload'] != 'W4' else 'steps'}; " + note
        print(f"{r['workload']:4} {r['engine']:7} {fmt(r.get('wall_s'), '9.2f')} {fmt(r.get('compile_s'), '8.2f')} "
              f"{fmt(r.get('steps'), '10.3g')} {fmt(rate, '9.3g')} {fmt(r.get('peak_mb'), '8.0f')} "
              f"{fmt(ratio, '9.2f')}  {note}")


def scaling(size: str, binary: Path | None, work: Path) -> None:
    """W1 throughput against members (2 threads) and threads (1000 members)."""
    steps = 2_000 if size == "quick" else 40_000
    counts = (250, 1000) if size == "quick" else (250, 1000, 4000, 16000)
    print(f"\nW1 scaling ({steps} steps per member):")
    rates = {}
    for members in counts:
        r = measure("W1:rigdyn", size, 2, ["--members", str(members), "--steps", str(steps)])
        rates[members] = members * steps / r["wall_s"]
        print(f"  {members:6d} members, 2 threads: {rates[members] / 1e6:8.1f} M steps/s")
    best = max(rates.values())
    print(f"  slowest / fastest throughput: {min(rates.values()) / best:.2f}")
    one = measure("W1:rigdyn", size, 1, ["--members", "1000", "--steps", str(steps)])
    two = measure("W1:rigdyn", size, 2, ["--members", "1000", "--steps", str(steps)])
    print(f"  1000 members: 1 thread {one['wall_s']:.2f} s, 2 threads {two['wall_s']:.2f} s, "
          f"speed-up {one['wall_s'] / two['wall_s']:.2f}")
    if binary is not None:  # what the hardware allows: the same two runs of the C reference
        c_one, c_two = (w1_c(binary, 1000, steps, n, work) for n in (1, 2))
        print(f"  C reference, 1000 members: 1 thread {c_one['wall_s']:.2f} s, 2 threads {c_two['wall_s']:.2f} s, "
              f"speed-up {c_one['wall_s'] / c_two['wall_s']:.2f}")


def compile_times() -> None:
    """``rigdyn reproduce --quick`` with empty kernel caches, then again with them warm: the difference
    is what compiling every kernel the scenarios need costs; the warm run bounds the cache loads. Then
    the README's bouncing-ball example as a script, in two new processes: its kernels are defined in
    ``__main__``, and the second process loads them from the disk cache."""
    cache = Path(tempfile.mkdtemp(prefix="rigdyn-cache-"))
    env = dict(os.environ, RIGDYN_KERNEL_DIR=str(cache / "kernels"), NUMBA_CACHE_DIR=str(cache / "numba"))
    seconds = []
    for _ in ("cold", "warm"):
        out = cache / "out"
        start = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "rigdyn", "reproduce", "--quick", "--out", str(out)], env=env,
                              capture_output=True, text=True)
        seconds.append(time.perf_counter() - start)
        shutil.rmtree(out, ignore_errors=True)
        if proc.returncode != 0:
            print(f"\ncompile times: rigdyn reproduce --quick failed: {proc.stderr.strip().splitlines()[-1:]}")
            break
    else:
        print(f"\nrigdyn reproduce --quick on {os.cpu_count()} cores: cold caches {seconds[0]:.1f} s, warm "
              f"{seconds[1]:.1f} s; compiling every kernel it needs: {seconds[0] - seconds[1]:.1f} s")
    shutil.rmtree(cache, ignore_errors=True)
    script_times()


# runs a command and prints the peak resident memory [kB] of the largest process it started (the
# command itself, or a Dask worker: every level waits for its children, so each one counts)
LARGEST_PROCESS = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:]); "
                   "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); sys.exit(r.returncode)")


def million(members: int, duration: float, workers: int) -> None:
    """Case c of Fig. 6.23 with 10^3 and ``members`` realisations, in-process and on a local Dask
    cluster (see the module docstring)."""
    import xarray as xr

    print(f"\nFig. 6.23 case c, {duration:g} s of rig time per run, through rigdyn run ({workers} workers)")
    print(f"{'realisations':>12} {'execution':<14}{'wall s':>9}{'job s':>9}{'members/s':>11}{'peak MB':>9}  note")
    work = Path(tempfile.mkdtemp(prefix="rigdyn-million-"))
    rates = {}
    for n in (1000, members):
        rotation = {}
        for how, flags in (("in-process", ["--workers", str(workers)]), (f"local:{workers}", ["--cluster", f"local:{workers}"])):
            config = work / f"case_c_{n}.toml"
            config.write_text(f'scenario = "fig6.23"\ncases = ["c"]\nrealisations = {n}\nduration_s = {duration}\n')
            out = work / f"out_{n}_{how.replace(':', '_')}"
            start = time.perf_counter()
            proc = subprocess.run([sys.executable, "-c", LARGEST_PROCESS, sys.executable, "-m", "rigdyn", "run",
                                   str(config), "--out", str(out), *flags], capture_output=True, text=True)
            wall = time.perf_counter() - start
            if proc.returncode != 0:
                print(f"{n:>12} {how:<14} failed: {proc.stderr.strip().splitlines()[-1:]}")
                continue
            peak = int(proc.stdout.split()[-1]) / 1024
            with xr.open_dataset(out / "fig6.23.nc") as ds:
                job_s = float(ds["seconds"].sum())
                rotation[how] = ds["rotation_number"].values.copy()
            rate = n / job_s
            rates.setdefault(how, {})[n] = rate
            note = ""
            if len(rotation) == 2:
                a, b = rotation.values()
                note = f"R identical to in-process for {int(np.sum(a == b))} of {a.size} runs"
            print(f"{n:>12} {how:<14}{wall:>9.1f}{job_s:>9.1f}{rate:>11.0f}{peak:>9.0f}  {note}")
            shutil.rmtree(out, ignore_errors=True)
    for how, r in rates.items():
        if len(r) == 2:
            print(f"  {how}: throughput at {members} realisations / at 1000: {r[members] / r[1000]:.2f}")
    shutil.rmtree(work, ignore_errors=True)


def readme_example() -> str:
    """The first Python example of the README (the bouncing ball), timed: the time.time() after its
    first solve, and the numba compilations of the process."""
    readme = (HERE.parent / "README.md").read_text(encoding="utf-8")
    code = readme.split("## The Python API", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    lines = ["import time", "from numba.core import event", "compiles = event.RecordingListener()",
             'event.register("numba:compile", compiles)']
    for line in code.splitlines():
        lines.append(line)
        if line.startswith("sol = solve("):
            lines.append('print("first solve", time.time(), flush=True)')
    lines.append('print("compiles", sum(1 for _, e in compiles.buffer if e.is_start))')
    return "\n".join(lines) + "\n"


def script_times() -> None:
    """The README example run as ``python example.py`` twice, each in a new process with the same
    (first empty) caches: seconds from the start of the process to its first solve."""
    work = Path(tempfile.mkdtemp(prefix="rigdyn-script-"))
    env = dict(os.environ, RIGDYN_KERNEL_DIR=str(work / "kernels"), NUMBA_CACHE_DIR=str(work / "numba"))
    script = work / "example.py"
    script.write_text(readme_example(), encoding="utf-8")
    runs = []
    for _ in ("first", "second"):
        start = time.time()
        proc = subprocess.run([sys.executable, str(script)], env=env, cwd=work, capture_output=True, text=True)
        total = time.time() - start
        if proc.returncode != 0:
            print(f"README example as a script failed: {proc.stderr.strip().splitlines()[-1:]}")
            break
        found = {line.rsplit(" ", 1)[0]: float(line.rsplit(" ", 1)[1]) for line in proc.stdout.splitlines()
                 if line.startswith(("first solve ", "compiles "))}
        runs.append((found["first solve"] - start, total, int(found["compiles"])))
    else:
        print("README example as a script (kernels in __main__): " + "; ".join(
            f"{which} process: first solve after {first:.2f} s, done after {total:.1f} s, {n} numba compilations"
            for which, (first, total, n) in zip(("first", "second"), runs)))
    shutil.rmtree(work, ignore_errors=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes (a smoke run; timings mean little)")
    parser.add_argument("--only", default=",".join(WORKLOADS), help="comma-separated workloads, e.g. W1,W2")
    parser.add_argument("--workers", type=int, default=None, help="threads (default: numba's, all cores)")
    parser.add_argument("--json", type=Path, default=None, help="also write every measurement here")
    parser.add_argument("--scaling", action="store_true", help="W1 against members and threads")
    parser.add_argument("--compile", action="store_true",
                        help="time rigdyn reproduce --quick cold and warm, and the README example as a script")
    parser.add_argument("--maps", action="store_true", help="time the parameter maps (map.*)")
    parser.add_argument("--million", action="store_true",
                        help="Fig. 6.23 case c with 10^3 and 10^6 realisations, in-process and on local Dask")
    parser.add_argument("--million-members", type=int, default=1_000_000, help="realisations of the large run")
    parser.add_argument("--million-duration", type=float, default=100.0, help="rig time of each run [s]")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--size", default="full", help=argparse.SUPPRESS)
    parser.add_argument("--members", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--steps", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--path", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        if args.members:
            SIZES[args.size]["W1"] = {"members": args.members, "steps": args.steps}
        result = child(args.child, args.size, args.workers, args.path)
        result["peak_mb"] = peak_memory_mb()
        print(json.dumps(result))
        return 0
    size = "quick" if args.quick else "full"
    selected = [w.strip().upper() for w in args.only.split(",") if w.strip()]
    unknown = sorted(set(selected) - set(WORKLOADS))
    if unknown:
        parser.error(f"--only: got {','.join(unknown)}; allowed: {','.join(WORKLOADS)}")
    workers = args.workers or os.cpu_count()
    work = Path(tempfile.mkdtemp(prefix="rigdyn-bench-"))
    binaries, c_message = build_c(work)
    print(f"rigdyn benchmarks ({size} sizes), {workers} threads, {os.cpu_count()} cores; {c_message}\n")
    rows = []
    for workload in selected:
        ours = measure(f"{workload}:rigdyn", size, workers)
        ours.update(workload=workload, engine="rigdyn")
        rows.append(ours)
        if "error" in ours:
            ours["note"] = "failed: " + ours["error"]
            continue
        refs = [measure(f"{workload}:scipy", size, workers)]
        refs[0]["engine"] = "scipy"
        pendulum, drill = binaries.get("pendulum_ensembles"), binaries.get("drill_delayed_smc")
        c = None
        if workload in ("W1", "W2") and pendulum is not None:
            s = SIZES[size][workload]
            c = (w1_c(pendulum, s["members"], s["steps"], workers, work) if workload == "W1"
                 else w2_c(pendulum, s["grid"], s["periods"], workers, work))
        elif workload == "W3" and binaries.get("wave_wait_act") is not None:
            c = w3_c(binaries["wave_wait_act"], size, workers, work)
        elif workload == "W5" and drill is not None:
            c = w5_c(drill, size, workers, work)
        if c is not None:
            c["engine"] = "C"
            refs.append(c)
        for ref in refs:
            ref["workload"] = workload
            if "error" in ref:
                ref["note"] = "failed: " + ref["error"]
            else:
                ref["ratio"] = ref["wall_s"] / ours["wall_s"]
                ref["note"] = "; ".join(x for x in (ref.get("note", ""), agreement(workload, ours, ref)) if x)
                if workload == "W3" and ref["engine"] == "C" and ours.get("jobs_s"):
                    ref["note"] += f"; {ref['wall_s'] / ours['jobs_s']:.2f} x rigdyn's integration jobs"
            rows.append(ref)
    print_table(rows)
    print("\nvs rigdyn: the reference's wall time over rigdyn's (above 1: rigdyn is faster). Compile: the "
          "first call on a tiny input (numba cache load when warm).")
    if args.scaling:
        scaling(size, binaries.get("pendulum_ensembles"), work)
    if args.maps:
        maps(size, workers)
    if args.compile:
        compile_times()
    if args.million:
        million(args.million_members, args.million_duration, workers)
    if args.json:
        for r in rows:
            r.pop("output", None)
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    shutil.rmtree(work, ignore_errors=True)
    failed = [f"{r['workload']}:{r['engine']}" for r in rows if "error" in r]
    if failed:
        print(f"\nfailed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
