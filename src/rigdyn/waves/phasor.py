"""Compiled phasor recurrences for multi-sine waves: cos/sin of every component by rotation.

In a fixed-step loop the phase of component k advances by w_k h every step, so
z_k = exp(i (w_k t + phi_k)) obeys z_k(t + h) = z_k(t) exp(i w_k h): two multiplications and two
additions per component and step instead of a ``cos`` and a ``sin``. Then, for
Y = sum_k a_k cos(w_k t + phi_k):

    Y = sum a_k Re z_k,   Y' = -sum a_k w_k Im z_k,   Y'' = -sum a_k w_k^2 Re z_k.

Rounding makes ``|z_k|`` drift by about one ulp per step (1e-11 after 1e5 steps), so
:func:`phasor_renormalise` pulls it back to 1 with one Newton step for 1/sqrt (no libm call, so it
vectorises); every ~1000 steps is enough for 1e-13. The phase error grows like (total angle) x eps,
the same as that of evaluating cos(w t + phi) directly in double precision.

Usage in a compiled RK4 loop over one realisation (stages at t, t + h/2, t + h)::

    phasor_start(frequency, phase, t0, c, s)          # once
    phasor_rotation(frequency, h / 2, rc, rs)         # once
    for n in range(steps):
        y0, dy0, d2y0 = wave_at(amplitude, frequency, c, s)    # stage 1
        phasor_advance(c, s, rc, rs)
        y1, dy1, d2y1 = wave_at(amplitude, frequency, c, s)    # stages 2 and 3
        phasor_advance(c, s, rc, rs)                           # stage 4 = next step's stage 1
        if (n + 1) % 512 == 0:
            phasor_renormalise(c, s)

``*_block`` variants take (r, M) arrays with M members innermost (the structure-of-arrays layout of
the ensemble engine), so the compiler vectorises across members. Frequencies and amplitudes are the
same for every member (they share the spectrum); only the phases differ. Units: those of the
WaveComponents (m and s, or 1 and tau).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from rigdyn.errors import ConfigError

__all__ = ["phasor_advance", "phasor_advance_block", "phasor_renormalise", "phasor_renormalise_block",
           "phasor_rotation", "phasor_start", "phasor_start_block", "wave_at", "wave_at_block",
           "wave_by_recurrence"]

_FAST = {"contract"}  # FMA contraction only: no reassociation, results stay reproducible per build


@numba.njit(cache=True)
def phasor_start(frequency, phase, t0, cos_out, sin_out):
    """Set cos_out, sin_out (shape (r,)) to cos/sin(w_k t0 + phi_k)."""
    for k in range(frequency.shape[0]):
        angle = frequency[k] * t0 + phase[k]
        cos_out[k] = math.cos(angle)
        sin_out[k] = math.sin(angle)


@numba.njit(cache=True)
def phasor_start_block(frequency, phase, t0, cos_out, sin_out):
    """Set cos_out, sin_out (shape (r, M)) to cos/sin(w_k t0 + phi_km); phase has shape (r, M)."""
    for k in range(frequency.shape[0]):
        for m in range(phase.shape[1]):
            angle = frequency[k] * t0 + phase[k, m]
            cos_out[k, m] = math.cos(angle)
            sin_out[k, m] = math.sin(angle)


@numba.njit(cache=True)
def phasor_rotation(frequency, step, cos_out, sin_out):
    """Set cos_out, sin_out (shape (r,)) to cos/sin(w_k step), the rotation of one step."""
    for k in range(frequency.shape[0]):
        cos_out[k] = math.cos(frequency[k] * step)
        sin_out[k] = math.sin(frequency[k] * step)


@numba.njit(cache=True, fastmath=_FAST)
def phasor_advance(cos_, sin_, rot_cos, rot_sin):
    """Rotate every phasor (shape (r,)) by one step, in place."""
    for k in range(cos_.shape[0]):
        c = cos_[k]
        cos_[k] = c * rot_cos[k] - sin_[k] * rot_sin[k]
        sin_[k] = sin_[k] * rot_cos[k] + c * rot_sin[k]


@numba.njit(cache=True, fastmath=_FAST)
def phasor_advance_block(cos_, sin_, rot_cos, rot_sin):
    """Rotate phasors of shape (r, M), members innermost, by one step, in place."""
    for k in range(cos_.shape[0]):
        rc, rs = rot_cos[k], rot_sin[k]
        for m in range(cos_.shape[1]):
            c = cos_[k, m]
            cos_[k, m] = c * rc - sin_[k, m] * rs
            sin_[k, m] = sin_[k, m] * rc + c * rs


@numba.njit(cache=True, fastmath=_FAST)
def phasor_renormalise(cos_, sin_):
    """Scale each phasor (shape (r,)) back to modulus 1: ``z *= (3 - |z|^2) / 2`` (error ``O((|z|-1)^2)``)."""
    for k in range(cos_.shape[0]):
        f = 1.5 - 0.5 * (cos_[k] * cos_[k] + sin_[k] * sin_[k])
        cos_[k] *= f
        sin_[k] *= f


@numba.njit(cache=True, fastmath=_FAST)
def phasor_renormalise_block(cos_, sin_):
    """:func:`phasor_renormalise` for shape (r, M)."""
    for k in range(cos_.shape[0]):
        for m in range(cos_.shape[1]):
            f = 1.5 - 0.5 * (cos_[k, m] * cos_[k, m] + sin_[k, m] * sin_[k, m])
            cos_[k, m] *= f
            sin_[k, m] *= f


@numba.njit(cache=True, fastmath=_FAST)
def wave_at(amplitude, frequency, cos_, sin_):
    """Return (Y, Y', Y'') from the current phasors (shape (r,)) [length, length/time, length/time^2]."""
    y = 0.0
    dy = 0.0
    d2y = 0.0
    for k in range(amplitude.shape[0]):
        a, w = amplitude[k], frequency[k]
        y += a * cos_[k]
        dy -= a * w * sin_[k]
        d2y -= a * w * w * cos_[k]
    return y, dy, d2y


@numba.njit(cache=True, fastmath=_FAST)
def wave_at_block(amplitude, frequency, cos_, sin_, y, dy, d2y):
    """Write Y, Y', Y'' of M members (outputs shape (M,)) from phasors of shape (r, M)."""
    y[:] = 0.0
    dy[:] = 0.0
    d2y[:] = 0.0
    for k in range(amplitude.shape[0]):
        a, aw, aww = amplitude[k], amplitude[k] * frequency[k], amplitude[k] * frequency[k] ** 2
        for m in range(cos_.shape[1]):
            y[m] += a * cos_[k, m]
            dy[m] -= aw * sin_[k, m]
            d2y[m] -= aww * cos_[k, m]


@numba.njit(cache=True)
def _series(amplitude, frequency, phase, t0, step, renormalise_every, out):
    r = frequency.shape[0]
    c, s = np.empty(r), np.empty(r)
    rc, rs = np.empty(r), np.empty(r)
    phasor_start(frequency, phase, t0, c, s)
    phasor_rotation(frequency, step, rc, rs)
    for n in range(out.shape[0]):
        out[n, 0], out[n, 1], out[n, 2] = wave_at(amplitude, frequency, c, s)
        phasor_advance(c, s, rc, rs)
        if renormalise_every > 0 and (n + 1) % renormalise_every == 0:
            phasor_renormalise(c, s)


def wave_by_recurrence(
    amplitude: ArrayLike, frequency: ArrayLike, phase: ArrayLike, *, t0: float, step: float,
    steps: int, renormalise_every: int = 512,
) -> NDArray[np.float64]:
    """Y, Y', Y'' at t0 + n step, n = 0..steps, by phasor recurrence (reference loop, one realisation).

    Parameters
    ----------
    amplitude, frequency, phase : array_like, shape (r,)
        a_k [length], w_k [rad/time], phi_k [rad].
    t0, step : float
        Start time and step [time].
    steps : int
        Number of steps (steps + 1 samples).
    renormalise_every : int, optional
        Renormalise the phasors every this many steps; 0 never.

    Returns
    -------
    ndarray, shape (steps + 1, 3)
        Columns Y [length], Y' [length/time], Y'' [length/time^2].
    """
    a, w, p = (np.ascontiguousarray(x, dtype=float) for x in (amplitude, frequency, phase))
    if not (a.ndim == 1 and a.shape == w.shape == p.shape):
        raise ConfigError("phase", f"shapes {a.shape}, {w.shape}, {p.shape}", "three arrays of shape (r,)")
    if not (isinstance(steps, (int, np.integer)) and steps >= 0):
        raise ConfigError("steps", steps, "an integer >= 0")
    if not (isinstance(renormalise_every, (int, np.integer)) and renormalise_every >= 0):
        raise ConfigError("renormalise_every", renormalise_every, "an integer >= 0")
    out = np.empty((int(steps) + 1, 3))
    _series(a, w, p, float(t0), float(step), int(renormalise_every), out)
    return out
