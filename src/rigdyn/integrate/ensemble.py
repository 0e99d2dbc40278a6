"""Many members of one system on the compiled fixed-step engine, chunks of them side by side on threads.

Each member is a pure function of its initial state, parameters and random key (derived from the
master seed and the member's index), so the arrays are identical for any chunk size and any number of
threads.

Reducers (:mod:`rigdyn.integrate.reducers`) summarise each member while it is integrated; with them
and no ``save_every`` nothing but the summaries and the final states is kept, so the memory of an
ensemble is a few numbers per member, not its trajectories.
"""

from __future__ import annotations

import numpy as np

from rigdyn.core.codegen import ready
from rigdyn.core.random import member_keys
from rigdyn.core.system import System
from rigdyn.core.threads import run_blocks
from rigdyn.errors import ConfigError, Status
from rigdyn.integrate.assemble import compiled, history_span, lag_values
from rigdyn.integrate.reducers import plan
from rigdyn.integrate.solution import EnsembleResult


def _as_rows(name: str, values, n: int, width: int) -> np.ndarray:
    a = np.ascontiguousarray(np.atleast_2d(np.asarray(values, dtype=np.float64)))
    if a.shape[1] != width or a.shape[0] not in (1, n):
        raise ConfigError(name, f"array of shape {a.shape}", f"shape ({n}, {width}) or ({width},)")
    return a


def simulate_ensemble(
    system: System,
    x0,
    t_span: tuple[float, float],
    dt: float,
    *,
    params=None,
    z0=None,
    mode0: str | None = None,
    seed: int = 0,
    member_index=None,
    save_every: int | None = None,
    reducers=(),
    workers: int | None = None,
    chunk_size: int = 64,
    max_event_rate: float = 1e6,
) -> EnsembleResult:
    """Integrate every member of an ensemble with fixed-step RK4 and located guard crossings.

    Parameters
    ----------
    system : System
        The model (with its default parameters).
    x0 : array (members, n_states)
        Initial states (SI units of ``system.states``).
    t_span : (float, float)
        Start and end time [s]; the end is rounded to a whole number of steps.
    dt : float
        Step [s]. ``system.sample_period`` must be a whole number of steps.
    params : array (members, n_params) or (n_params,), optional
        Parameter arrays per member (``Params.to_array()`` rows); default: ``system.params``.
    z0 : array (members, n_discrete) or (n_discrete,), optional
        Initial discrete states (default zeros).
    mode0 : str, optional
        Initial mode of every member (default: the first mode).
    seed : int
        Master seed; member j draws from the key of (seed, member_index[j]).
    member_index : array of int (members,), optional
        Global indices of these members in a larger ensemble (default 0, 1, ...), so that a chunk of
        an ensemble draws the same numbers as the whole.
    save_every : int, optional
        Store the state every this many steps (the final state is always returned). Default: every
        step without reducers, no trajectory with them.
    reducers : sequence of reducers, optional
        Summaries computed while integrating (``Window``, ``Last``, ``Spectrum``, ``EventCounts``,
        ``ModeTimes``, ``Custom`` of :mod:`rigdyn.integrate.reducers`), in ``result.summaries``.
    workers : int, optional
        Threads (default: numba's thread count for the calling thread).
    chunk_size : int
        Members per block; each thread runs one block at a time, taking the next as it is done.
    max_event_rate : float
        Events per second [1/s] above which a member ends with status EVENT_CAP.

    Returns
    -------
    EnsembleResult
    """
    x0 = np.atleast_2d(np.asarray(x0, dtype=np.float64))
    n, nx = x0.shape
    if nx != system.n_states:
        raise ConfigError("x0", f"array with {nx} states", f"{system.n_states} states ({', '.join(system.state_names)})")
    t0, t1 = map(float, t_span)
    if not t1 > t0:
        raise ConfigError("t_span", t_span, "an increasing pair (t0, t1)")
    if not dt > 0:
        raise ConfigError("dt", dt, "a step > 0 [s]")
    if save_every is None:
        save_every = 0 if reducers else 1
    for name, value, low in (("save_every", save_every, 0), ("chunk_size", chunk_size, 1)):
        if int(value) != value or value < low:
            raise ConfigError(name, value, f"an integer >= {low}")
    if workers is not None and (int(workers) != workers or workers < 1):
        raise ConfigError("workers", workers, "an integer >= 1")
    if member_index is not None and np.shape(member_index) != (n,):
        raise ConfigError("member_index", f"shape {np.shape(member_index)}", f"one index per member, shape ({n},)")
    n_steps = int(round((t1 - t0) / dt))
    sample_every = 1
    if system.sample is not None:
        sample_every = int(round(system.sample_period / dt))
        if sample_every < 1 or abs(sample_every * dt - system.sample_period) > 1e-9 * system.sample_period:
            raise ConfigError("dt", dt, f"a whole fraction of the sample period {system.sample_period} s")
    P = _as_rows("params", system.params.to_array() if params is None else params, n, len(system.params.to_array()))
    run_P = system.run_params(P)  # with the lags given as numbers; a lag is a value of each member
    lags = lag_values(system, run_P)
    nz = len(system.discrete)
    Z = np.zeros((n, nz)) if z0 is None else _as_rows("z0", z0, n, nz).copy()
    if Z.shape[0] == 1 and n > 1:
        Z = np.repeat(Z, n, axis=0)
    M = np.full(n, system.mode_index(mode0) if mode0 else 0, dtype=np.int64)
    X = np.ascontiguousarray(x0.copy())
    reducing = plan(system, reducers, t0, dt, n_steps)
    acc, custom = reducing.accumulators(n)
    n_save = n_steps // save_every + 1 if save_every else 0
    out_x = np.full((n_save, n, nx), np.nan)
    out_mode = np.full((n_save, n), -1, dtype=np.int64)
    status = np.zeros(n, dtype=np.int64)
    n_events = np.zeros(n, dtype=np.int64)
    run = compiled(system, "fixed_step", reducing.custom_kernel).run_chunk
    keys = member_keys(seed, n if member_index is None else np.asarray(member_index, dtype=np.int64))
    args = (X, Z, M, run_P, keys, t0, dt, n_steps, int(save_every), sample_every, history_span(system, lags),
            float(max_event_rate), int(chunk_size), out_x, out_mode, status, n_events, reducing.table,
            reducing.frequencies, acc, custom)
    run_blocks(ready(run, (0, *args)), -(-n // int(chunk_size)), args, workers)
    summaries, summary_coords = reducing.finish(system, acc, custom)
    return EnsembleResult(
        system=system, t=t0 + dt * save_every * np.arange(n_save), x=out_x, mode=out_mode,
        x_final=X, z_final=Z, mode_final=M, status=status, n_events=n_events, seed=seed,
        t_final=t0 + n_steps * dt, params=P, summaries=summaries, summary_coords=summary_coords,
    )


def status_counts(status: np.ndarray) -> dict[str, int]:
    """How many members ended with each status."""
    return {Status(s).name: int(c) for s, c in zip(*np.unique(status, return_counts=True))}
