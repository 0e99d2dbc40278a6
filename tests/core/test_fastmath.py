"""The vectorisable sin and cos against libm."""

import numba
import numpy as np

from rigdyn.core.fastmath import vcos, vsin


@numba.njit
def _evaluate(x, s, c):
    for i in range(x.shape[0]):
        s[i] = vsin(x[i])
        c[i] = vcos(x[i])


def test_within_a_few_ulp_of_libm():
    rng = np.random.default_rng(0)
    x = np.concatenate([np.linspace(-10, 10, 100_001), rng.uniform(-1e6, 1e6, 100_000),
                        np.pi * np.arange(-1000, 1001)])
    s, c = np.empty_like(x), np.empty_like(x)
    _evaluate(x, s, c)
    assert np.max(np.abs(s - np.sin(x))) <= 4e-16
    assert np.max(np.abs(c - np.cos(x))) <= 4e-16
    moderate = (np.abs(x) < 10) & (np.abs(np.sin(x)) > 1e-3)
    assert np.max(np.abs(s - np.sin(x))[moderate] / np.spacing(np.abs(np.sin(x))[moderate])) <= 4
