"""Nonlinear least squares with parameter covariance: the fitting engine of every identification.

``fit_least_squares`` minimises sum(((y - f(x, p)) / sigma)^2) with scipy's trust-region reflective
solver and estimates the covariance from the Jacobian at the optimum, cov = s^2 (J^T J)^-1, where
s^2 = RSS / (n - p) unless the weights are absolute (Press et al., *Numerical Recipes*, 3rd ed.,
sec. 15.5). The inverse is taken by SVD of the Jacobian with its columns scaled to unit length (so
that parameters of very different sizes, a torque law's lambda_str ~ 1e-5 m s/rad beside its
lambda_d ~ 0.3 s/rad, do not pass for a rank deficiency). A singular value below
:data:`RANK_TOLERANCE` of the largest marks directions the data do not determine: their covariance is
infinite and the parameters taking part are named in :attr:`FitResult.undetermined`.

A fit can fail in two ways a user must hear about, each a :class:`FitError` from :func:`check_fit`:
the solver stopped before it converged, or the Jacobian is rank-deficient. A fit that converged with
an estimate on a bound or with a standard error above 100 % is not an error but is not a plain result
either: :func:`rigdyn.identify.result.estimate_warnings` says so.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rigdyn.errors import ConfigError, RigdynError

__all__ = ["FitError", "FitResult", "check_fit", "fit_least_squares"]

RANK_TOLERANCE = 1e-7  # relative singular value of the column-scaled Jacobian below which a direction is
# undetermined: a 2-point finite-difference Jacobian is accurate to ~1e-8, and a direction this flat would
# carry a standard error 1e7 times that of the best-determined one


class FitError(RigdynError, ValueError):
    """A fit that gives no estimate: the solver did not converge, or the data do not determine some
    parameters. The message is one line that says what to try."""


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
    undetermined : tuple of str
        Parameters in a direction the data do not determine (rank-deficient Jacobian); empty if none.
    nfev : int
        Model evaluations the solver used.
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
    undetermined: tuple[str, ...] = ()
    nfev: int = 0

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
        True: ``sigma`` is the true noise level and the covariance is not rescaled by the residuals
        (then as many data as parameters suffice; otherwise the residual scatter needs one more).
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
    if y.size < p0.size or (y.size == p0.size and not absolute_sigma):
        need = f"at least {p0.size}" if absolute_sigma else f"more than the {p0.size} parameters"
        raise ConfigError("y", f"{y.size} values", f"{need} (one per parameter, and one more for the scatter)")
    s = np.ones_like(y) if sigma is None else np.broadcast_to(np.asarray(sigma, dtype=float), y.shape)
    if not np.all(np.isfinite(s) & (s > 0)):
        raise ConfigError("sigma", sigma, "standard deviations > 0")

    def weighted(p: np.ndarray) -> np.ndarray:
        return (np.asarray(model(x, *p), dtype=float) - y) / s

    from scipy.optimize import least_squares  # here: a model that is not fitted needs no scipy.optimize

    solution = least_squares(weighted, p0, method="trf", x_scale="jac",
                             bounds=bounds if bounds is not None else (-np.inf, np.inf),
                             xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000 * p0.size)
    jac = np.asarray(solution.jac, dtype=float)
    norms = np.linalg.norm(jac, axis=0)
    scale = np.where(norms > 0, norms, 1.0)
    _, singular, vt = np.linalg.svd(jac / scale, full_matrices=False)
    keep = (singular > RANK_TOLERANCE * singular[0]) if singular[0] > 0 else np.zeros(singular.shape, bool)
    covariance = ((vt[keep].T / singular[keep] ** 2) @ vt[keep]) / np.outer(scale, scale)
    rss = float(np.sum(solution.fun ** 2))
    dof = y.size - p0.size
    if not absolute_sigma:
        covariance = covariance * (rss / dof)
    null = vt[~keep]  # directions in which the residuals do not change
    undetermined = tuple(n for n, column in zip(names, (np.abs(null) > 0.1).any(axis=0)) if column)
    if undetermined:
        covariance = np.full_like(covariance, np.inf)  # a parameter the data do not determine
    return FitResult(names=names, values=solution.x.copy(), stderr=np.sqrt(np.diag(covariance)),
                     covariance=covariance, residuals=-solution.fun * s, units=units, rss=rss, dof=dof,
                     success=bool(solution.success), message=str(solution.message),
                     undetermined=undetermined, nfev=int(solution.nfev))


def check_fit(fit: FitResult, *, what: str, remedy: str = "") -> FitResult:
    """``fit`` if it converged and determines every parameter, else a :class:`FitError`.

    Parameters
    ----------
    fit : FitResult
        The fit to check.
    what : str
        What was fitted, for the message (``"the run-up fit of J_t, c_t"``).
    remedy : str
        What to try if the solver did not converge, as it follows "try" (a window, a longer record).
    """
    if not fit.success:
        raise FitError(f"{what} did not converge ({fit.message.rstrip('.')}, {fit.nfev} evaluations); try "
                       f"{remedy or 'a shorter window or a record with less noise'}")
    if fit.undetermined:
        raise FitError(f"{what}: the data do not determine {', '.join(fit.undetermined)} (the Jacobian is "
                       "rank-deficient at the estimate); record a signal that moves them, or fix them")
    return fit
