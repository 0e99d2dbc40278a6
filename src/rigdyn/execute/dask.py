"""The Dask executor: each task is one chunk of many members on a ``dask.distributed`` cluster.

Connect to a running scheduler (``dask scheduler``, workers started with ``dask worker ADDRESS``) with
:meth:`DaskExecutor.connect`, or start a cluster of worker processes on this machine with
:meth:`DaskExecutor.local_cluster`. Chunk results travel back to this process, which writes the store:
the workers need no shared file system, only rigdyn installed.

A worker process runs one chunk at a time, with as many threads as the worker has Dask threads
(``dask worker --nthreads``; :mod:`rigdyn.core.threads`): the kernels are compiled once per process,
and chunks run side by side in one process would only oversubscribe its cores.
When a worker dies, the scheduler runs its chunks elsewhere; chunks are pure, so nothing changes.
"""

from __future__ import annotations

import logging
import re
import socket
import statistics
import threading
import time
import warnings
from collections.abc import Callable

import numba
import numpy as np

from rigdyn.errors import ConfigError
from rigdyn.execute.chunking import ChunkPlanner
from rigdyn.execute.job import Job, compute_chunk

__all__ = ["DaskExecutor"]

CONNECT_TIMEOUT_S = 10.0  # to reach the scheduler [s]
WORKERS_TIMEOUT_S = 60.0  # for a first worker to join [s]
_ONE_CHUNK_PER_PROCESS = threading.Lock()


def _run_on_worker(job: Job, start: int, stop: int) -> tuple[dict[str, np.ndarray], float]:
    """The task: one chunk, on the worker's threads, one chunk per worker process at a time."""
    from distributed import get_worker

    try:
        state = get_worker().state
        threads = getattr(state, "nthreads", 1)
    except (ValueError, AttributeError):  # run outside a worker (tests, a synchronous scheduler)
        threads = 1
    with _ONE_CHUNK_PER_PROCESS:
        return compute_chunk(job, start, stop, min(threads, numba.config.NUMBA_NUM_THREADS))


def _noop() -> None:
    return None


def _import_distributed(option: str, value: str):
    try:
        import distributed
    except ImportError:
        raise ConfigError(option, value, "an installed dask.distributed: pip install 'rigdyn[dask]'") from None
    return distributed


def _tcp_address(address: str) -> tuple[str, int] | None:
    """(host, port) of a TCP scheduler address; None for other protocols (tls://, ucx://)."""
    found = re.fullmatch(r"(?:tcp://)?\[?([^\[\]/]+?)\]?:(\d+)", address)
    if found is None:
        if "://" in address:  # leave other protocols to distributed
            return None
        raise ConfigError("--scheduler", address, "a scheduler address, tcp://HOST:PORT")
    return found.group(1), int(found.group(2))


def _check_reachable(address: str, host_port: tuple[str, int] | None) -> None:
    """Fail fast on a refused TCP connection; distributed itself would retry until its timeout."""
    if host_port is None:
        return
    try:
        socket.create_connection(host_port, timeout=CONNECT_TIMEOUT_S).close()
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise ConfigError("--scheduler", address, f"the address of a running dask scheduler ({reason})") from None


