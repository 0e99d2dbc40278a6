"""Nonlinear least squares with parameter covariance: the fitting engine of every identification.

``fit_least_squares`` minimises sum(((y - f(x, p)) / sigma)^2) with scipy's trust-region reflective
solver and estimates the covariance from the Jacobian at the optimum, cov = s^2 (J^T J)^-1, where
s^2 = RSS / (n - p) unless the weights are absolute (Press et al., *Numerical Recipes*, 3rd ed.,
sec. 15.5). The inverse is taken by SVD, dropping singular values below machine precision, as
``scipy.optimize.curve_fit`` does.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

from rigdyn.errors import ConfigError

__all__ = ["FitResult", "fit_least_squares"]


@dataclass(frozen=True)
class FitResult:
    """Outcome of a least-squares fit.

    Attributes
    ----------
    names : tuple of str
        Parameter names, in the order of ``values``.
    values, stderr : arrays (p,)
        Estimates and their standard errors, in ``units``.
    covariance : array (p, p)
        Covariance of the estimates (units of the products of the parameters).
    residuals : array (n,)
        Data minus model at the estimates, in the unit of the data.
    units : tuple of str
        Unit of each parameter.
    rss : float
        Sum of squared (weighted) residuals.
    dof : int
        Degrees of freedom, n - p.
    success : bool
        Whether the solver reports convergence.
    message : str
        The solver's message.
    """

    names: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    covariance: np.ndarray
    residuals: np.ndarray
    units: tuple[str, ...]
    rss: float
    dof: int
    success: bool
    message: str

    def __getitem__(self, name: str) -> float:
        return float(self.values[self._index(name)])

    def error(self, name: str) -> float:
        """Standard error of parameter ``name``."""
        return float(self.stderr[self._index(name)])

    def _index(self, name: str) -> int:
        if name not in self.names:
            raise ConfigError("parameter", name, f"one of {', '.join(self.names)}")
        return self.names.index(name)

    @property
    def params(self) -> dict[str, float]:
        return dict(zip(self.names, map(float, self.values)))

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix of the estimates [1]."""
        d = np.sqrt(np.diag(self.covariance))
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.covariance / np.outer(d, d)


def _finite_1d(name: str, value: ArrayLike) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise ConfigError(name, f"array of shape {a.shape}" if a.ndim != 1 else "non-finite values",
                          "a 1-D array of finite numbers")
    return a


def fit_least_squares(
    model: Callable[..., ArrayLike],
    x: ArrayLike,
    y: ArrayLike,
    p0: Sequence[float],
    *,
    names: Sequence[str],
    units: Sequence[str] | None = None,
    sigma: ArrayLike | float | None = None,
    absolute_sigma: bool = False,
    bounds: tuple[Sequence[float], Sequence[float]] | None = None,
) -> FitResult:
    """Fit ``y ~ model(x, *p)`` by least squares and estimate the covariance of ``p``.

    Parameters
    ----------
    model : callable
        ``model(x, *p) -> array (n,)``, in the unit of ``y``.
    x, y : array_like (n,)
        Independent variable (any unit) and data.
    p0 : sequence of float
        Starting values, one per name.
    names : sequence of str
        Parameter names.
    units : sequence of str, optional
        Unit of each parameter (default ``"1"``).
    sigma : float or array (n,), optional
        Standard deviation of each datum, in the unit of ``y`` (default 1, i.e. unweighted).
    absolute_sigma : bool
        True: ``sigma`` is the true noise level and the covariance is not rescaled by the residuals.
    bounds : (lower, upper), optional
        Bounds on the parameters.

    Returns
    -------
    FitResult
    """
    x = _finite_1d("x", x)
    y = _finite_1d("y", y)
    p0 = _finite_1d("p0", p0)
    names = tuple(names)
    if len(names) != p0.size:
        raise ConfigError("names", names, f"{p0.size} names, one per starting value")
    units = tuple(units) if units is not None else ("1",) * p0.size
    if len(units) != p0.size:
        raise ConfigError("units", units, f"{p0.size} units, one per parameter")
    if x.size != y.size:
        raise ConfigError("y", f"{y.size} values", f"{x.size} values, as many as x")
    if y.size <= p0.size:
        raise ConfigError("y", f"{y.size} values", f"more than the {p0.size} parameters")
    s = np.ones_like(y) if sigma is None else np.broadcast_to(np.asarray(sigma, dtype=float), y.shape)
    if not np.all(np.isfinite(s) & (s > 0)):
        raise ConfigError("sigma", sigma, "standard deviations > 0")

    def weighted(p: np.ndarray) -> np.ndarray:
        return (np.asarray(model(x, *p), dtype=float) - y) / s

    solution = least_squares(weighted, p0, method="trf", x_scale="jac",
                             bounds=bounds if bounds is not None else (-np.inf, np.inf),
                             xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000 * p0.size)
    jac = solution.jac
    _, singular, vt = np.linalg.svd(jac, full_matrices=False)
    keep = singular > np.finfo(float).eps * max(jac.shape) * singular[0]
    covariance = (vt[keep].T / singular[keep] ** 2) @ vt[keep]
    rss = float(np.sum(solution.fun ** 2))
    dof = y.size - p0.size
    if not absolute_sigma:
        covariance = covariance * (rss / dof)
    if not np.all(keep):
        covariance = np.full_like(covariance, np.inf)  # a parameter the data do not determine
    return FitResult(names=names, values=solution.x.copy(), stderr=np.sqrt(np.diag(covariance)),
                     covariance=covariance, residuals=-solution.fun * s, units=units, rss=rss, dof=dof,
                     success=bool(solution.success), message=str(solution.message))
