"""Scenarios run ahead, side by side, in worker processes, so that a cold cache compiles on every core.

numba compiles in one thread per process, and a cold kernel cache makes ``rigdyn reproduce`` mostly
compiling: each of the big integrators takes tens of seconds. :class:`RunAhead` starts a pool of
worker processes that run the command's scenarios (their ``run`` and their figure); the command
takes each Dataset from the pool as it is done (:meth:`RunAhead.in_turn`), writes it and computes its
metrics, exactly as for a scenario it runs itself. The workers draw the figures: drawing is most of
what the command does per scenario, and a run's last, short scenarios would otherwise wait for it.
The command takes part: while it has no result to take, it runs the longest scenario that no worker
has started, as a worker runs it. The CPU budget stays ``--workers``: the command and P - 1 worker
processes, ``workers // P`` threads each. Results do not depend on threads or processes (see
:mod:`rigdyn.execute`), so the files are the same. The generated integrator files and numba's cache
are shared through the disk (:mod:`rigdyn.core.codegen`), and two processes that need one integrator
at once compile it once (:func:`rigdyn.core.codegen.ready`). Scenarios are taken longest first, by
the run times recorded in ``rigdyn/data/scenario_seconds.json`` (:func:`record_seconds`), so that
the run ends on short ones and nobody idles while another finishes a long one.

Every run of two or more scenarios with a local executor and ``--workers`` >= 2 runs ahead, with
warm caches too: a warm ``reproduce --quick`` on 2 CPUs takes 40 s run ahead and 66 s in one process
(with two workers besides the command, each loading every integrator it ran, it once took 81 s). Only
the package's own scenarios run ahead (a worker finds them by id in its own registry); a scenario
registered at run time (a test, a notebook), a non-local executor or a single scenario runs in the
command's process, and so does a scenario whose run failed in a worker (its error and traceback
then come from the command's process, as always).
"""

from __future__ import annotations

import json
import math
import multiprocessing
import signal
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from importlib import resources
from pathlib import Path
from typing import Any

import pydantic

from rigdyn.execute.context import ExecutorChoice, figure_png, run_scenario
from rigdyn.execute.local import usable_cpus

__all__ = ["SECONDS_PATH", "RunAhead", "record_seconds"]

SECONDS_PATH = Path(str(resources.files("rigdyn") / "data" / "scenario_seconds.json"))


