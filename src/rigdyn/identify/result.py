"""What an identification returns: estimates with errors, how they were fitted, and what to run next.

Every procedure of :mod:`rigdyn.identify` that ``rigdyn fit`` offers returns an :class:`Identification`,
whatever it fits (a torque law, a motor, a free decay, a dead time, a model's parameters from a time
series), so one writer turns any of them into result files and one check decides whether an estimate
may be passed on as a plain result.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from rigdyn.identify.fit import FitResult

__all__ = ["Identification", "estimate_warnings"]

RELATIVE_ERROR_LIMIT = 1.0  # a standard error above 100 % of the estimate: the data do not pin it down


@dataclass(frozen=True)
class Identification:
    """One identified set of parameters.

    Attributes
    ----------
    kind : str
        The procedure, as ``rigdyn fit`` names it ("torque-law", "motor", "free-decay", ...).
    names : tuple of str
        The parameters a user reads, in SI, with the unit in the name where the config takes it so
        (``bha_inertia_kgm2``).
    values, stderr : arrays (p,)
        Estimates and their standard errors, in ``units``.
    covariance : array (p, p)
        Covariance of the estimates (a parameter derived from the fitted ones carries the covariance
        propagated to first order).
    units : tuple of str
        Unit of each parameter.
    fit : FitResult
        The least-squares fit behind the estimates (its residuals, degrees of freedom, solver message);
        for a procedure of several fits (one per WOB level), the first, with the others in ``fits``.
    settings : dict
        How it was fitted: window [s], start values, bounds, speed unit, method, input files.
    overlay : xarray.Dataset
        Measured and modelled series on one coordinate, for the residual/overlay figure (units in
        the attributes).
    config : dict
        The TOML snippet ``rigdyn run`` takes: ``{"scenario": id, field: value, ...}`` (nested tables
        as dicts), with the estimates in place.
    warnings : tuple of str
        Why an estimate must not be passed on as a plain result (on a bound, standard error above
        100 %, a parameter the data do not determine); empty when there is none.
    fits : tuple of FitResult
        Every fit of the procedure, ``fit`` first.
    """

    kind: str
    names: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    covariance: np.ndarray
    units: tuple[str, ...]
    fit: FitResult
    settings: Mapping[str, Any]
    overlay: xr.Dataset
    config: Mapping[str, Any]
    warnings: tuple[str, ...] = ()
    fits: tuple[FitResult, ...] = field(default=())

    @property
    def params(self) -> dict[str, float]:
        """Estimates by name [``units``]."""
        return dict(zip(self.names, map(float, self.values)))

    @property
    def ok(self) -> bool:
        """True when no estimate carries a warning."""
        return not self.warnings


def estimate_warnings(
    names: tuple[str, ...], values: np.ndarray, stderr: np.ndarray,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[str, ...]:
    """Why each estimate may not be passed on as a plain result: on a bound, undetermined, or a
    relative standard error above 100 %. One sentence per estimate that has a reason."""
    out = []
    lower, upper = bounds if bounds is not None else (None, None)
    for i, name in enumerate(names):
        value, error = float(values[i]), float(stderr[i])
        if lower is not None and _touches(value, float(lower[i])) or upper is not None and _touches(
                value, float(upper[i])):
            out.append(f"{name} = {value:.6g} sits on a bound of the fit: the data push it out of the "
                       f"allowed range, so it is not an estimate")
        elif not math.isfinite(error):
            out.append(f"{name}: the data do not determine it (the Jacobian is rank-deficient)")
        elif value == 0.0 or error > RELATIVE_ERROR_LIMIT * abs(value):
            out.append(f"{name} = {value:.6g} +- {error:.3g}: standard error above 100 % of the estimate")
    return tuple(out)


def _touches(value: float, bound: float) -> bool:
    return math.isfinite(bound) and abs(value - bound) <= 1e-9 * max(1.0, abs(bound))
