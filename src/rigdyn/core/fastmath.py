"""sin and cos that numba can vectorise across ensemble members.

numba's ``math.sin`` is a call into libm, which stops LLVM from vectorising the loop around it. These
are branch-free polynomials: Cody-Waite reduction by pi with a three-part constant (the first two
parts have trailing zero bits, so k * part is exact for |k| < 2^20), then the odd (even)
Taylor polynomial to degree 21 (20) on [-pi/2, pi/2], whose truncation error is below 3e-16; the
results stay within a few ulp of libm for |x| < 1e6 (tested), which covers a pendulum that rotates
for 1e5 revolutions. Use them in SoA inner loops; elsewhere ``math.sin`` is as good.
"""

import numba
import numpy as np

def _split(value: float, keep_bits: int) -> float:
    """``value`` with all but its leading ``keep_bits`` significant bits cleared."""
    mantissa, exponent = np.frexp(value)
    return float(np.ldexp(np.floor(np.ldexp(mantissa, keep_bits)), exponent - keep_bits))


_PI_1 = _split(np.pi, 32)
_PI_2 = _split(np.pi - _PI_1, 32)
_PI_3 = float(np.float64(np.pi) - _PI_1 - _PI_2) + 1.2246467991473532e-16  # np.pi's own rounding error
_INV_PI = 1.0 / np.pi
_S = (-1.0 / 51090942171709440000.0, 1.0 / 121645100408832000.0, -1.0 / 355687428096000.0,
      1.0 / 1307674368000.0, -1.0 / 6227020800.0, 1.0 / 39916800.0, -1.0 / 362880.0, 1.0 / 5040.0,
      -1.0 / 120.0, 1.0 / 6.0)
_C = (1.0 / 2432902008176640000.0, -1.0 / 6402373705728000.0, 1.0 / 20922789888000.0,
      -1.0 / 87178291200.0, 1.0 / 479001600.0, -1.0 / 3628800.0, 1.0 / 40320.0, -1.0 / 720.0,
      1.0 / 24.0, -1.0 / 2.0)


@numba.njit(cache=True, forceinline=True, fastmath={"contract"})
def _reduce(x):
    k = np.floor(x * _INV_PI + 0.5)
    r = ((x - k * _PI_1) - k * _PI_2) - k * _PI_3
    # (-1)^k without a branch: k is an integer-valued float
    sign = 1.0 - 2.0 * (k - 2.0 * np.floor(0.5 * k))
    return r, sign


@numba.njit(cache=True, forceinline=True, fastmath={"contract"})
def vsin(x):
    """sin(x) [x in rad], vectorisable."""
    r, sign = _reduce(x)
    r2 = r * r
    p = _S[0]
    for c in _S[1:]:
        p = p * r2 + c
    return sign * (r - r * r2 * p)


@numba.njit(cache=True, forceinline=True, fastmath={"contract"})
def vcos(x):
    """cos(x) [x in rad], vectorisable."""
    r, sign = _reduce(x)
    r2 = r * r
    p = _C[0]
    for c in _C[1:]:
        p = p * r2 + c
    return sign * (1.0 + r2 * p)
