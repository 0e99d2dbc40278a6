"""Throughput of one Monte Carlo job in-process and on a local Dask cluster, with the per-task overhead.

    python benchmarks/executors.py [--members 8000] [--steps 10000] [--workers 2] [--chunk-sizes auto,50,500]

The job: the driven pendulum from seeded random initial states, RK4 at dt = 0.01 s, every chunk written
to a fresh chunk store (as a real run does). In-process means one process with ``--workers`` numba
threads; Dask means a LocalCluster of ``--workers`` worker processes with one thread each, on
127.0.0.1. Kernels are compiled (in every worker) before timing. The per-task overhead is what a task
costs beyond its computation:

    overhead per task = (wall time x chunks running at once - time inside run_chunk) / tasks

which also counts workers idle at the end of the job; the marginal cost of a task (the difference
between two fixed chunk sizes, per extra task) and the round trip of an empty Dask task isolate the
overhead itself. The results of every run are checked
to be bitwise those of the first. Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from rigdyn.examples.driven_pendulum_jobs import PendulumEnsembleConfig, monte_carlo_chunk, monte_carlo_job
from rigdyn.execute import DaskExecutor, LocalExecutor, run_job


def _warm(config: PendulumEnsembleConfig) -> None:
    """Compile the kernels in this process (run on every Dask worker)."""
    monte_carlo_chunk(config, np.arange(4), 0)


def _measure(label, job, executor, chunk_size, reference):
    with tempfile.TemporaryDirectory() as store:
        begin = time.perf_counter()
        result = run_job(job, executor=executor, store=store, chunk_size=chunk_size, log=lambda line: None)
        wall = time.perf_counter() - begin
    if reference is not None:
        same = all(result[k].tobytes() == reference[k].tobytes() for k in reference)
        assert same, f"{label}: results differ from the first run"
    tasks = result.computed_chunks
    overhead = max(0.0, wall * executor.slots - result.compute_seconds) / tasks
    steps = job.config.duration_s / job.config.step_s
    _measure.rows.append((tasks, wall * executor.slots - result.compute_seconds))
    print(f"{label:<34} {wall:7.2f} s {job.members / wall:9.0f} members/s {job.members * steps / wall / 1e6:7.1f} "
          f"M steps/s {tasks:5d} tasks {result.compute_seconds / tasks:7.3f} s/task "
          f"{overhead * 1e3:7.1f} ms overhead/task ({overhead / (overhead + result.compute_seconds / tasks):5.1%})")
    return result.arrays


def _marginal(label: str) -> None:
    """The cost of one more task: the overhead difference between the fixed chunk sizes, per task."""
    rows = [row for row, size in zip(_measure.rows, _measure.sizes) if size is not None]
    if len(rows) >= 2 and rows[0][0] != rows[-1][0]:
        (n_a, lost_a), (n_b, lost_b) = rows[0], rows[-1]
        print(f"{label}: marginal cost of a task {(lost_a - lost_b) / (n_a - n_b) * 1e3:.1f} ms "
              f"(from the runs with {n_a} and {n_b} tasks)")
    _measure.rows.clear()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--members", type=int, default=8000)
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--chunk-sizes", default="auto,50,500", help="comma-separated; 'auto' = planner")
    args = parser.parse_args()
    sizes = [None if s == "auto" else int(s) for s in args.chunk_sizes.split(",")]
    _measure.rows, _measure.sizes = [], sizes

    config = PendulumEnsembleConfig(duration_s=args.steps * 0.01, step_s=0.01, window_s=10.0)
    job = monte_carlo_job(config, members=args.members, seed=1)
    print(f"workload: driven pendulum Monte Carlo, {args.members} members x {args.steps} RK4 steps, "
          f"{args.workers} cores for each executor")

    reference = None
    local = LocalExecutor(args.workers)
    _warm(config)
    for size in sizes:
        reference = _measure(f"in-process, {args.workers} threads, chunk {size or 'auto'}", job, local, size,
                             reference)
    _marginal("in-process")

    begin = time.perf_counter()
    with DaskExecutor.local_cluster(args.workers) as dask:
        started = time.perf_counter() - begin
        begin = time.perf_counter()
        dask.client.run(_warm, config)
        print(f"dask: cluster start {started:.1f} s, compile on the workers {time.perf_counter() - begin:.1f} s, "
              f"empty-task round trip {dask.task_overhead_s * 1e3:.1f} ms")
        for size in sizes:
            _measure(f"dask, {args.workers} workers, chunk {size or 'auto'}", job, dask, size, reference)
        _marginal("dask")


if __name__ == "__main__":
    main()
