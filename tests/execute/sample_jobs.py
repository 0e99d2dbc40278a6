"""Small, fast jobs shared by the executor tests (module-level: the store names them)."""

from __future__ import annotations

import numba
import numpy as np

from rigdyn.config import Config
from rigdyn.core.random import member_keys, uniform, uniforms
from rigdyn.core.system import System, Variable
from rigdyn.examples.driven_pendulum import driven_pendulum
from rigdyn.examples.driven_pendulum_jobs import PendulumEnsembleConfig
from rigdyn.execute import Job, simulate_members


class DrawConfig(Config):
    scale: float = 1.0


def draw_chunk(config: DrawConfig, members: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """Member m: one uniform draw of key (seed, m), scaled, and its index twice (a 2-D array)."""
    keys = member_keys(seed, members)
    return {"u": config.scale * uniforms(keys, 0), "index": np.column_stack([members, members])}


def draw_job(members: int = 1000, seed: int = 1, scale: float = 1.0) -> Job:
    variables = (Variable("u", "1", "scaled uniform draw"), Variable("index", "1", "member index, twice"))
    return Job("test.draws", DrawConfig(scale=scale), members, seed, draw_chunk, variables)


def short_pendulum(duration_s: float = 20.0) -> PendulumEnsembleConfig:
    """A few thousand RK4 steps per member: small in steps, honest in members."""
    return PendulumEnsembleConfig(duration_s=duration_s, window_s=10.0, step_s=0.01)


def same_arrays(a: dict, b: dict) -> bool:
    """Bitwise equality of every array (NaN in the same places counts as equal)."""
    return sorted(a) == sorted(b) and all(
        a[k].dtype == b[k].dtype and a[k].shape == b[k].shape and a[k].tobytes() == b[k].tobytes() for k in a)


@numba.njit
def _noise_input(t, x, xd, z, p, u):
    u[0] = z[0]


@numba.njit
def _noise_sample(k, t, x, xd, z, p, key):
    z[0] = 0.1 * (2.0 * uniform(key, 0, k) - 1.0)  # torque noise from the member's key


def noisy_pendulum() -> System:
    """The driven pendulum with a random torque refreshed every 0.01 s: draws inside the engine."""
    base = driven_pendulum()
    return System(base.name + "_noisy", base.states, base.params, base.modes, inputs=base.inputs,
                  discrete=(Variable("noise", "rad/s^2"),), input_law=_noise_input, sample=_noise_sample,
                  sample_period=0.01)


def noisy_chunk(config: DrawConfig, members: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    x0 = np.column_stack([np.zeros(members.shape[0]), np.zeros(members.shape[0])])
    ens = simulate_members(noisy_pendulum(), x0, (0.0, 2.0), 0.01, members=members, seed=seed, save_every=200)
    return {"theta_final": ens.x_final[:, 0]}


def noisy_job(members: int = 40) -> Job:
    return Job("test.noisy", DrawConfig(), members, 3, noisy_chunk, (Variable("theta_final", "rad", "final angle"),))