class DaskExecutor:
    """Run chunks as tasks on a ``dask.distributed`` cluster.

    Parameters
    ----------
    client : distributed.Client
        A connected client.
    cluster : distributed.LocalCluster, optional
        A cluster this executor started, closed with it.
    """

    def __init__(self, client, cluster=None):
        self.client, self.cluster = client, cluster
        self.threads_per_task = 1

    @classmethod
    def connect(cls, address: str, *, timeout_s: float = CONNECT_TIMEOUT_S,
                workers_timeout_s: float = WORKERS_TIMEOUT_S) -> "DaskExecutor":
        """Connect to a running scheduler at ``address`` (``tcp://HOST:PORT``) and wait for a worker.

        Raises
        ------
        ConfigError
            If dask is not installed, the scheduler cannot be reached, or no worker joins in time.
        """
        host_port = _tcp_address(address)
        distributed = _import_distributed("--scheduler", address)
        _check_reachable(address, host_port)
        try:
            client = distributed.Client(address, timeout=timeout_s, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as error:
            raise ConfigError("--scheduler", address, f"a running dask scheduler ({error})") from None
        try:
            client.wait_for_workers(1, timeout=workers_timeout_s)
        except (TimeoutError, OSError):
            client.close()
            raise ConfigError("--scheduler", address, f"a scheduler with workers (none joined within "
                              f"{workers_timeout_s:.0f} s: start them with `dask worker {address}`)") from None
        return cls(client)

    @classmethod
    def local_cluster(cls, workers: int) -> "DaskExecutor":
        """Start a scheduler and ``workers`` worker processes (one thread each) on 127.0.0.1.

        Raises
        ------
        ConfigError
            If dask is not installed or the cluster does not start (the reason in one line).
        """
        spec = f"local:{workers}"
        distributed = _import_distributed("--cluster", spec)
        try:
            with warnings.catch_warnings():
                # the scheduler's HTTP endpoint moves to a free port when 8787 is taken: harmless
                warnings.filterwarnings("ignore", message="Port .* is already in use", category=UserWarning)
                cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                   host="127.0.0.1", dashboard_address=None,
                                                   # workers log tracebacks when the cluster shuts
                                                   # down; task errors still reach us as exceptions
                                                   silence_logs=logging.CRITICAL)
        except (RuntimeError, OSError, TimeoutError) as error:
            # e.g. a script without `if __name__ == "__main__":` cannot spawn worker processes
            raise ConfigError("--cluster", spec, f"a cluster that starts ({type(error).__name__}: {error})") from None
        try:
            client = distributed.Client(cluster, set_as_default=False)
            client.wait_for_workers(workers, timeout=WORKERS_TIMEOUT_S)
        except BaseException:
            cluster.close()
            raise
        return cls(client, cluster)

    @property
    def slots(self) -> int:
        """Chunks that run at once: one per worker process."""
        return max(1, len(self.client.scheduler_info().get("workers", {})))

    @property
    def description(self) -> str:
        where = "local cluster" if self.cluster is not None else self.client.scheduler.address
        return f"dask ({where}), {self.slots} worker{'s' * (self.slots > 1)}"

    @property
    def task_overhead_s(self) -> float:
        """Round trip of an empty task [s] (median of 10), measured once."""
        if not hasattr(self, "_overhead"):
            times = []
            for _ in range(10):
                begin = time.perf_counter()
                self.client.submit(_noop, pure=False).result()
                times.append(time.perf_counter() - begin)
            self._overhead = statistics.median(times)
        return self._overhead

    def run_chunks(self, job: Job, planner: ChunkPlanner,
                   done: Callable[[int, int, dict[str, np.ndarray], float], None]) -> None:
        """Keep two chunks per worker in flight; call ``done(start, stop, arrays, seconds)`` for each."""
        from distributed import as_completed

        pending: dict = {}
        finished = as_completed(loop=self.client.loop)

        def submit() -> None:
            chunk = planner.next()
            if chunk is not None:
                key = f"rigdyn-{job.name}-{job.config_hash[:16]}-{chunk[0]}-{chunk[1]}"
                future = self.client.submit(_run_on_worker, job, *chunk, key=key)
                pending[future] = chunk
                finished.add(future)

        try:
            for _ in range(2 * self.slots):
                submit()
            for future in finished:
                arrays, seconds = future.result()
                start, stop = pending.pop(future)
                planner.record(stop - start, seconds)
                done(start, stop, arrays, seconds)
                submit()
        finally:
            for future in pending:  # an error or Ctrl-C: do not leave work running for nobody
                future.cancel()

    def close(self) -> None:
        """Disconnect, and stop the cluster if this executor started it."""
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self) -> "DaskExecutor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
