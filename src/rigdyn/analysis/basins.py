"""Basins of attraction: a grid of initial states on the ensemble engine, mapped to integer labels.

Featurize-then-group (Attractors.jl's ``AttractorsViaFeaturizing``; Datseris & Parlitz, *Nonlinear
Dynamics*, 2022, ch. 12): every grid point is integrated, the saved tail of its trajectory is turned
into a feature vector (``featurize``), and the features into a label (``group``); -1 is unclassified,
and so is every member whose integration failed. Rig-independent: the caller supplies the system,
which states the grid varies, and the two functions.

Memory: the engine keeps every saved sample, so members run in blocks that fit ``memory_limit``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rigdyn.analysis.statistics import ProportionEstimate, proportion_interval
from rigdyn.core.system import System
from rigdyn.errors import ConfigError, Status
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.reducers import Last

__all__ = ["UNCLASSIFIED", "Basins", "basins_of_attraction", "mirror_agreement", "state_grid"]

UNCLASSIFIED = -1

Featurize = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]
Group = Callable[[NDArray[np.float64]], NDArray[np.int64]]


@dataclass(frozen=True)
class Basins:
    """Labels on a grid of initial states.

    Attributes
    ----------
    labels : ndarray of int, grid shape
        Label of each grid point, -1 unclassified.
    names : tuple of str
        names[k] describes label k.
    axes : tuple of ndarray
        The values along each grid axis (units of the states they vary).
    axis_states : tuple of int
        The state index each axis varies.
    features : ndarray, grid shape + (n_features,)
        What the labels were grouped from.
    status : ndarray of int, grid shape
        Integration status per point (:class:`rigdyn.errors.Status`).
    """

    labels: NDArray[np.int64]
    names: tuple[str, ...]
    axes: tuple[NDArray[np.float64], ...]
    axis_states: tuple[int, ...]
    features: NDArray[np.float64]
    status: NDArray[np.int64]

    def fraction(self, label: int, *, confidence: float = 0.95) -> ProportionEstimate:
        """Share of the grid with ``label``, with a Wilson interval (grid points as samples)."""
        return proportion_interval(int(np.count_nonzero(self.labels == label)), int(self.labels.size),
                                   confidence=confidence)


def state_grid(base_state: ArrayLike, axes: Mapping[int, ArrayLike]) -> tuple[NDArray[np.float64], tuple[int, ...]]:
    """Initial states varying some components of ``base_state`` on a grid ("ij" indexing).

    Parameters
    ----------
    base_state : array_like, shape (n_states,)
        The state every grid point starts from (SI).
    axes : mapping state index -> 1-D array
        The values of each varied state, in grid-axis order.

    Returns
    -------
    states : ndarray, shape (members, n_states)
        Row-major over the grid (the last axis fastest).
    shape : tuple of int
        The grid's shape.
    """
    base = np.asarray(base_state, dtype=float).ravel()
    if not axes:
        raise ConfigError("axes", dict(axes), "at least one state index with its values")
    values = []
    for index, v in axes.items():
        if not (isinstance(index, (int, np.integer)) and 0 <= index < base.size):
            raise ConfigError("axes", index, f"state indices in 0..{base.size - 1}")
        a = np.asarray(v, dtype=float).ravel()
        if a.size == 0 or not np.all(np.isfinite(a)):
            raise ConfigError(f"axes[{index}]", v, "a non-empty array of finite values")
        values.append(a)
    mesh = np.meshgrid(*values, indexing="ij")
    states = np.tile(base, (mesh[0].size, 1))
    for index, m in zip(axes, mesh):
        states[:, index] = m.ravel()
    return states, tuple(a.size for a in values)


def basins_of_attraction(
    system: System,
    base_state: ArrayLike,
    axes: Mapping[int, ArrayLike],
    t_span: tuple[float, float],
    dt: float,
    *,
    featurize: Featurize,
    group: Group,
    names: Sequence[str],
    save_every: int = 1,
    record: int | None = None,
    params: ArrayLike | None = None,
    seed: int = 0,
    workers: int | None = None,
    memory_limit: float = 256e6,
    extend: int = 0,
) -> Basins:
    """Label a grid of initial states by where their trajectories go.

    Parameters
    ----------
    system : System
        The model; every grid point runs with ``params`` (one row) or its own parameters.
    base_state, axes
        The grid (see :func:`state_grid`).
    t_span : (float, float)
        Start and end time [s].
    dt : float
        RK4 step [s].
    featurize : callable
        ``featurize(t, x) -> (members, n_features)`` from the last ``record`` saved times ``t`` [s]
        and states ``x`` of shape (record, members, n_states).
    group : callable
        ``group(features) -> (members,)`` integer labels, -1 unclassified.
    names : sequence of str
        What each label means.
    save_every : int
        Save the state every this many steps (e.g. one forcing period: stroboscopic samples).
    record : int, optional
        Saved samples handed to ``featurize`` (default: all).
    params : array_like, optional
        One parameter row for all points (default ``system.params``).
    seed : int
        Master seed of the members' random streams (noisy systems). The block starting at member m
        runs with seed ``seed + m`` (the engine numbers members from 0 in every call), so the
        streams of a noisy system depend on ``memory_limit``; deterministic systems do not care.
    workers : int, optional
        Threads of the ensemble engine.
    memory_limit : float
        Bytes of recorded samples per block of members.
    extend : int
        Rounds in which the members still unclassified (but integrated successfully) continue from
        where they stopped for another ``t_span`` length and are classified again: long transients
        (light damping) get more time without lengthening every run. A member continues only with
        the discrete state and mode it stopped in; members of one block whose modes differ are
        left as they are (the engine takes one initial mode per call).

    Returns
    -------
    Basins
    """
    states, shape = state_grid(base_state, axes)
    n = states.shape[0]
    t0, t1 = map(float, t_span)
    n_steps = int(round((t1 - t0) / dt))
    if not (isinstance(save_every, (int, np.integer)) and 1 <= save_every <= n_steps):
        raise ConfigError("save_every", save_every, f"an integer in [1, {n_steps}]")
    n_save = n_steps // save_every + 1
    record = n_save if record is None else record
    if not (isinstance(record, (int, np.integer)) and 2 <= record <= n_save):
        raise ConfigError("record", record, f"an integer in [2, {n_save}] (saved samples)")
    block = max(1, int(memory_limit // (record * system.n_states * 8)))
    # the last record samples of every state, kept by the engine (no trajectory stored)
    keep = [Last(name, record, every=save_every) for name in system.state_names]
    saves = dt * save_every * np.arange(n_save)[-record:]  # their times less the run's start [s]
    if not (isinstance(extend, (int, np.integer)) and extend >= 0):
        raise ConfigError("extend", extend, "an integer >= 0")
    labels = np.empty(n, dtype=np.int64)
    status = np.empty(n, dtype=np.int64)
    features = None
    for start in range(0, n, block):
        stop = min(n, start + block)
        members = np.arange(start, stop)
        x, z, mode, span = states[start:stop], None, None, (t0, t1)
        for round_ in range(extend + 1):
            result = simulate_ensemble(system, x, span, dt, params=params, z0=z, mode0=mode,
                                       seed=seed + start + round_ * n, reducers=keep, workers=workers)
            samples = np.stack([result.summaries[f"{name}_last"].values.T for name in system.state_names], axis=-1)
            f = np.asarray(featurize(span[0] + saves, samples), dtype=float)
            if f.ndim != 2 or f.shape[0] != members.size:
                raise ConfigError("featurize", f"output of shape {f.shape}", f"shape ({members.size}, n_features)")
            g = np.asarray(group(f), dtype=np.int64)
            ok = result.status == Status.SUCCESS
            g[~ok] = UNCLASSIFIED
            if features is None:
                features = np.empty((n, f.shape[1]))
            features[members], labels[members], status[members] = f, g, result.status
            again = (g == UNCLASSIFIED) & ok
            modes = np.unique(result.mode_final[again])
            if round_ == extend or not again.any() or modes.size != 1:
                break
            members, x, z = members[again], result.x_final[again], result.z_final[again]
            mode = system.mode_names[int(modes[0])]
            span = (span[1], span[1] + (t1 - t0))
    return Basins(labels=labels.reshape(shape), names=tuple(names),
                  axes=tuple(np.asarray(v, dtype=float).ravel() for v in axes.values()),
                  axis_states=tuple(int(i) for i in axes), features=features.reshape(shape + (-1,)),
                  status=status.reshape(shape))


def mirror_agreement(basins: Basins | ArrayLike, label_map: Mapping[int, int]) -> float:
    """Share of grid points whose label maps onto the label of the mirrored point.

    The mirror of index (i, j, ...) is (n_i - 1 - i, n_j - 1 - j, ...): the point -x on a grid
    symmetric about 0. ``basins`` is a :class:`Basins` or its label array; ``label_map`` gives the
    expected label there (e.g. clockwise <-> anticlockwise; labels not in it map to themselves).
    """
    labels = np.asarray(basins.labels if isinstance(basins, Basins) else basins)
    mirrored = labels[tuple(slice(None, None, -1) for _ in labels.shape)]
    expected = labels.copy()
    for source, target in label_map.items():
        expected[labels == source] = target
    return float(np.mean(expected == mirrored))
