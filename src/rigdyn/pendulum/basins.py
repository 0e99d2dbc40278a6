"""Basins of attraction of the harmonically excited pendulum on the vector-lane engine.

The same featurize-then-group labelling as :func:`rigdyn.analysis.basins.basins_of_attraction` (the
stroboscopic tail of each trajectory -> :func:`rigdyn.analysis.rotation.motion_features` ->
:func:`rigdyn.analysis.rotation.classify_motion`), but the trajectories run on
:func:`rigdyn.pendulum.lanes.strobe_lanes`: Eq. 6.3 in tau = w_n t, members in vector lanes, only the
last stroboscopic states kept. RK4 is invariant under the change of time scale, so the iterates are
those of the generic engine on the SI model at dt = h / w_n, up to rounding (which decides only points
on basin boundaries and in chaotic sets).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from rigdyn.analysis.basins import UNCLASSIFIED, Basins
from rigdyn.analysis.rotation import MOTION_NAMES, classify_motion, motion_features
from rigdyn.errors import ConfigError, Status
from rigdyn.pendulum.lanes import strobe_lanes
from rigdyn.pendulum.model import OMEGA, THETA, HarmonicForcing, PendulumParams, to_nondimensional

__all__ = ["cell_centres", "pendulum_basins"]


def cell_centres(n_theta: int, n_velocity: int, velocity_max: float) -> tuple[np.ndarray, np.ndarray]:
    """The Fig. 6.3 grid: theta [rad] at the centres of n_theta cells of [-pi, pi), and theta' [1]
    (= omega / w_n) at the centres of n_velocity cells of [-velocity_max, velocity_max]."""
    theta = -math.pi + (np.arange(n_theta) + 0.5) * 2 * math.pi / n_theta
    return theta, velocity_max * (-1 + (2 * np.arange(n_velocity) + 1) / n_velocity)


def pendulum_basins(
    pendulum: PendulumParams,
    forcing: HarmonicForcing,
    theta: ArrayLike,
    velocity: ArrayLike,
    *,
    periods: int,
    steps_per_period: int,
    record: int,
    rest_amplitude: float = 0.1,
    extend: int = 0,
    workers: int | None = None,
) -> Basins:
    """Label a (velocity, theta) grid of initial states at forcing phase ``forcing.phase``.

    Parameters
    ----------
    pendulum, forcing
        The rig and a constant-frequency shaker motion (no ramp).
    theta : array_like
        Initial angles [rad] (the grid's second axis).
    velocity : array_like
        Initial angular velocities [rad/s] (the grid's first axis).
    periods, steps_per_period : int
        Forcing periods per run and RK4 steps per period.
    record : int
        Stroboscopic samples handed to the classifier (the last ``record`` periods, >= 4).
    rest_amplitude : float
        Amplitude [rad] below which bounded motion counts as rest.
    extend : int
        Rounds in which unclassified members continue from where they stopped for another
        ``periods`` periods and are classified again.
    workers : int, optional
        Threads; the labels do not depend on it.

    Returns
    -------
    Basins
        Labels of shape (velocity, theta); features; status SUCCESS or NON_FINITE per point.
    """
    if forcing.ramp_down or forcing.ramp_up:
        raise ConfigError("forcing", "a frequency ramp", "constant-frequency forcing (ramp_down = ramp_up = 0)")
    for name, value in (("periods", periods), ("steps_per_period", steps_per_period), ("extend", extend)):
        if isinstance(value, bool) or int(value) != value or value < (0 if name == "extend" else 1):
            raise ConfigError(name, value, "an integer >= 0" if name == "extend" else "an integer >= 1")
    if isinstance(record, bool) or int(record) != record or not 4 <= record <= periods + 1:
        raise ConfigError("record", record, f"an integer in [4, {periods + 1}] (stroboscopic samples)")
    nd = to_nondimensional(pendulum, forcing)
    w_n = pendulum.natural_frequency
    axis_theta = np.asarray(theta, dtype=float).ravel()
    axis_velocity = np.asarray(velocity, dtype=float).ravel()
    grid_v, grid_t = np.meshgrid(axis_velocity / w_n, axis_theta, indexing="ij")
    x = np.column_stack([grid_t.ravel(), grid_v.ravel()])
    n = x.shape[0]
    h = 2 * math.pi / nd.w / steps_per_period
    labels = np.full(n, UNCLASSIFIED, np.int64)
    status = np.full(n, int(Status.SUCCESS), np.int64)
    features = np.full((n, 6), np.nan)
    members = np.arange(n)
    for round_ in range(int(extend) + 1):
        # every run is a whole number of periods, so each round starts at the same forcing phase
        tail = strobe_lanes(x, [nd.p], [nd.w], np.full((members.size, 1), forcing.phase), gamma=nd.gamma,
                            step=h, n_steps=int(periods) * int(steps_per_period), every=int(steps_per_period),
                            samples=int(record), workers=workers)
        f = motion_features(tail[:, :, 0].T, tail[:, :, 1].T, 1.0)
        g = classify_motion(f, rest_amplitude=rest_amplitude)
        finite = np.isfinite(tail[:, -1]).all(axis=1)
        g[~finite] = UNCLASSIFIED
        features[members], labels[members] = f, g
        status[members[~finite]] = int(Status.NON_FINITE)
        again = (g == UNCLASSIFIED) & finite
        if round_ == extend or not again.any():
            break
        members, x = members[again], tail[again, -1]
    shape = (axis_velocity.size, axis_theta.size)
    return Basins(labels=labels.reshape(shape), names=MOTION_NAMES, axes=(axis_velocity, axis_theta),
                  axis_states=(OMEGA, THETA), features=features.reshape(shape + (6,)), status=status.reshape(shape))
