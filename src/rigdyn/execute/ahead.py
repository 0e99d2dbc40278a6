"""Scenarios run ahead, side by side, in worker processes, so that a cold cache compiles on every core.

numba compiles in one thread per process, and a cold kernel cache makes ``rigdyn reproduce`` mostly
compiling: each of the big integrators takes tens of seconds. :class:`RunAhead` starts a pool of
worker processes that run the command's scenarios (their ``run``, nothing else); the command takes
each Dataset from the pool as it is done (:meth:`RunAhead.in_turn`), writes it, and computes metrics
and plots itself, exactly as for a scenario it runs itself.
The CPU budget stays ``--workers``: P processes of ``workers // P`` threads each. Results do not
depend on threads or processes (see :mod:`rigdyn.execute`), so the files are the same. The generated
integrator files and numba's cache are shared through the disk (:mod:`rigdyn.core.codegen`), and two
workers that need one integrator at once compile it once (:func:`rigdyn.core.codegen.ready`).

Only scenarios that have not run since rigdyn's code or numba changed run ahead: with a warm cache,
starting the workers and loading each compiled integrator in each of them costs more than they save
(a warm ``reproduce --quick`` on 2 CPUs: 81 s with two workers, 70 s in one process). A stamp per
scenario under ``<kernel dir>/ran/<code key>`` records a successful run. Only the package's own
scenarios run ahead (a worker finds them by id in its own registry); a scenario registered at run
time (a test, a notebook), a non-local executor or a single scenario runs in the command's process
as before, and so does a scenario whose run failed in a worker (its error and traceback then come
from the command's process, as always).
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
import shutil
import signal
import sys
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

import numba
import pydantic

import rigdyn
from rigdyn.core.codegen import kernel_dir
from rigdyn.execute.context import ExecutorChoice, run_scenario
from rigdyn.execute.local import usable_cpus

__all__ = ["RunAhead"]


class RunAhead:
    """Worker processes running scenarios ahead of the command; a context manager.

    Parameters
    ----------
    jobs : sequence of (scenario, config)
        The command's scenarios with their configs, in the command's order.
    workers : int
        The command's ``--workers``: processes times threads per process stay within it.
    out : Path
        The ``--out`` folder (ensemble jobs keep their chunks in ``<out>/chunks``, as in-process).
    quick : bool
        Whether these are the reduced sizes (stamped apart from the full ones).
    chunk_size : int, optional
        The command's ``--chunk-size``.
    """

    def __init__(self, jobs: Sequence[tuple[Any, pydantic.BaseModel]], *, workers: int, out: Path,
                 quick: bool, chunk_size: int | None = None):
        self.quick = quick
        self._stamps = _stamps()
        ahead = [(s, c) for s, c in jobs if _packaged(s) and not self._stamp(s).exists()]
        self.processes = min(len(ahead), workers, usable_cpus())
        self.threads = max(1, workers // max(self.processes, 1))
        self._pool: ProcessPoolExecutor | None = None
        self._results: dict[str, Future] = {}
        if self.processes < 2:  # nothing runs side by side: the command runs every scenario itself
            return
        # spawn: a fresh interpreter, not a fork of one holding compiler and thread state; a worker
        # that dies (killed, out of memory) fails its scenarios, which the command then runs itself
        self._pool = ProcessPoolExecutor(self.processes, mp_context=multiprocessing.get_context("spawn"),
                                         initializer=_ignore_interrupts)
        for scenario, config in _spread(ahead):
            self._results[scenario.id] = self._pool.submit(
                _run, scenario.id, _name(scenario), config, self.threads, Path(out), chunk_size)

    def in_turn(self, jobs: Sequence[tuple[Any, Any]]) -> Iterator[tuple[Any, Any]]:
        """``jobs`` in the order the command best takes them: a scenario that ran ahead as soon as it is
        done, one the command runs itself while none is, so that the command never waits while it
        has work (it writes, analyses and plots each)."""
        pending = list(jobs)
        while pending:
            ahead = [job for job in pending if job[0].id in self._results]
            job = next((j for j in ahead if self._results[j[0].id].done()), None)
            job = job or next((j for j in pending if j[0].id not in self._results), None)
            if job is None:
                wait([self._results[j[0].id] for j in ahead], return_when=FIRST_COMPLETED)
                continue
            pending.remove(job)
            yield job

    def take(self, id_: str) -> tuple[Any, float] | None:
        """The Dataset of scenario ``id_`` and its run time [s] in a worker, waiting for it; None when it
        did not run ahead or failed there (the caller runs it)."""
        result = self._results.pop(id_, None)
        if result is None:
            return None
        try:
            return result.result()
        except Exception:  # noqa: BLE001 - run again in the command's process, which reports the error
            return None

    def record(self, scenario: Any) -> None:
        """Stamp a scenario that ran successfully: its integrators are compiled for this code (unless
        nothing is cached: RIGDYN_KERNEL_CACHE=0)."""
        if _packaged(scenario) and os.environ.get("RIGDYN_KERNEL_CACHE", "1") != "0":
            path = self._stamp(scenario)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.touch()

    def _stamp(self, scenario: Any) -> Path:
        return self._stamps / f"{_safe(scenario.id)}{'.quick' if self.quick else ''}"

    def close(self) -> None:
        """Stop the workers (those still running a scenario nobody will take, too)."""
        if self._pool is not None:
            for future in self._results.values():
                future.cancel()
            for process in list(getattr(self._pool, "_processes", {}).values()):  # running ones, too
                process.terminate()
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> "RunAhead":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _stamps() -> Path:
    """The stamp folder of this code: rigdyn's source files, numba, Python and numba's cache folder.
    Other code's stamps are removed (whose integrators this code does not use)."""
    package = Path(rigdyn.__file__).resolve().parent
    digest = hashlib.sha256(f"{numba.__version__} {sys.version} {os.environ.get('NUMBA_CACHE_DIR', '')}".encode())
    for path in sorted(package.rglob("*.py")):
        stat = path.stat()
        digest.update(f"{path.relative_to(package)} {stat.st_size} {stat.st_mtime_ns}\n".encode())
    folder = kernel_dir() / "ran" / digest.hexdigest()[:16]
    if not folder.exists() and folder.parent.is_dir():
        for other in folder.parent.iterdir():
            shutil.rmtree(other, ignore_errors=True)
    return folder


