"""Pendulum members in vector lanes: the structure-of-arrays RK4 step shared by the fast ensembles.

The non-dimensional pendulum under multi-sine base excitation (Eqs 6.3 and 6.15, tau = w_n t)

    theta'' = u - gamma theta' - (1 + y''(tau)) sin theta,   y''(tau) = -sum_k A_k cos(nu_k tau + phi_k)

with A_k = b_k nu_k^2. Harmonic forcing y'' = -p cos(w tau) is the case r = 1, A_1 = p, nu_1 = w, phi_1 = 0.

Members run in blocks of :data:`LANES`, members innermost, so the compiler vectorises the RK4 step
across lanes: a branch-free polynomial sine (:func:`rigdyn.core.fastmath.vsin`) and phasor forcing
(z_k = exp(i (nu_k tau + phi_k)) rotated by exp(i nu_k h / 2) twice per step, so no cos is evaluated in
the loop; :mod:`rigdyn.waves.phasor`). The phasors are renormalised every :data:`RENORMALISE_EVERY`
steps of a member's own step index, so a member's numbers depend on its own inputs alone, whatever
the blocking or the number of threads.

:func:`strobe_lanes` runs every member for the same number of steps and keeps only the states at a
few stroboscopic instants at the end (basins, rotation numbers): memory is O(members), never a time
series. The wait-and-act controller (:mod:`rigdyn.pendulum.predictive`) drives the same step with its
own lane state machine.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from rigdyn.core.fastmath import vsin
from rigdyn.core.threads import run_blocks
from rigdyn.errors import ConfigError

__all__ = ["LANES", "RENORMALISE_EVERY", "strobe_lanes"]

LANES = 16  # members per vector block: two AVX-512 or four AVX2 registers of doubles
# The lane loops read their trip count from an argument (``lanes``, always LANES) or from an array
# allocated with it: with a constant trip count LLVM unrolls a 16-lane loop into scalar code before its
# loop vectoriser runs, and numba runs no SLP vectoriser that would pack it again. The schedule's phasor
# loop ran 2.8 times slower that way, with the same numbers.
RENORMALISE_EVERY = 512  # steps between phasor renormalisations (|z| drifts ~1 ulp per step)
FAST = {"contract"}  # FMA contraction only, as in rigdyn.waves.phasor: no reassociation
# The step helpers below are inlined by LLVM (forceinline): numba's inline="always" gave the same code
# but typed each body again at every call site (_strobe_block compiled in 3.0 s instead of 1.1 s).


@numba.njit(cache=True, fastmath=FAST, forceinline=True)
def advance_forcing(c, s, amp2, rc, rs, f0, fh, f1):
    """1 + y'' at tau, tau + h/2, tau + h into f0, fh, f1 for the c.shape[1] phasor columns, and the
    phasors rotated twice (to tau + h)."""
    r, width = c.shape
    for j in range(width):
        f0[j] = 1.0
        fh[j] = 1.0
        f1[j] = 1.0
    for k in range(r):
        a, cr, sr = amp2[k], rc[k], rs[k]
        for j in range(width):
            cc, ss = c[k, j], s[k, j]
            f0[j] -= a * cc
            c1 = cc * cr - ss * sr
            s1 = ss * cr + cc * sr
            fh[j] -= a * c1
            cn = c1 * cr - s1 * sr
            sn = s1 * cr + c1 * sr
            f1[j] -= a * cn
            c[k, j] = cn
            s[k, j] = sn


@numba.njit(cache=True, fastmath=FAST, forceinline=True)
def rk4_lane(x, v, u, gamma, h, f0, fh, f1):
    """One RK4 step of theta'' = u - gamma theta' - f sin theta from (x, v), with f = 1 + y'' = f0, fh,
    f1 at the step's start, middle and end; returns the new (theta, theta')."""
    half = 0.5 * h
    k1v = u - gamma * v - f0 * vsin(x)
    x2 = x + half * v
    v2 = v + half * k1v
    k2v = u - gamma * v2 - fh * vsin(x2)
    x3 = x + half * v2
    v3 = v + half * k2v
    k3v = u - gamma * v3 - fh * vsin(x3)
    x4 = x + h * v3
    v4 = v + h * k3v
    k4v = u - gamma * v4 - f1 * vsin(x4)
    sixth = h / 6.0
    return x + sixth * (v + 2.0 * v2 + 2.0 * v3 + v4), v + sixth * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)


@numba.njit(cache=True, fastmath=FAST, forceinline=True)
def step_lanes(th, om, u, c, s, amp2, rc, rs, gamma, h, f0, fh, f1):
    """One RK4 step of every lane, each lane with its own phasors (c, s of shape (r, LANES))."""
    advance_forcing(c, s, amp2, rc, rs, f0, fh, f1)
    for j in range(th.shape[0]):
        th[j], om[j] = rk4_lane(th[j], om[j], u[j], gamma, h, f0[j], fh[j], f1[j])


@numba.njit(cache=True, fastmath=FAST, forceinline=True)
def step_lanes_shared(th, om, u, c, s, amp2, rc, rs, gamma, h, f0, fh, f1):
    """One RK4 step of every lane under one forcing (c, s of shape (r, 1)): the phasors are rotated
    once for the block, with the same arithmetic as per lane, so the numbers are the same."""
    advance_forcing(c, s, amp2, rc, rs, f0, fh, f1)
    a, b, e = f0[0], fh[0], f1[0]  # scalars, so the lane loop reads no array the forcing wrote
    for j in range(th.shape[0]):
        th[j], om[j] = rk4_lane(th[j], om[j], u[j], gamma, h, a, b, e)


@numba.njit(cache=True)  # no contraction: the same rounding as the predictive loop had inline
def renormalise_lane(c, s, j):
    """Pull lane j's phasors back to |z| = 1 (one Newton step for 1 / sqrt, no libm call)."""
    for k in range(c.shape[0]):
        g = 1.5 - 0.5 * (c[k, j] * c[k, j] + s[k, j] * s[k, j])
        c[k, j] *= g
        s[k, j] *= g