class RunAhead:
    """Worker processes running scenarios ahead of the command; a context manager.

    Parameters
    ----------
    jobs : sequence of (scenario, config)
        The command's scenarios with their configs, in the command's order.
    workers : int
        The command's ``--workers``: participants (the command and its workers) times threads per
        process stay within it.
    out : Path
        The ``--out`` folder (ensemble jobs keep their chunks in ``<out>/chunks``, as in-process).
    quick : bool
        Whether these are the reduced sizes (whose recorded run times order them).
    chunk_size : int, optional
        The command's ``--chunk-size``.
    """

    def __init__(self, jobs: Sequence[tuple[Any, pydantic.BaseModel]], *, workers: int, out: Path,
                 quick: bool, chunk_size: int | None = None):
        self.quick = quick
        self._out, self._chunk_size = Path(out), chunk_size
        ahead = [(s, c) for s, c in jobs if _packaged(s)]
        # the command is one of the participants: it runs scenarios too while the workers do
        participants = min(len(ahead), workers, usable_cpus())
        self.processes = participants - 1 if participants > 1 else 0
        self.threads = max(1, workers // max(participants, 1))
        self._pool: ProcessPoolExecutor | None = None
        self._results: dict[str, Future] = {}
        self._jobs = {s.id: (s, c) for s, c in _longest_first(ahead, quick)}
        self._here: set[str] = set()  # taken back from the queue, not yet run
        self.taken_back: list[str] = []  # the scenarios the command took back from the queue and ran
        if self.processes == 0:  # nothing runs side by side: the command runs every scenario itself
            return
        # spawn: a fresh interpreter, not a fork of one holding compiler and thread state; a worker
        # that dies (killed, out of memory) fails its scenarios, which the command then runs itself
        self._pool = ProcessPoolExecutor(self.processes, mp_context=multiprocessing.get_context("spawn"),
                                         initializer=_ignore_interrupts)
        for id_, (scenario, config) in self._jobs.items():
            self._results[id_] = self._pool.submit(
                _run, id_, _name(scenario), config, self.threads, self._out, chunk_size)

    def in_turn(self, jobs: Sequence[tuple[Any, Any]]) -> Iterator[tuple[Any, Any]]:
        """``jobs`` in the order the command best takes them: a scenario that ran ahead as soon as it is
        done; else one the command runs itself (one not run ahead, or the longest still queued for
        the workers), so that the command never waits while it has work."""
        pending = list(jobs)
        while pending:
            ahead = [job for job in pending if job[0].id in self._results]
            job = next((j for j in ahead if self._results[j[0].id].done()), None)
            job = job or next((j for j in pending if j[0].id not in self._results), None)
            if job is None:
                job = self._take_back(ahead)
            if job is None:
                wait([self._results[j[0].id] for j in ahead], return_when=FIRST_COMPLETED)
                continue
            pending.remove(job)
            yield job

    def _take_back(self, ahead: list[tuple[Any, Any]]) -> tuple[Any, Any] | None:
        """The longest of ``ahead`` that no worker has started (taken off the queue), or None."""
        queued = {job[0].id: job for job in ahead}
        for id_ in self._jobs:  # longest first
            if id_ in queued and self._results[id_].cancel():
                del self._results[id_]
                self._here.add(id_)
                self.taken_back.append(id_)
                return queued[id_]
        return None

    def take(self, id_: str) -> tuple[Any, float, bytes | None] | None:
        """The Dataset of scenario ``id_``, its run time [s] and its figure (PNG, None where drawing it
        failed: the caller draws it and reports the error): from its worker, waiting for it, or run
        here as a worker runs it when :meth:`in_turn` took it back from the queue. None when it did not
        run ahead or failed (the caller runs it)."""
        if id_ in self._here:
            self._here.discard(id_)
            scenario, config = self._jobs[id_]
            try:
                return _run(id_, _name(scenario), config, self.threads, self._out, self._chunk_size)
            except Exception:  # noqa: BLE001 - run again by the caller, which reports the error
                return None
        result = self._results.pop(id_, None)
        if result is None:
            return None
        try:
            return result.result()
        except Exception:  # noqa: BLE001 - run again in the command's process, which reports the error
            return None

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


def _packaged(scenario: Any) -> bool:
    """Whether a worker process finds this scenario in its own registry: one of rigdyn's (a worker
    checks that it is the same class)."""
    return type(scenario).__module__.startswith("rigdyn.")


def _name(scenario: Any) -> str:
    return f"{type(scenario).__module__}.{type(scenario).__qualname__}"


def _longest_first(jobs: list[tuple[Any, pydantic.BaseModel]], quick: bool) -> list[tuple[Any, pydantic.BaseModel]]:
    """The jobs by their recorded run time, longest first (longest processing time first: the pool
    ends on short jobs); a scenario without a recorded time goes first, as it may be long."""
    seconds = json.loads(SECONDS_PATH.read_text(encoding="utf-8")).get("quick" if quick else "full", {})
    return sorted(jobs, key=lambda job: -seconds.get(job[0].id, math.inf))


def record_seconds(summary: Mapping[str, Any], path: str | Path | None = None) -> Path:
    """Write the run times [s] of a run's scenarios into the run-time table of its mode
    (:data:`SECONDS_PATH` by default), keeping the other entries; the order they give the run ahead
    is all they are used for. For the quick sizes, record a run from empty caches: there a
    scenario's compile is most of what the run waits for; the full sizes' times are mostly run time."""
    path = Path(path or SECONDS_PATH)
    data = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    mode = "quick" if summary["quick"] else "full"
    ran = {id_: round(entry["seconds"], 1) for id_, entry in summary["scenarios"].items() if entry["status"] == "ok"}
    data[mode] = dict(sorted({**data.get(mode, {}), **ran}.items()))
    path.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    return path


def _ignore_interrupts() -> None:
    # Ctrl-C reaches the whole process group: the command handles it and terminates the workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _run(id_: str, name: str, config: pydantic.BaseModel, threads: int, out: Path,
         chunk_size: int | None) -> tuple[Any, float, bytes | None]:
    """Run one scenario in a worker: its Dataset, run time [s] and figure (see :meth:`RunAhead.take`)."""
    import matplotlib

    from rigdyn.scenarios import registry

    matplotlib.use("agg")
    scenario = registry.get(id_)
    if _name(scenario) != name:
        raise LookupError(f"scenario {id_} is {_name(scenario)} in a worker, not {name}")
    start = time.perf_counter()
    with ExecutorChoice(workers=threads).open(out=out, chunk_size=chunk_size, log=_log) as execution:
        ds = run_scenario(scenario, config, workers=threads, execution=execution)
    try:
        png = figure_png(scenario, ds)
    except Exception:  # noqa: BLE001 - the command draws it again and reports the error
        png = None
    return ds, time.perf_counter() - start, png  # the drawing counted, as where the command draws

if __name__ == "__main__":  # python -m rigdyn.execute.ahead SUMMARY.json: record that run's times
    if len(sys.argv) != 2:
        sys.exit("usage: python -m rigdyn.execute.ahead SUMMARY.json")
    print(record_seconds(json.loads(Path(sys.argv[1]).read_text(encoding="utf-8"))))
