"""Characteristic roots of linear delay equations, and where they cross into the right half-plane.

A linear(ised) delay equation with discrete lags

    x'(t) = A_0 x(t) + sum_k A_k x(t - tau_k),        x in R^d, tau_k >= 0 [s],

is stable when every root of its characteristic equation

    det(lambda I - A_0 - sum_k A_k exp(-lambda tau_k)) = 0

has a negative real part. There are infinitely many roots; the rightmost ones decide. They are found
as DDE-BIFTOOL does, by a spectral discretisation of the equation's solution semigroup: its
infinitesimal generator (d/dtheta on the history segment theta in [-tau_max, 0], with the equation as
the boundary condition at theta = 0) is collocated on N + 1 Chebyshev points, and the eigenvalues of
the d (N + 1) square matrix approximate the roots with an error that falls geometrically in N
(Breda, Maset and Vermiglio, SIAM J. Sci. Comput. 27, 2005, 482-495). Each approximate root is then
refined by Newton's method on the characteristic equation itself, so the roots returned are exact
to rounding; a root that Newton cannot confirm is dropped rather than reported.

:func:`stability_crossing` locates, along a one-parameter family of equations, where the rightmost
root's real part changes sign (a fold, lambda = 0, or a Hopf point, lambda = +- i omega): the
stability boundary of a stability chart.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from rigdyn.errors import ConfigError

__all__ = ["LinearDelayEquation", "characteristic_roots", "rightmost_root", "stability_crossing"]

DEFAULT_NODES = 40  # Chebyshev intervals: 1e-12 on the rightmost roots of the test equations at tau ~ 1


@dataclass(frozen=True)
class LinearDelayEquation:
    """x'(t) = A_0 x(t) + sum_k A_k x(t - tau_k).

    Parameters
    ----------
    a0 : array (d, d)
        The matrix of the present state [1/s].
    delayed : sequence of (tau_k [s], A_k (d, d) [1/s])
        Each lag with its matrix. Scalars are taken as 1 x 1 matrices.
    """

    a0: np.ndarray
    delayed: tuple[tuple[float, np.ndarray], ...]

    def __init__(self, a0: ArrayLike, delayed: Sequence[tuple[float, ArrayLike]]):
        a = np.atleast_2d(np.asarray(a0, dtype=float))
        if a.ndim != 2 or a.shape[0] != a.shape[1] or not np.all(np.isfinite(a)):
            raise ConfigError("a0", a.shape, "a finite square matrix")
        terms = []
        for k, (tau, matrix) in enumerate(delayed):
            m = np.atleast_2d(np.asarray(matrix, dtype=float))
            if m.shape != a.shape or not np.all(np.isfinite(m)):
                raise ConfigError(f"delayed[{k}].matrix", m.shape, f"a finite matrix of shape {a.shape}")
            if not (math.isfinite(tau) and tau >= 0):
                raise ConfigError(f"delayed[{k}].tau", tau, "a lag >= 0 [s]")
            terms.append((float(tau), m))
        object.__setattr__(self, "a0", a)
        object.__setattr__(self, "delayed", tuple(terms))

    @property
    def dimension(self) -> int:
        return self.a0.shape[0]

    @property
    def max_lag(self) -> float:
        """tau_max [s] (0 for an ordinary differential equation)."""
        return max((tau for tau, _ in self.delayed), default=0.0)

    def characteristic_matrix(self, lam: complex) -> np.ndarray:
        """Delta(lambda) = lambda I - A_0 - sum_k A_k exp(-lambda tau_k)."""
        delta = lam * np.eye(self.dimension) - self.a0
        for tau, m in self.delayed:
            delta = delta - m * np.exp(-lam * tau)
        return delta

    def _derivative(self, lam: complex) -> np.ndarray:
        d = np.eye(self.dimension, dtype=complex)
        for tau, m in self.delayed:
            d = d + tau * m * np.exp(-lam * tau)
        return d


def characteristic_roots(equation: LinearDelayEquation, *, nodes: int = DEFAULT_NODES, count: int | None = None,
                         min_real: float | None = None) -> np.ndarray:
    """The rightmost characteristic roots [1/s], sorted by decreasing real part.

    Parameters
    ----------
    equation : LinearDelayEquation
    nodes : int
        Chebyshev intervals N of the discretisation (more: more roots resolved further left).
    count : int, optional
        Return at most this many roots.
    min_real : float, optional
        Return only roots with a real part above this [1/s].

    Returns
    -------
    array of complex
        Roots confirmed by Newton's method on the characteristic equation (relative residual of
        det Delta below 1e-10 after refinement), each once; complex roots appear with their conjugates.
    """
    if not (isinstance(nodes, int) and nodes >= 2):
        raise ConfigError("nodes", nodes, "an integer >= 2")
    guesses = np.linalg.eigvals(_generator(equation, nodes))
    guesses = guesses[np.isfinite(guesses)]
    if min_real is not None:
        guesses = guesses[guesses.real > min_real - 1.0]
    # rightmost first, so that with ``count`` the refinement stops as soon as it has them
    guesses = guesses[np.lexsort((-guesses.imag, -guesses.real))]
    roots: list[complex] = []
    scale = 1.0 + float(np.max(np.abs(equation.a0))) + sum(float(np.max(np.abs(m))) for _, m in equation.delayed)
    for guess in guesses:
        root = _newton(equation, complex(guess))
        if root is None:
            continue
        if any(abs(root - r) <= 1e-8 * (1.0 + abs(r)) for r in roots):
            continue
        if abs(root - guess) > 1e-3 * (scale + abs(guess)):
            continue  # Newton walked to another root: that one comes from its own guess
        roots.append(root)
        if count is not None and len(roots) >= count:
            break
    out = np.array(sorted(roots, key=lambda r: (-r.real, -r.imag)), dtype=complex)
    if min_real is not None:
        out = out[out.real > min_real]
    return out[:count] if count is not None else out


def rightmost_root(equation: LinearDelayEquation, *, nodes: int = DEFAULT_NODES) -> complex:
    """The characteristic root with the largest real part [1/s] (of a conjugate pair, the one with
    positive imaginary part)."""
    roots = characteristic_roots(equation, nodes=nodes, count=1)
    if roots.size == 0:
        raise ConfigError("nodes", nodes, "more Chebyshev intervals: no root was confirmed")
    top = roots[0]
    return complex(top.real, abs(top.imag))


def stability_crossing(family: Callable[[float], LinearDelayEquation], low: float, high: float, *,
                       nodes: int = DEFAULT_NODES, xtol: float = 1e-12) -> float:
    """The parameter in [low, high] at which the rightmost root's real part is zero.

    Parameters
    ----------
    family : callable
        ``family(value) -> LinearDelayEquation``.
    low, high : float
        A bracket: the rightmost root's real part has opposite signs at its ends.
    nodes : int
        Chebyshev intervals of each root computation.
    xtol : float
        Absolute tolerance on the parameter.

    Returns
    -------
    float
        The crossing value (a point of the stability boundary).
    """
    def growth(value: float) -> float:
        return rightmost_root(family(value), nodes=nodes).real

    g_low, g_high = growth(low), growth(high)
    if not (g_low * g_high < 0):
        raise ConfigError("low, high", (low, high), "a bracket over which the rightmost root's real part changes "
                          f"sign (it is {g_low:.3g} and {g_high:.3g} 1/s at the ends)")
    return float(brentq(growth, low, high, xtol=xtol, rtol=4 * np.finfo(float).eps))


def _chebyshev(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev points t_j = cos(j pi / n) on [-1, 1] (t_0 = 1) and their differentiation matrix
    (Trefethen, *Spectral Methods in MATLAB*, 2000, program cheb)."""
    t = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    dt = t[:, None] - t[None, :]
    d = np.outer(c, 1.0 / c) / (dt + np.eye(n + 1))
    d -= np.diag(d.sum(axis=1))
    return t, d


