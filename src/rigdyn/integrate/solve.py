"""``solve``: one trajectory of a system on the compiled event-accurate integrator."""

from __future__ import annotations

import threading

import numpy as np

from rigdyn.core.codegen import ready
from rigdyn.core.random import member_keys
from rigdyn.core.system import System
from rigdyn.errors import ConfigError, Status
from rigdyn.integrate.assemble import compiled, history_span, lag_values
from rigdyn.integrate.solution import Solution

BREAKING_POINT_ORDER = 6  # beyond this many lags a derivative jump is smoothed past the method's order




_scratch = threading.local()


def _event_log(max_events: int, nx: int) -> tuple[np.ndarray, ...]:
    """The event log's buffers (times, guards, modes, states before and after), kept per thread
    between calls: megabytes at the default max_events, allocated and freed at every call otherwise
    (sweeps and continuations call solve thousands of times). The Solution gets copies."""
    kept = getattr(_scratch, "event_log", None)
    if kept is None or kept[0] != (max_events, nx):
        kept = ((max_events, nx), np.empty(max_events), np.empty(max_events, np.int64),
                np.empty(max_events, np.int64), np.empty((max_events, nx)), np.empty((max_events, nx)))
        _scratch.event_log = kept
    return kept[1:]


def _positive(name: str, value: float) -> float:
    if not (np.isfinite(value) and value > 0):
        raise ConfigError(name, value, "a finite number > 0")
    return float(value)


def solve(
    system: System,
    x0,
    t_span: tuple[float, float],
    *,
    save_at=None,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    mode0: str | None = None,
    z0=None,
    seed: int | None = None,
    member: int = 0,
    first_step: float = 0.0,
    max_step: float = np.inf,
    event_tol: float = 1e-12,
    tstops=(),
    max_steps: int = 10_000_000,
    max_events: int = 100_000,
    max_event_rate: float = 1e6,
) -> Solution:
    """Integrate one trajectory with Dormand-Prince 5(4), locating every guard crossing.

    Parameters
    ----------
    system : System
        The model; its parameters are ``system.params``.
    x0 : array (n_states,)
        Initial state (SI units of ``system.states``).
    t_span : (float, float)
        Start and end time [s].
    save_at : array, optional
        Output times [s] inside ``t_span`` (from the dense output); default 1001 even points.
    rtol, atol : float
        Relative and absolute error tolerances of each step.
    mode0 : str, optional
        Initial mode (default: the system's first mode).
    z0 : array (n_discrete,), optional
        Initial discrete states (default zeros).
    seed, member : int, optional
        Random key of this run: the key of ensemble member ``member`` of ``seed`` (so a single
        run reproduces that member of an ensemble).
    first_step, max_step : float
        Initial step (0: estimated) and largest step [s].
    event_tol : float
        Time tolerance [s] of a located crossing.
    tstops : sequence of float
        Times [s] the integrator must step onto exactly (known discontinuities of the inputs).
    max_steps, max_events : int
        Limits on accepted steps and on logged events.
    max_event_rate : float
        Events per second [1/s] above which the run ends with status ``EVENT_CAP``.

    Returns
    -------
    Solution
        States at ``save_at``, the event log (state before and after each reset) and the status.
    """
    x = np.array(x0, dtype=np.float64).ravel()
    if x.shape[0] != system.n_states or not np.all(np.isfinite(x)):
        raise ConfigError("x0", x0, f"{system.n_states} finite numbers ({', '.join(system.state_names)})")
    t0, t1 = map(float, t_span)
    if not t1 > t0:
        raise ConfigError("t_span", t_span, "an increasing pair (t0, t1)")
    rtol, atol, event_tol = (_positive(n, v) for n, v in (("rtol", rtol), ("atol", atol), ("event_tol", event_tol)))
    save = np.linspace(t0, t1, 1001) if save_at is None else np.asarray(save_at, dtype=np.float64).ravel()
    if save.size and (np.any(np.diff(save) < 0) or save[0] < t0 or save[-1] > t1):
        raise ConfigError("save_at", f"times from {save.min()} to {save.max()}", f"increasing times within [{t0}, {t1}]")
    p = system.run_params(system.params.to_array()[None, :])
    lags = lag_values(system, p)
    # the breaking points of this run's constant lags, where the solution's derivatives jump
    unique_lags = np.unique(lags) if lags.size else ()
    breaks = [t0 + k * lag for lag in unique_lags for k in range(1, BREAKING_POINT_ORDER + 1)]
    stops = [s for s in [*breaks, *map(float, tstops)] if t0 < s < t1]
    stops = np.unique(stops) if stops else np.empty(0)
    nz = len(system.discrete)
    z = np.zeros(nz) if z0 is None else np.array(z0, dtype=np.float64).ravel()
    if z.shape[0] != nz:
        raise ConfigError("z0", z0, f"{nz} numbers ({', '.join(v.name for v in system.discrete)})")
    mode = system.mode_index(mode0) if mode0 else 0
    key = member_keys(0 if seed is None else seed, [member])[0]
    nx = system.n_states
    # written up to the last point reached; the Solution keeps those rows only
    out_x = np.empty((save.shape[0], nx))
    out_mode = np.empty(save.shape[0], dtype=np.int64)
    ev_t, ev_k, ev_m, ev_xb, ev_xa = _event_log(int(max_events), nx)
    args = (x, z, mode, p[0], key, t0, t1, rtol, atol, float(first_step), float(max_step), event_tol, save, stops,
            float(system.sample_period), history_span(system, lags), int(max_steps), float(max_event_rate), out_x,
            out_mode, ev_t, ev_k, ev_xb, ev_xa, ev_m)
    status, n_saved, n_ev, n_steps, n_rej, n_rhs, _ = ready(compiled(system, "adaptive").solve, args)(*args)
    n_log = min(n_ev, max_events)
    return Solution(
        system=system, t=save[:n_saved], x=out_x[:n_saved], mode=out_mode[:n_saved],
        event_t=ev_t[:n_log].copy(), event_guard=ev_k[:n_log].copy(), event_x_before=ev_xb[:n_log].copy(),
        event_x_after=ev_xa[:n_log].copy(), event_mode_after=ev_m[:n_log].copy(), z=z,
        status=Status(status), n_steps=int(n_steps), n_rejected=int(n_rej), n_rhs=int(n_rhs), seed=seed,
    )