@numba.njit(cache=True, nogil=True, fastmath=FAST)
def _strobe_block(b, x0, phases, shared, amp2, rc, rs, gamma, h, n_steps, every, first, out, lanes):
    """Block b, the members lo = b lanes .. hi - 1 = (b + 1) lanes - 1 (lanes = LANES; the last member
    repeated to fill the block), for n_steps steps, writing the state at steps first, first + every, ...
    into out[member, slot]. ``shared``: every member has the phases of row 0, so one set of phasors
    serves the block."""
    lo = b * lanes
    hi = min(x0.shape[0], lo + lanes)
    r = amp2.shape[0]
    width = 1 if shared else lanes
    th, om, u = np.zeros(lanes), np.zeros(lanes), np.zeros(lanes)
    c, s = np.zeros((r, width)), np.zeros((r, width))
    f0, fh, f1 = np.zeros(lanes), np.zeros(lanes), np.zeros(lanes)
    for j in range(lanes):
        m = min(lo + j, hi - 1)
        th[j], om[j] = x0[m, 0], x0[m, 1]
    for j in range(width):
        m = 0 if shared else min(lo + j, hi - 1)
        for k in range(r):
            c[k, j] = math.cos(phases[m, k])
            s[k, j] = math.sin(phases[m, k])
    slot = 0
    n = 0
    while True:
        if n >= first and (n - first) % every == 0:
            for j in range(hi - lo):
                out[lo + j, slot, 0] = th[j]
                out[lo + j, slot, 1] = om[j]
            slot += 1
        if n == n_steps:
            break
        # run without checks up to the next renormalisation, stroboscopic sample or the end
        stop = min(n_steps, (n // RENORMALISE_EVERY + 1) * RENORMALISE_EVERY)
        if stop > first:
            stop = min(stop, first + ((max(n, first - 1) - first) // every + 1) * every)
        if shared:
            for _ in range(n, stop):
                step_lanes_shared(th, om, u, c, s, amp2, rc, rs, gamma, h, f0, fh, f1)
        else:
            for _ in range(n, stop):
                step_lanes(th, om, u, c, s, amp2, rc, rs, gamma, h, f0, fh, f1)
        n = stop
        if n % RENORMALISE_EVERY == 0:
            for j in range(width):
                renormalise_lane(c, s, j)


def strobe_lanes(
    initial: ArrayLike,
    amplitude: ArrayLike,
    frequency: ArrayLike,
    phases: ArrayLike,
    *,
    gamma: float,
    step: float,
    n_steps: int,
    every: int,
    samples: int,
    workers: int | None = None,
) -> NDArray[np.float64]:
    """The last ``samples`` states, ``every`` steps apart, of an uncontrolled ensemble (u = 0).

    Parameters
    ----------
    initial : array_like, shape (members, 2)
        theta0 [rad], theta'0 [1] (theta' = dtheta / dtau).
    amplitude, frequency : array_like, shape (r,)
        A_k = b_k nu_k^2 [1] of y''(tau) = -sum_k A_k cos(nu_k tau + phi_k), and nu_k [1].
    phases : array_like, shape (members, r)
        phi_k [rad] per member.
    gamma : float
        Non-dimensional damping [1].
    step : float
        RK4 step h [1] in tau.
    n_steps : int
        Steps per member (tau from 0 to n_steps h).
    every, samples : int
        Keep the states at steps n_steps - (samples - 1) every, ..., n_steps.
    workers : int, optional
        Threads (default: numba's thread count for the calling thread); the numbers do not depend on it.

    Returns
    -------
    ndarray, shape (members, samples, 2)
        theta [rad] (unwrapped) and theta' [1] at each kept step.
    """
    x0 = np.ascontiguousarray(np.atleast_2d(np.asarray(initial, dtype=float)))
    amp2 = np.ascontiguousarray(np.asarray(amplitude, dtype=float).ravel())
    nu = np.asarray(frequency, dtype=float).ravel()
    phi = np.ascontiguousarray(np.atleast_2d(np.asarray(phases, dtype=float)))
    members = x0.shape[0]
    if x0.shape != (members, 2):
        raise ConfigError("initial", f"shape {x0.shape}", "(members, 2): theta0 [rad], theta'0 [1]")
    if nu.shape != amp2.shape or amp2.size == 0:
        raise ConfigError("frequency", f"shape {nu.shape}", f"the shape of amplitude, {amp2.shape}, non-empty")
    if phi.shape != (members, amp2.size):
        raise ConfigError("phases", f"shape {phi.shape}", f"({members}, {amp2.size})")
    if not (math.isfinite(step) and step > 0):
        raise ConfigError("step", step, "a finite step > 0 [1]")
    for name, value in (("n_steps", n_steps), ("every", every), ("samples", samples)):
        if isinstance(value, bool) or int(value) != value or value < 1:
            raise ConfigError(name, value, "an integer >= 1")
    first = int(n_steps) - (int(samples) - 1) * int(every)
    if first < 0:
        raise ConfigError("samples", samples, f"at most {int(n_steps) // int(every) + 1} with every = {every}")
    rc, rs = np.cos(0.5 * step * nu), np.sin(0.5 * step * nu)
    out = np.full((members, int(samples), 2), np.nan)
    shared = bool(np.all(phi == phi[:1]))  # e.g. basins: one forcing for all members
    run_blocks(_strobe_block, -(-members // LANES), (x0, phi, shared, amp2, rc, rs, float(gamma), float(step),
                                                     int(n_steps), int(every), first, out, LANES), workers)
    return out
