"""Ensemble jobs of the driven pendulum: Monte Carlo, a basin grid and a rotation-probability map.

Each is a :class:`rigdyn.execute.Job` built on :func:`~rigdyn.execute.simulate_members`, so it runs
in-process or on a Dask cluster, chunked and resumable, with the same bits. Every member is labelled
by one final-state feature, the net number of turns over the last ``window_s`` of the run:

* ``0``: oscillating (less than one net turn), ``1``: rotating forwards, ``2``: rotating backwards,
* ``-1``: unclassified (the run did not end with status SUCCESS).

Rig-specific jobs (drill-string stick-slip, rotor contact) follow the same pattern.
"""

from __future__ import annotations

import math

import numpy as np
import pydantic

from rigdyn.config import Config, FieldError
from rigdyn.core.random import member_keys, uniforms
from rigdyn.core.system import Variable
from rigdyn.errors import Status
from rigdyn.examples.driven_pendulum import DrivenPendulumParams, driven_pendulum
from rigdyn.execute.job import Job, simulate_members
from rigdyn.execute.parameter_map import Axis, parameter_map_job
from rigdyn.integrate.reducers import Last

__all__ = ["BasinGridConfig", "PendulumEnsembleConfig", "basin_grid_job", "monte_carlo_job", "rotation_map_job"]

LABELS = "0 oscillating, 1 rotating forwards, 2 rotating backwards, -1 unclassified"


class PendulumEnsembleConfig(Config):
    """Settings of a driven-pendulum ensemble (SI units).

    The run lasts ``duration_s`` rounded up to a whole number of windows of ``window_s``.
    """

    duration_s: pydantic.PositiveFloat = 100.0  # simulated time of each member (rounded up to whole windows)
    step_s: pydantic.PositiveFloat = 0.01  # fixed step of the ensemble engine
    window_s: pydantic.PositiveFloat = 20.0  # last stretch of the run whose net turns label a member
    damping_per_s: float = pydantic.Field(0.2, ge=0.0)  # viscous damping per unit inertia c
    stiffness_per_s2: pydantic.PositiveFloat = 1.0  # g / l [1/s^2]
    drive_amplitude_rad_s2: float = pydantic.Field(1.2, ge=0.0)  # forcing amplitude a
    drive_frequency_rad_s: pydantic.PositiveFloat = 2.0 / 3.0  # forcing angular frequency w
    theta0_rad: tuple[float, float] = (-math.pi, math.pi)  # Monte Carlo: uniform initial angle
    omega0_rad_s: tuple[float, float] = (-1.0, 1.0)  # Monte Carlo: uniform initial angular velocity

    @pydantic.field_validator("theta0_rad", "omega0_rad_s")
    @classmethod
    def _a_range(cls, bounds: tuple[float, float]) -> tuple[float, float]:
        if not bounds[0] <= bounds[1]:
            raise FieldError((), bounds, "a range [low, high] with low <= high")
        return bounds

    @pydantic.model_validator(mode="after")
    def _window_fits(self) -> "PendulumEnsembleConfig":
        self.require_order("step_s", "window_s", unit="s")
        self.require_order("window_s", "duration_s", unit="s")
        return self

    def params(self) -> DrivenPendulumParams:
        return DrivenPendulumParams(self.damping_per_s, self.stiffness_per_s2, self.drive_amplitude_rad_s2,
                                    self.drive_frequency_rad_s)


_FINAL = (
    Variable("theta0", "rad", "initial angle"),
    Variable("omega0", "rad/s", "initial angular velocity"),
    Variable("theta_final", "rad", "final angle (unwrapped)"),
    Variable("omega_final", "rad/s", "final angular velocity"),
    Variable("net_turns", "1", "net turns over the last window"),
    Variable("label", "1", LABELS),
    Variable("status", "1", "status code (0 = SUCCESS)"),
)


