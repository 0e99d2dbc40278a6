"""Numerical constants and small compiled helpers shared by the integrator templates."""

import numba
import numpy as np

EVENT_WINDOW = 10  # the event-rate cap counts this many consecutive events
MAX_EVENTS_PER_STEP = 64
ROOT_ITERATIONS = 100
ROOT_RTOL = 1e-13  # relative time tolerance of the crossing location, near double precision

# Dormand-Prince 5(4), Hairer, Norsett & Wanner (1993) II.5, with the dense output of scipy's RK45
C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
A = np.array([
    [0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
])
B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
P = np.array([  # dense output: y(t + th h) = y + h sum_k K_k (P[k] . [th, th^2, th^3, th^4])
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])
INTERIOR = np.array([0.25, 0.5, 0.75, 1.0])  # where guards are checked within an accepted step


@numba.njit(cache=True, inline="always")
def hermite(th, dt, y0, f0, y1, f1):
    """Cubic Hermite interpolant at fraction ``th`` of a step of length ``dt`` (scalars or arrays)."""
    th2 = th * th
    th3 = th2 * th
    return ((2 * th3 - 3 * th2 + 1) * y0 + (th3 - 2 * th2 + th) * dt * f0
            + (-2 * th3 + 3 * th2) * y1 + (th3 - th2) * dt * f1)


@numba.njit(cache=True, forceinline=True)
def dense(th, h, y, Q, out):
    for i in range(y.shape[0]):
        out[i] = y[i] + h * th * (Q[i, 0] + th * (Q[i, 1] + th * (Q[i, 2] + th * Q[i, 3])))

# Reducer kinds: column 0 of the engine's reducer table (see rigdyn.integrate.reducers)
REDUCE_WINDOW, REDUCE_LAST, REDUCE_SPECTRUM, REDUCE_EVENTS, REDUCE_MODE_TIME, REDUCE_CUSTOM = range(6)
