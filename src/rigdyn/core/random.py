"""Counter-based random numbers: every draw is a pure function of (key, stream, counter).

Each ensemble member gets its own key, derived from the master seed and the member's index
(:func:`member_keys`), so a member's numbers never depend on the chunking, the number of threads
or the executor. Inside compiled code draw with :func:`uniform` (e.g. noise refreshed at sample
``k`` uses ``counter = k``); from Python use :func:`uniforms`, which runs the same function.
The mixer is splitmix64 (Steele, Lea & Flood 2014), which passes BigCrush as a hash of a counter.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_STREAM = np.uint64(0xD1B54A32D192ED03)


@numba.njit(cache=True)
def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


@numba.njit(cache=True)
def uniform(key, stream, counter):
    """A uniform number in [0, 1) from the member key, a stream number and a counter."""
    h = _mix(key ^ _mix(np.uint64(stream) * _STREAM + np.uint64(counter) * _GOLDEN))
    return (h >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True)
def _uniforms(keys, stream, counter, out):
    for i in range(keys.shape[0]):
        out[i] = uniform(keys[i], stream, counter)


@functools.lru_cache(maxsize=4096)  # a SeedSequence costs tens of microseconds; solve() asks at every call
def seed_key(seed: int) -> np.uint64:
    """The 64-bit key of a master seed (via numpy's SeedSequence, so any int seed works)."""
    return np.random.SeedSequence(seed).generate_state(1, np.uint64)[0]


def member_keys(seed: int, members: np.ndarray | int) -> np.ndarray:
    """Keys of ensemble members, each a function of the master seed and the member index alone."""
    index = np.arange(members) if np.isscalar(members) else np.asarray(members)
    keys = np.empty(index.shape[0], dtype=np.uint64)
    _member_keys(seed_key(seed), index.astype(np.uint64), keys)
    return keys


@numba.njit(cache=True)
def _member_keys(root, index, out):
    for i in range(index.shape[0]):
        out[i] = _mix(root ^ _mix(index[i] + _GOLDEN))


def uniforms(keys: np.ndarray, stream: int, counter: int = 0, low: float = 0.0, high: float = 1.0) -> np.ndarray:
    """One uniform draw in [low, high) per key, from ``stream`` at ``counter``."""
    out = np.empty(keys.shape[0])
    _uniforms(keys, stream, counter, out)
    return low + (high - low) * out