def _simulate(config: PendulumEnsembleConfig, x0: np.ndarray, params: np.ndarray | None,
              members: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """Run the members and label them by the net turns of their last window."""
    window = max(1, round(config.window_s / config.step_s))
    steps = window * math.ceil(round(config.duration_s / config.step_s) / window)
    ens = simulate_members(driven_pendulum(config.params()), x0, (0.0, steps * config.step_s), config.step_s,
                           members=members, seed=seed, params=params, reducers=[Last("theta", 2, every=window)])
    ends = ens.summaries["theta_last"].values  # the angle at the start and the end of the last window
    turns = (ends[:, 1] - ends[:, 0]) / (2 * np.pi)
    label = np.where(turns >= 1.0, 1, np.where(turns <= -1.0, 2, 0)).astype(np.int8)
    label[ens.status != Status.SUCCESS] = -1
    return {"theta0": x0[:, 0], "omega0": x0[:, 1], "theta_final": ens.x_final[:, 0],
            "omega_final": ens.x_final[:, 1], "net_turns": turns, "label": label, "status": ens.status}


def _random_initial_states(config: PendulumEnsembleConfig, members: np.ndarray, seed: int) -> np.ndarray:
    keys = member_keys(seed, members)  # by global index: the same draws whatever the chunk
    return np.column_stack([uniforms(keys, 0, 0, *config.theta0_rad), uniforms(keys, 1, 0, *config.omega0_rad_s)])


def monte_carlo_chunk(config: PendulumEnsembleConfig, members: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """Members from uniform random initial states (streams 0 and 1 of each member's key)."""
    return _simulate(config, _random_initial_states(config, members, seed), None, members, seed)


def monte_carlo_job(config: PendulumEnsembleConfig, members: int, seed: int) -> Job:
    """``members`` pendulums from seeded random initial states."""
    return Job("driven_pendulum.monte_carlo", config, members, seed, monte_carlo_chunk, _FINAL)


class BasinGridConfig(Config):
    """A grid of initial states: cell centres of ``n_theta`` x ``n_omega`` cells (SI units)."""

    ensemble: PendulumEnsembleConfig = PendulumEnsembleConfig()  # the pendulum and the run
    theta_rad: tuple[float, float] = (-math.pi, math.pi)  # range of initial angles of the grid
    omega_rad_s: tuple[float, float] = (-2.0, 2.0)  # range of initial angular velocities of the grid
    n_theta: int = pydantic.Field(100, ge=1)  # grid cells in theta
    n_omega: int = pydantic.Field(100, ge=1)  # grid cells in omega

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres: theta [rad] and omega [rad/s]."""
        def centres(lo_hi: tuple[float, float], n: int) -> np.ndarray:
            return lo_hi[0] + (np.arange(n) + 0.5) * (lo_hi[1] - lo_hi[0]) / n
        return centres(self.theta_rad, self.n_theta), centres(self.omega_rad_s, self.n_omega)


def basin_grid_chunk(config: BasinGridConfig, members: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """Member ``m`` starts at theta[m % n_theta], omega[m // n_theta]."""
    theta, omega = config.axes()
    x0 = np.column_stack([theta[members % config.n_theta], omega[members // config.n_theta]])
    return _simulate(config.ensemble, x0, None, members, seed)


def basin_grid_job(config: BasinGridConfig, seed: int = 0) -> Job:
    """Label every cell of a (theta, omega) grid of initial states; ``label`` reshapes to (omega, theta)."""
    return Job("driven_pendulum.basins", config, config.n_theta * config.n_omega, seed, basin_grid_chunk, _FINAL)


def rotation_members(point: PendulumEnsembleConfig, values: dict[str, np.ndarray], members: np.ndarray,
                     seed: int) -> dict[str, np.ndarray]:
    """Map members: random initial states, parameters from the map's axes (``DrivenPendulumParams`` names)."""
    params = np.tile(point.params().to_array(), (members.shape[0], 1))
    for name, column in values.items():
        params[:, DrivenPendulumParams.index(name)] = column
    out = _simulate(point, _random_initial_states(point, members, seed), params, members, seed)
    out["rotating"] = (out["label"] >= 1).astype(np.int8)
    return out


def rotation_map_job(point: PendulumEnsembleConfig, x: Axis, y: Axis, *, members_per_point: int,
                     seed: int) -> Job:
    """Rotation over a grid of two pendulum parameters (axis names: fields of DrivenPendulumParams)."""
    for axis in (x, y):
        DrivenPendulumParams.index(axis.name)  # a typo fails here, not on a worker
    rotating = Variable("rotating", "1", "rotating at the end (1) or not (0)")
    return parameter_map_job("driven_pendulum.rotation_map", point, x, y, members_per_point=members_per_point,
                             seed=seed, run_members=rotation_members, variables=_FINAL + (rotating,))