def _safe(id_: str) -> str:
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in id_)


def _packaged(scenario: Any) -> bool:
    """Whether a worker process finds this scenario in its own registry: one of rigdyn's (a worker
    checks that it is the same class)."""
    return type(scenario).__module__.startswith("rigdyn.")


def _name(scenario: Any) -> str:
    return f"{type(scenario).__module__}.{type(scenario).__qualname__}"


def _rig(scenario: Any) -> str:
    """The rig a scenario's module is named after (drill_smc -> drill)."""
    return type(scenario).__module__.rsplit(".", 1)[-1].lstrip("_").split("_")[0]


def _spread(jobs: list[tuple[Any, pydantic.BaseModel]]) -> list[tuple[Any, pydantic.BaseModel]]:
    """The jobs taking the rigs in turn: a rig's scenarios share compiled integrators, so the workers
    rarely compile the same one at once, and a rig's later scenarios find theirs compiled."""
    rigs: dict[str, list] = {}
    for job in jobs:
        rigs.setdefault(_rig(job[0]), []).append(job)
    queues = list(rigs.values())
    order = []
    while queues:
        order += [q.pop(0) for q in queues]
        queues = [q for q in queues if q]
    return order


def _ignore_interrupts() -> None:
    # Ctrl-C reaches the whole process group: the command handles it and terminates the workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _run(id_: str, name: str, config: pydantic.BaseModel, threads: int, out: Path,
         chunk_size: int | None) -> tuple[Any, float]:
    """Run one scenario in a worker: its Dataset and run time [s]."""
    from rigdyn.scenarios import registry

    scenario = registry.get(id_)
    if _name(scenario) != name:
        raise LookupError(f"scenario {id_} is {_name(scenario)} in a worker, not {name}")
    start = time.perf_counter()
    with ExecutorChoice(workers=threads).open(out=out, chunk_size=chunk_size, log=_log) as execution:
        ds = run_scenario(scenario, config, workers=threads, execution=execution)
    return ds, time.perf_counter() - start
