"""What a scenario is handed to run its ensemble jobs: an executor, a chunk size and a store folder.

A scenario opts in by accepting an ``execution`` keyword::

    def run(self, config, *, workers, execution=None):
        execution = execution or Execution.local(workers)
        result = execution.run(my_job(config))

Scenarios written as ``run(config, *, workers)`` keep working: they are called as before. Under the
command line each scenario's jobs keep their chunks in ``<out>/chunks/<scenario id>/<job name>/``,
next to a ``scenario.json`` recording the scenario's config, so that a rerun into the same ``--out``
resumes, and a rerun with another config is refused before anything in the folder is touched.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import inspect
import json
import os
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pydantic

from rigdyn.errors import ConfigError
from rigdyn.execute.job import Job
from rigdyn.execute.local import LocalExecutor
from rigdyn.execute.runner import Executor, JobResult, run_job
from rigdyn.execute.store import verify_folder

__all__ = ["Execution", "ExecutorChoice", "check_out_folder", "figure_png", "run_scenario"]

MARKER = "scenario.json"


@dataclass(frozen=True)
class Execution:
    """Where and how ensemble jobs run.

    Parameters
    ----------
    executor : Executor
        :class:`~rigdyn.execute.local.LocalExecutor` or :class:`~rigdyn.execute.dask.DaskExecutor`.
    chunk_size : int, optional
        Members per task (None: chosen from measured times).
    stores : Path, optional
        Folder under which each job keeps its chunks in ``<stores>/<job name>``; None: in memory.
    log : callable, optional
        Receives progress lines (reused and computed chunks).
    """

    executor: Executor
    chunk_size: int | None = None
    stores: Path | None = None
    log: Callable[[str], None] | None = None
    _scenario: tuple[str, str] | None = None  # (id, config JSON) recorded in scenario.json

    @classmethod
    def local(cls, workers: int | None = None) -> "Execution":
        """In-process execution on ``workers`` threads, chunks kept in memory."""
        return cls(LocalExecutor(workers))

    def run(self, job: Job) -> JobResult:
        """Run ``job`` (see :func:`~rigdyn.execute.runner.run_job`), resuming from its store."""
        store = None
        if self.stores is not None:
            store = self.stores / job.name
            self._mark()
        return run_job(job, executor=self.executor, store=store, chunk_size=self.chunk_size, log=self.log)

    def for_scenario(self, id_: str, config: pydantic.BaseModel) -> "Execution":
        """The execution of one scenario: its stores in ``<stores>/<id>``."""
        stores = None if self.stores is None else self.stores / _safe(id_)
        return dataclasses.replace(self, stores=stores, _scenario=(id_, config.model_dump_json()))

    def _mark(self) -> None:
        if self._scenario is None:
            return
        id_, config = self._scenario
        path = self.stores / MARKER
        if path.exists():
            _check_marker(path, id_, config)
            return
        self.stores.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{MARKER}.tmp-{os.getpid()}")
        tmp.write_text(json.dumps({"scenario": id_, "config": json.loads(config), "config_hash": _hash(config)},
                                  indent=1), encoding="utf-8")
        os.replace(tmp, path)


def _safe(id_: str) -> str:
    return re.sub(r"[^\w.-]", "_", id_)


def _hash(config_json: str) -> str:
    return hashlib.sha256(config_json.encode()).hexdigest()


def _check_marker(path: Path, id_: str, config_json: str) -> None:
    try:
        recorded = json.loads(path.read_text(encoding="utf-8")).get("config_hash")
    except (OSError, ValueError, AttributeError):
        recorded = None
    if recorded != _hash(config_json):
        raise ConfigError("--out", str(path.parent.parent.parent),
                          f"a folder without results of another {id_} config ({path.parent} holds them): "
                          f"use another --out, or delete {path.parent} to recompute")


def check_out_folder(out: Path, scenarios: Sequence[tuple[Any, Callable[[], pydantic.BaseModel]]]) -> None:
    """Refuse, before anything is written, an ``--out`` whose chunks a rerun must not use.

    That is a scenario's chunks from another config of it, or a corrupted chunk.

    Parameters
    ----------
    out : Path
        The command's ``--out`` folder.
    scenarios : sequence of (scenario, configure)
        Each scenario with the callable that makes its config; a config that cannot be made is
        skipped here (running it reports the error).

    Raises
    ------
    ConfigError
        Naming the folder or chunk and how to proceed.
    """
    for scenario, configure in scenarios:
        folder = out / "chunks" / _safe(scenario.id)
        if not folder.is_dir():
            continue
        if (folder / MARKER).exists():
            try:
                config = configure()
            except Exception:  # noqa: BLE001 - reported when the scenario runs
                config = None
            if config is not None:
                _check_marker(folder / MARKER, scenario.id, config.model_dump_json())
        for store in sorted(p for p in folder.iterdir() if p.is_dir()):
            verify_folder(store)


def run_scenario(scenario: Any, config: pydantic.BaseModel, *, workers: int,
                 execution: Execution | None) -> Any:
    """Call ``scenario.run``, handing it ``execution`` only if it accepts that keyword."""
    if execution is not None and _accepts_execution(scenario.run):
        return scenario.run(config, workers=workers, execution=execution.for_scenario(scenario.id, config))
    return scenario.run(config, workers=workers)


def figure_png(scenario: Any, ds: Any) -> bytes:
    """The scenario's figure of ``ds``, as ``<out>/<id>.png`` holds it (PNG, 120 dpi)."""
    import io

    from matplotlib import pyplot as plt

    figure = scenario.plot(ds)
    try:
        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", dpi=120)
        return buffer.getvalue()
    finally:
        plt.close(figure)  # figures made through pyplot stay alive until closed


