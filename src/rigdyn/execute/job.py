"""The job: an ensemble written as chunks of one pure function.

A job is a configuration, a master seed, a member count and a pure function
``run_chunk(config, member_indices, seed) -> {name: array}`` whose arrays have one row per member (the
first axis). Member ``m`` must depend only on ``(config, m, seed)``: then the chunking, the number of
threads and the executor cannot change a single bit of the result, and a chunk computed yesterday is
as good as one computed now (design principles 7 and 8).

Turning an ensemble into a job::

    def run_chunk(config, members, seed):
        keys = member_keys(seed, members)              # random keys by *global* member index
        x0 = np.column_stack([uniforms(keys, 0, 0, -np.pi, np.pi), uniforms(keys, 1, 0, -1, 1)])
        ens = simulate_members(system, x0, (0.0, config.duration_s), config.step_s,
                               members=members, seed=seed, save_every=n_steps)
        return {"theta_final": ens.x_final[:, 0], "status": ens.status}

    job = Job("pendulum.monte_carlo", config, members=20_000, seed=1, run_chunk=run_chunk,
              variables=(Variable("theta_final", "rad", "final angle"), Variable("status", "1", "status")))

``run_chunk`` must be importable by name (a module-level function, or a :func:`functools.partial` of
one): Dask workers receive it by reference, and its name is part of the job's identity.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
import pydantic

import rigdyn
from rigdyn.core.system import System, Variable
from rigdyn.core.threads import thread_count
from rigdyn.errors import ConfigError
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.solution import EnsembleResult

__all__ = ["Job", "compute_chunk", "simulate_members", "task_threads"]

ChunkFunction = Callable[[Any, np.ndarray, int], Mapping[str, np.ndarray]]


@dataclass(frozen=True)
class Job:
    """An ensemble of ``members`` members, each a pure function of (config, member index, seed).

    Parameters
    ----------
    name : str
        What the job computes (``"pendulum.monte_carlo"``); also the name of its store folder.
    config : pydantic.BaseModel
        The job's configuration: frozen and JSON-serialisable (a :class:`rigdyn.config.Config`).
    members : int
        Number of members, indexed 0 to ``members - 1``.
    seed : int
        Master seed; member ``m`` draws from the key of ``(seed, m)`` (:mod:`rigdyn.core.random`).
    run_chunk : callable
        ``run_chunk(config, member_indices, seed) -> {name: array}``; each array has
        ``len(member_indices)`` rows, one per member in the order given.
    variables : tuple of Variable
        Name, unit and long name of every array ``run_chunk`` returns (and of nothing else).
    """

    name: str
    config: pydantic.BaseModel
    members: int
    seed: int
    run_chunk: ChunkFunction = field(compare=False)
    variables: tuple[Variable, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or any(c in self.name for c in "/\\:"):
            raise ConfigError("job.name", self.name, "a non-empty name without '/', '\\' or ':'")
        if isinstance(self.members, bool) or int(self.members) != self.members or self.members < 1:
            raise ConfigError("job.members", self.members, "an integer >= 1")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise ConfigError("job.seed", self.seed, "an integer >= 0 (numpy SeedSequence entropy)")
        if not isinstance(self.config, pydantic.BaseModel) or not self.config.model_config.get("frozen"):
            raise ConfigError("job.config", type(self.config).__name__, "a frozen pydantic model (rigdyn Config)")
        if not self.variables or len({v.name for v in self.variables}) != len(self.variables):
            raise ConfigError("job.variables", [v.name for v in self.variables], "distinct names, at least one")
        _callable_name(self.run_chunk)  # fails now, not on a worker, if it cannot be named

    def identity(self) -> dict[str, Any]:
        """Everything the results depend on, as plain JSON (the store compares it field by field)."""
        return {
            "job": self.name,
            "run_chunk": _callable_name(self.run_chunk),
            "config_type": f"{type(self.config).__module__}.{type(self.config).__qualname__}",
            "config": json.loads(self.config.model_dump_json()),
            "members": int(self.members),
            "seed": int(self.seed),
            "variables": [[v.name, v.unit, v.long_name] for v in self.variables],
            # a new version may compute other bits (a fixed kernel): never mix chunks across versions
            "rigdyn_version": rigdyn.__version__,
        }

    @functools.cached_property
    def config_hash(self) -> str:
        """SHA-256 of :meth:`identity` (hex), recorded with every chunk."""
        return identity_hash(self.identity())


def identity_hash(identity: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of a job identity in canonical JSON."""
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()


