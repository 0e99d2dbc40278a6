"""Run a job on an executor, into a store: reuse what is finished, compute what is missing."""

from __future__ import annotations

import datetime
import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import xarray as xr

import rigdyn
from rigdyn.core.progress import Progress
from rigdyn.errors import ConfigError
from rigdyn.execute.chunking import ChunkPlanner, gaps
from rigdyn.execute.job import Job
from rigdyn.execute.local import LocalExecutor
from rigdyn.execute.store import ChunkStore

__all__ = ["ChunkDone", "Executor", "JobResult", "run_job"]

logger = logging.getLogger("rigdyn.execute")


class Executor(Protocol):
    """What :func:`run_job` needs from an executor (:class:`LocalExecutor`, :class:`DaskExecutor`)."""

    slots: int  # chunks that run at once
    threads_per_task: int
    task_overhead_s: float  # cost of a task beyond its computation [s]
    description: str

    def run_chunks(self, job: Job, planner: ChunkPlanner,
                   done: Callable[[int, int, dict[str, np.ndarray], float], None]) -> None: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class ChunkDone:
    """A chunk just written: members ``start`` to ``stop - 1``, computed in ``seconds`` [s]."""

    start: int
    stop: int
    seconds: float
    computed_members: int  # in this run so far, this chunk included


@dataclass(frozen=True)
class JobResult:
    """Every member's arrays, in member order, and how this run got them.

    Attributes
    ----------
    job : Job
    arrays : dict of str to ndarray
        One row per member.
    reused_chunks, reused_members : int
        Found finished in the store.
    computed_chunks, computed_members : int
        Computed by this run.
    seconds : float
        Wall time of the run [s].
    compute_seconds : float
        Time spent inside ``run_chunk``, summed over the chunks this run computed [s].
    executor : str
        Where it ran.
    """

    job: Job
    arrays: dict[str, np.ndarray]
    reused_chunks: int
    reused_members: int
    computed_chunks: int
    computed_members: int
    seconds: float
    compute_seconds: float
    executor: str

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def to_dataset(self) -> xr.Dataset:
        """The arrays on a ``member`` dimension with units and long names, and the job's provenance."""
        job = self.job
        data = {}
        for v in job.variables:
            a = self.arrays[v.name]
            dims = ("member",) + tuple(f"{v.name}_axis{k}" for k in range(1, a.ndim))
            data[v.name] = xr.Variable(dims, a, {"units": v.unit, "long_name": v.long_name or v.name})
        member = ("member", np.arange(job.members), {"units": "1", "long_name": "member index"})
        return xr.Dataset(data, coords={"member": member}, attrs=job_attrs(job))


def job_attrs(job: Job) -> dict[str, str | int]:
    """Provenance of a job's results: its config, seed and hash, as NetCDF-storable attributes."""
    return {
        "job": job.name,
        "config": job.config.model_dump_json(),
        "config_type": f"{type(job.config).__module__}.{type(job.config).__qualname__}",
        "config_hash": job.config_hash,
        "seed": int(job.seed) if job.seed < 2**63 else str(job.seed),
        "members": int(job.members),
        "rigdyn_version": rigdyn.__version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


class _MemoryStore:
    """A store that keeps chunks in memory (no folder: nothing to resume)."""

    def __init__(self, job: Job):
        self.job, self._chunks = job, {}
        self.finished: list[tuple[int, int]] = []

    def __enter__(self) -> "_MemoryStore":
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def write(self, start: int, stop: int, arrays: Mapping[str, np.ndarray]) -> None:
        self._chunks[start] = arrays

    def record_run(self, **facts: Any) -> None:
        pass

    def load(self) -> dict[str, np.ndarray]:
        pieces = [self._chunks[k] for k in sorted(self._chunks)]
        return {v.name: np.concatenate([p[v.name] for p in pieces]) for v in self.job.variables}


def run_job(job: Job, *, executor: Executor | None = None, store: str | Path | None = None,
            chunk_size: int | None = None, log: Callable[[str], None] | None = None,
            on_chunk: Callable[[ChunkDone], None] | None = None) -> JobResult:
    """Compute every member of ``job``, reusing the chunks already in ``store``.

    Parameters
    ----------
    job : Job
    executor : Executor, optional
        Where chunks run (default: :class:`LocalExecutor` on all usable CPUs).
    store : str or Path, optional
        Folder of the job's chunk store; None keeps chunks in memory only.
    chunk_size : int, optional
        Members per task; None chooses it so that the per-task overhead stays below 2 %.
    log : callable, optional
        Receives one line before and one after the run (default: the ``rigdyn.execute`` logger).
    on_chunk : callable, optional
        Called with a :class:`ChunkDone` after each chunk is stored.

    Returns
    -------
    JobResult

    Raises
    ------
    ConfigError
        For a bad ``chunk_size``, or a store that holds another job's results or a corrupted chunk
        (the store is then left as it was).
    """
    if chunk_size is not None and (isinstance(chunk_size, bool) or int(chunk_size) != chunk_size or chunk_size < 1):
        raise ConfigError("--chunk-size", chunk_size, "an integer >= 1")
    executor = executor or LocalExecutor()
    log = log or logger.info
    begin = time.perf_counter()
    with (ChunkStore(store, job) if store is not None else _MemoryStore(job)) as chunks:
        reused = list(chunks.finished)
        reused_members = sum(stop - start for start, stop in reused)
        missing = gaps(job.members, reused)
        where = f" in {store}" if store is not None else ""
        log(f"{job.name}: reusing {len(reused)} chunks ({reused_members} of {job.members} members){where}; "
            f"computing {job.members - reused_members} members ({executor.description})")
        planner = ChunkPlanner(missing, slots=executor.slots, overhead_s=executor.task_overhead_s,
                               chunk_size=chunk_size, threads=executor.threads_per_task)
        tally = {"chunks": 0, "members": 0, "seconds": 0.0}
        bar = Progress(job.name, job.members, "member", initial=reused_members)

        def done(start: int, stop: int, arrays: dict[str, np.ndarray], seconds: float) -> None:
            chunks.write(start, stop, arrays)
            tally["chunks"] += 1
            tally["members"] += stop - start
            tally["seconds"] += seconds
            bar.update(stop - start)
            if on_chunk is not None:
                on_chunk(ChunkDone(start, stop, seconds, tally["members"]))

        complete = False
        try:
            executor.run_chunks(job, planner, done)
            complete = True
        finally:
            bar.close()
            chunks.record_run(reused_chunks=len(reused), reused_members=reused_members,
                              computed_chunks=tally["chunks"], computed_members=tally["members"],
                              executor=executor.description, complete=complete)
        arrays = chunks.load()
    seconds = time.perf_counter() - begin
    result = JobResult(job, arrays, len(reused), reused_members, tally["chunks"], tally["members"],
                       seconds, tally["seconds"], executor.description)
    log(f"{job.name}: done in {seconds:.1f} s: {result.reused_chunks} chunks reused, "
        f"{result.computed_chunks} computed ({result.computed_members} members)")
    return result
