"""The damped, harmonically driven pendulum: theta'' + c theta' + (g/l) sin theta = a cos(w t) + u.

A smooth, single-mode system with a known small-amplitude limit (a linear driven oscillator), used
as the reference workload of the engine's tests and benchmarks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba

from rigdyn.core.system import Mode, Params, System, Variable


@dataclass(frozen=True)
class DrivenPendulumParams(Params):
    damping: float = 0.2  # viscous damping per unit inertia c [1/s]
    stiffness: float = 1.0  # g / l [1/s^2]
    drive_amplitude: float = 1.2  # forcing amplitude a [rad/s^2]
    drive_frequency: float = 2.0 / 3.0  # forcing angular frequency w [rad/s]


@numba.njit(inline="always")
def rhs(t, x, u, p, dx):
    dx[0] = x[1]
    dx[1] = -p[0] * x[1] - p[1] * math.sin(x[0]) + p[2] * math.cos(p[3] * t) + u[0]


def driven_pendulum(params: DrivenPendulumParams | None = None) -> System:
    """The driven pendulum as a one-mode System (input u: extra torque per inertia [rad/s^2])."""
    return System(
        name="driven_pendulum",
        states=(Variable("theta", "rad", "pendulum angle"), Variable("omega", "rad/s", "angular velocity")),
        params=params or DrivenPendulumParams(),
        modes=(Mode("swing", rhs),),
        inputs=(Variable("torque", "rad/s^2", "applied torque per unit inertia"),),
    )