def _lagrange_row(nodes: np.ndarray, x: float) -> np.ndarray:
    """Weights w with sum_j w_j f(nodes_j) = p(x), p the polynomial interpolating f on the nodes
    (barycentric form, Berrut and Trefethen, SIAM Review 46, 2004)."""
    hit = np.isclose(nodes, x, rtol=0.0, atol=1e-14)
    if hit.any():
        return hit.astype(float)
    n = nodes.size - 1
    w = np.ones(n + 1)
    w[0] = w[-1] = 0.5
    w *= (-1.0) ** np.arange(n + 1)  # barycentric weights of Chebyshev points of the second kind
    terms = w / (x - nodes)
    return terms / terms.sum()


def _generator(equation: LinearDelayEquation, n: int) -> np.ndarray:
    """The collocated infinitesimal generator, d (n + 1) square."""
    d = equation.dimension
    tau = equation.max_lag
    if tau == 0.0:
        return equation.a0 + sum((m for _, m in equation.delayed), np.zeros((d, d)))
    t, diff = _chebyshev(n)
    theta = tau * (t - 1.0) / 2.0  # theta_0 = 0, theta_n = -tau
    generator = np.kron(diff * (2.0 / tau), np.eye(d))
    top = np.zeros((d, d * (n + 1)))
    top[:, :d] = equation.a0
    for lag, m in equation.delayed:
        top += np.kron(_lagrange_row(theta, -lag)[None, :], m)
    generator[:d, :] = top  # the equation at theta = 0 replaces the derivative there
    return generator


def _newton(equation: LinearDelayEquation, guess: complex, *, steps: int = 30) -> complex | None:
    """A root of det Delta near ``guess``, or None."""
    # far-left eigenvalues of the discretisation overflow exp(-lambda tau): they are no roots to keep
    with np.errstate(over="ignore", invalid="ignore"):
        return _newton_steps(equation, guess, steps)


def _newton_steps(equation: LinearDelayEquation, guess: complex, steps: int) -> complex | None:
    lam = guess
    for _ in range(steps):
        delta = equation.characteristic_matrix(lam)
        # det'/det = trace(Delta^-1 Delta'): Newton's step for det Delta = 0
        if not np.all(np.isfinite(delta)):
            return None
        try:
            ratio = np.trace(np.linalg.solve(delta, equation._derivative(lam)))
        except np.linalg.LinAlgError:
            return lam  # singular: lam is a root
        if ratio == 0 or not np.isfinite(ratio):
            return None
        step = 1.0 / ratio
        lam = lam - step
        if abs(step) <= 1e-14 * (1.0 + abs(lam)):
            break
    delta = equation.characteristic_matrix(lam)
    if not np.all(np.isfinite(delta)):
        return None
    residual = np.linalg.svd(delta, compute_uv=False)
    size = 1.0 + abs(lam) + np.linalg.norm(equation.a0, 2) + sum(np.linalg.norm(m, 2) for _, m in equation.delayed)
    return lam if residual[-1] <= 1e-10 * size else None