def _callable_name(function: Any) -> str:
    """``module.qualname`` of a module-level function, recursively for functools.partial."""
    if isinstance(function, functools.partial):
        args = ", ".join(_callable_name(a) if callable(a) else repr(a) for a in function.args)
        return f"{_callable_name(function.func)}({args})"
    module, qualname = getattr(function, "__module__", None), getattr(function, "__qualname__", "")
    if not module or not qualname or "<" in qualname:
        raise ConfigError("job.run_chunk", function, "a module-level function (or a functools.partial of one), "
                          "so that workers can import it")
    return f"{module}.{qualname}"


def task_threads() -> int:
    """Threads the executor gave the chunk now running: pass it as ``simulate_ensemble(workers=...)``.

    Returns
    -------
    int
        numba's thread count for the calling thread, which :func:`compute_chunk` sets per task
        (``rigdyn.core.threads.thread_count``, the kernels' default).
    """
    return thread_count()


def compute_chunk(job: Job, start: int, stop: int, threads: int) -> tuple[dict[str, np.ndarray], float]:
    """Run members ``start`` to ``stop - 1`` of ``job`` with ``threads`` numba threads.

    Returns
    -------
    arrays : dict of str to ndarray
        The chunk's arrays, checked against ``job.variables`` (one row per member).
    seconds : float
        Time spent in ``run_chunk`` [s], for the chunk planner.
    """
    previous = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    begin = time.perf_counter()
    try:
        out = job.run_chunk(job.config, np.arange(start, stop, dtype=np.int64), job.seed)
    finally:
        numba.set_num_threads(previous)
    seconds = time.perf_counter() - begin
    return _checked(job, out, stop - start), seconds


def _checked(job: Job, out: Mapping[str, Any], n: int) -> dict[str, np.ndarray]:
    names = [v.name for v in job.variables]
    if not isinstance(out, Mapping) or sorted(out) != sorted(names):
        got = sorted(out) if isinstance(out, Mapping) else type(out).__name__
        raise TypeError(f"{job.name}: run_chunk returned {got}; expected a dict with the keys {names}")
    arrays = {name: np.ascontiguousarray(out[name]) for name in names}
    wrong = [f"{k} {a.shape}" for k, a in arrays.items() if a.ndim < 1 or a.shape[0] != n or a.dtype == object]
    if wrong:
        raise TypeError(f"{job.name}: run_chunk arrays must have {n} rows of numbers; got {', '.join(wrong)}")
    return arrays


_TAKES_MEMBER_INDEX = "member_index" in inspect.signature(simulate_ensemble).parameters


def simulate_members(system: System, x0, t_span, dt, *, members: np.ndarray, seed: int,
                     **options: Any) -> EnsembleResult:
    """:func:`~rigdyn.integrate.ensemble.simulate_ensemble` for the members of one chunk.

    Row ``j`` of ``x0`` is job member ``members[j]``; random draws inside the system (its ``sample``
    kernel) must use that member's key, not the key of row ``j``, or the chunking would change them.

    Parameters
    ----------
    system, x0, t_span, dt
        As for ``simulate_ensemble`` (``t_span`` and ``dt`` in s).
    members : array of int
        Global index of each row of ``x0``.
    seed : int
        The job's master seed.
    **options
        Other ``simulate_ensemble`` keywords; ``workers`` defaults to :func:`task_threads`.

    Raises
    ------
    ConfigError
        For a system that draws random numbers while this rigdyn's ``simulate_ensemble`` keys its
        members by row (it then lacks the ``member_index`` argument).
    """
    options.setdefault("workers", task_threads())
    if _TAKES_MEMBER_INDEX:
        return simulate_ensemble(system, x0, t_span, dt, seed=seed, member_index=members, **options)
    if system.sample is not None:
        # the row keys of simulate_ensemble would make the noise depend on the chunk boundaries
        raise ConfigError(f"{system.name}.sample", "a random sample kernel",
                          "no sample kernel in chunked jobs until simulate_ensemble takes member_index")
    return simulate_ensemble(system, x0, t_span, dt, seed=seed, **options)