def _accepts_execution(function: Callable[..., Any]) -> bool:
    try:
        parameters = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):
        return False
    return any(p.name == "execution" or p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters)


@dataclass(frozen=True)
class ExecutorChoice:
    """The executor named on the command line, validated but not yet started.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running ``dask.distributed`` scheduler (``--scheduler``).
    cluster : str, optional
        ``local:N``: a cluster of N worker processes on this machine (``--cluster``).
    workers : int, optional
        Threads of the in-process executor (``--workers``).
    """

    scheduler: str | None = None
    cluster: str | None = None
    workers: int | None = None

    def __post_init__(self) -> None:
        if self.scheduler is not None and self.cluster is not None:
            raise ConfigError("--cluster", self.cluster, "nothing when --scheduler is given (one executor)")
        if self.scheduler is not None and not self.scheduler.strip():
            raise ConfigError("--scheduler", self.scheduler, "a scheduler address, tcp://HOST:PORT")
        if self.cluster is not None:
            _ = self.cluster_workers  # raises for a bad spec

    @property
    def cluster_workers(self) -> int:
        found = re.fullmatch(r"local:(\d+)", self.cluster or "")
        if found is None or int(found.group(1)) < 1:
            raise ConfigError("--cluster", self.cluster, "local:N, with N >= 1 worker processes (e.g. local:4)")
        return int(found.group(1))

    def start(self) -> Executor:
        """Connect or start the executor.

        Raises
        ------
        ConfigError
            If the scheduler cannot be reached, has no workers, or dask is not installed.
        """
        if self.scheduler is not None:
            from rigdyn.execute.dask import DaskExecutor

            return DaskExecutor.connect(self.scheduler.strip())
        if self.cluster is not None:
            from rigdyn.execute.dask import DaskExecutor

            return DaskExecutor.local_cluster(self.cluster_workers)
        return LocalExecutor(self.workers)

    @contextlib.contextmanager
    def open(self, *, out: Path | None, chunk_size: int | None = None,
             log: Callable[[str], None] | None = None) -> Iterator[Execution]:
        """Start the executor and yield an :class:`Execution` keeping stores in ``<out>/chunks``."""
        executor = self.start()
        try:
            yield Execution(executor, chunk_size, None if out is None else Path(out) / "chunks", log)
        finally:
            executor.close()
