"""The in-process executor: chunks one after another, each on all of this process's threads.

:func:`~rigdyn.integrate.ensemble.simulate_ensemble` spreads a chunk's members over the threads
(:mod:`rigdyn.core.threads`), so running chunks concurrently would only oversubscribe the cores.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np

from rigdyn.errors import ConfigError
from rigdyn.execute.chunking import ChunkPlanner
from rigdyn.execute.job import Job, compute_chunk

__all__ = ["LocalExecutor"]

ChunkCallback = Callable[[int, int, dict[str, np.ndarray], float], None]


def usable_cpus() -> int:
    """CPUs this process may use (its affinity mask, where the platform has one)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


class LocalExecutor:
    """Run chunks in this process with compiled threads.

    Parameters
    ----------
    threads : int, optional
        Threads per chunk (default: the usable CPUs).
    """

    slots = 1  # one chunk at a time; its members run in parallel threads
    task_overhead_s = 1e-2  # writing a chunk file with its two fsyncs: 8 ms measured on ext4 [s]

    def __init__(self, threads: int | None = None):
        threads = usable_cpus() if threads is None else threads
        if isinstance(threads, bool) or int(threads) != threads or threads < 1:
            raise ConfigError("threads", threads, "an integer >= 1")
        self.threads_per_task = int(threads)

    @property
    def description(self) -> str:
        return f"in-process, {self.threads_per_task} thread{'s' * (self.threads_per_task > 1)}"

    def run_chunks(self, job: Job, planner: ChunkPlanner, done: ChunkCallback) -> None:
        """Compute every range the planner hands out, calling ``done(start, stop, arrays, seconds)``."""
        while (chunk := planner.next()) is not None:
            arrays, seconds = compute_chunk(job, *chunk, self.threads_per_task)
            planner.record(chunk[1] - chunk[0], seconds)
            done(*chunk, arrays, seconds)

    def close(self) -> None:
        """Nothing to release."""

    def __enter__(self) -> "LocalExecutor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
