"""The bit-rock torque law (thesis Eq. 3.1 = Eqs 4.5-4.7, derived in Appendix A).

The bit-rock interface is two sliding disks of radius R with the friction coefficient
mu(r, w) = mu_k + (mu_s - mu_k) exp(-d_c r w) + mu_str r w (Eq. A.2). Integrating the friction
over the disk (Eq. A.1, T = (2 W_b / R^2) int_0^R mu(r, w) r^2 dr) gives, with lambda_s = mu_s R,
lambda_k = mu_k R, lambda_d = d_c R and lambda_str = mu_str R^2::

    T_cf    = (2/3) lambda_s W_b                                         break-away torque [N m]
    T_dr(w) = (2/3) lambda_k W_b + 2 W_b (lambda_s - lambda_k) g(lambda_d w) + (1/2) W_b lambda_str w
    g(x)    = (2 - e^{-x} (x^2 + 2x + 2)) / x^3 = sum_n (-x)^n / (n! (n + 3))

The closed form of g cancels catastrophically near x = 0 (it is a difference of numbers close to 2
divided by x^3), so below :data:`SERIES_THRESHOLD` the series is summed instead; g(0+) = 1/3 makes
T_dr(0+) = T_cf.

**Speed unit.** Table 3.3 was fitted with the bit speed in rpm, but chapter 4 evaluates the same
numbers with the speed in rad/s (see ``docs/readings.md``). A :class:`TorqueLaw` therefore
carries the speed unit its lambda_d and lambda_str refer to; every function here takes the speed in
rad/s (SI) and converts it to that unit before applying the law.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import Literal

import numba
import numpy as np

from rigdyn.core.system import stage_kernel
from rigdyn.errors import ConfigError

SpeedUnit = Literal["rad/s", "rpm"]
SPEED_SCALE = {"rad/s": 1.0, "rpm": 30.0 / math.pi}  # parameter speed units per rad/s
SERIES_THRESHOLD = 1.0  # below this x the series of g is summed (closed-form error ~ 6 eps / x^3)
_SERIES_TERMS = 22  # x^n / (n! (n + 3)) < 1e-22 for n = 22, |x| < 1


# the coefficients (-1)^n / (n! (n + 3)) of x^n in the series of g, zero-padded to a multiple of 4
_SERIES = tuple((-1) ** n / (math.factorial(n) * (n + 3)) if n <= _SERIES_TERMS else 0.0 for n in range(24))


@stage_kernel
def _decay_series(x):
    """The series of g(x) by four interleaved Horner chains in x^4.

    The slip torque is evaluated at every integrator stage and sits on the path from one stage to
    the next, so its latency counts: four chains run side by side in a quarter of the time of one
    (the nested form with a division per term took about eight times as long)."""
    c = _SERIES
    x2 = x * x
    x4 = x2 * x2
    a0, a1, a2, a3 = c[20], c[21], c[22], c[23]
    for n in range(16, -1, -4):
        a0 = c[n] + x4 * a0
        a1 = c[n + 1] + x4 * a1
        a2 = c[n + 2] + x4 * a2
        a3 = c[n + 3] + x4 * a3
    return (a0 + x * a1) + x2 * (a2 + x * a3)


@stage_kernel
def decay_shape(x):
    """g(x) = (2 - e^{-x}(x^2 + 2x + 2)) / x^3 [1], with the series below SERIES_THRESHOLD."""
    if abs(x) < SERIES_THRESHOLD:
        return _decay_series(x)
    return (2.0 - math.exp(-x) * (x * x + 2.0 * x + 2.0)) / (x * x * x)


@stage_kernel
def breakaway_kernel(p):
    """T_cf [N m] from a parameter array whose first fields are the law's (see LAW_FIELDS)."""
    return (2.0 / 3.0) * p[1] * p[0]


@stage_kernel
def slip_kernel(w, p):
    """T_dr(w) [N m] for the bit speed w [rad/s]; p as in :func:`breakaway_kernel`."""
    v = w * p[5]  # speed in the unit of the parameters
    wob, ls, lk, ld, lstr = p[0], p[1], p[2], p[3], p[4]
    return (2.0 / 3.0) * lk * wob + 2.0 * wob * (ls - lk) * decay_shape(ld * v) + 0.5 * wob * lstr * v


LAW_FIELDS = ("wob", "lambda_s", "lambda_k", "lambda_d", "lambda_str", "speed_scale")
"""The fields every drill-string parameter set starts with, in this order (read by the kernels)."""


@dataclass(frozen=True)
class TorqueLaw:
    """Parameters of the bit-rock torque law (Eq. 3.1) for one weight on bit.

    Parameters
    ----------
    wob : float
        Weight on bit W_b [N].
    lambda_s : float
        mu_s R, static friction times bit radius [m].
    lambda_k : float
        mu_k R, kinetic friction times bit radius [m].
    lambda_d : float
        d_c R, decay rate times bit radius [1/(speed unit)]: [s/rad] or [1/rpm].
    lambda_str : float
        mu_str R^2, Stribeck coefficient [m/(speed unit)]: [m s/rad] or [m/rpm].
    speed_unit : {'rad/s', 'rpm'}
        The speed unit lambda_d and lambda_str refer to (the thesis fitted Table 3.3 in rpm and used
        it in rad/s in chapter 4).
    """

    wob: float
    lambda_s: float
    lambda_k: float
    lambda_d: float
    lambda_str: float
    speed_unit: SpeedUnit = "rad/s"

    def __post_init__(self) -> None:
        if self.speed_unit not in SPEED_SCALE:
            raise ConfigError("speed_unit", self.speed_unit, "'rad/s' or 'rpm'")
        for name in ("wob", "lambda_s", "lambda_k", "lambda_d", "lambda_str"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(name, value, "a finite number >= 0")

    @property
    def speed_scale(self) -> float:
        """Parameter speed units per rad/s (1 for 'rad/s', 30/pi for 'rpm')."""
        return SPEED_SCALE[self.speed_unit]

    def to_array(self) -> np.ndarray:
        """The law's fields in the order of :data:`LAW_FIELDS` (for the compiled kernels)."""
        return np.array([self.wob, self.lambda_s, self.lambda_k, self.lambda_d, self.lambda_str, self.speed_scale])

    def fields(self) -> dict[str, float]:
        """The law as the leading fields of a model's Params (see :data:`LAW_FIELDS`)."""
        return dict(zip(LAW_FIELDS, map(float, self.to_array())))

    def with_wob(self, wob: float) -> "TorqueLaw":
        """The same friction parameters at another weight on bit [N]."""
        return replace(self, wob=float(wob))

    @classmethod
    def from_fields(cls, params) -> "TorqueLaw":
        """The law held by a model's Params (the inverse of :meth:`fields`)."""
        scale = float(params.speed_scale)
        unit = next((u for u, s in SPEED_SCALE.items() if abs(s - scale) < 1e-12 * s), None)
        if unit is None:
            raise ConfigError("speed_scale", scale, f"one of {sorted(SPEED_SCALE.values())}")
        return cls(params.wob, params.lambda_s, params.lambda_k, params.lambda_d, params.lambda_str, unit)


def breakaway_torque(law: TorqueLaw) -> float:
    """T_cf = (2/3) lambda_s W_b, the torque a stuck bit holds before it slips [N m] (Eq. 4.6)."""
    return float(breakaway_kernel(law.to_array()))


def slip_torque(speed, law: TorqueLaw) -> np.ndarray:
    """T_dr(w), the reaction torque of a slipping bit [N m] (Eq. 4.7).

    Parameters
    ----------
    speed : array_like
        Bit speed w [rad/s], >= 0 (the bit never turns backwards).
    law : TorqueLaw
        The law and its speed unit.

    Returns
    -------
    ndarray
        T_dr [N m], same shape as ``speed``; T_dr(0) is the limit T_dr(0+) = T_cf.
    """
    w = np.asarray(speed, dtype=float)
    if np.any(~np.isfinite(w)) or np.any(w < 0):
        raise ConfigError("speed", "negative or non-finite speeds", "bit speeds >= 0 [rad/s]")
    return _slip_vector(w.ravel(), law.to_array()).reshape(w.shape)


@numba.njit(cache=True)
def _slip_vector(w, p):
    out = np.empty_like(w)
    for i in range(w.shape[0]):
        out[i] = slip_kernel(w[i], p)
    return out


def slip_torque_slope(speed, law: TorqueLaw) -> np.ndarray:
    """dT_dr/dw [N m s/rad] at the bit speed w [rad/s] (for the linear stability of fixed points).

    Uses g'(x) = (e^{-x} - 3 g(x)) / x, from x^3 g(x) = int_0^x s^2 e^{-s} ds, with its series
    g'(0) = -1/4 + x/5 - ... near 0.
    """
    w = np.atleast_1d(np.asarray(speed, dtype=float))
    s = law.speed_scale
    x = law.lambda_d * w * s
    g = _decay_vector(x)
    small = np.abs(x) < 1e-3
    with np.errstate(divide="ignore", invalid="ignore"):
        dg = np.where(small, -0.25 + x / 5.0 - x * x / 12.0, (np.exp(-x) - 3.0 * g) / np.where(small, 1.0, x))
    slope = 2 * law.wob * (law.lambda_s - law.lambda_k) * dg * law.lambda_d * s + 0.5 * law.wob * law.lambda_str * s
    return slope.reshape(np.shape(speed))


@numba.njit(cache=True)
def _decay_vector(x):
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = decay_shape(x[i])
    return out


def decay_shape_values(x) -> np.ndarray:
    """g(x) of :func:`decay_shape` on an array [1]."""
    a = np.asarray(x, dtype=float)
    return _decay_vector(a.ravel()).reshape(a.shape)


def slip_torque_quadrature(speed: float, law: TorqueLaw, radius: float) -> float:
    """T_dr(w) [N m] by adaptive quadrature of Eq. A.1, independent of the closed form.

    T = (2 W_b / R^2) int_0^R mu(r, w) r^2 dr with mu = mu_k + (mu_s - mu_k) exp(-d_c r w) + mu_str r w
    and mu_s = lambda_s / R, mu_k = lambda_k / R, d_c = lambda_d / R, mu_str = lambda_str / R^2.

    Parameters
    ----------
    speed : float
        Bit speed w [rad/s].
    law : TorqueLaw
        The law.
    radius : float
        Bit radius R [m] (the result does not depend on it; it is the check that it does not).
    """
    if not radius > 0:
        raise ConfigError("radius", radius, "a bit radius > 0 [m]")
    v = float(speed) * law.speed_scale
    mu_s, mu_k = law.lambda_s / radius, law.lambda_k / radius
    d_c, mu_str = law.lambda_d / radius, law.lambda_str / radius**2

    def integrand(r: float) -> float:
        return (mu_k + (mu_s - mu_k) * math.exp(-d_c * r * v) + mu_str * r * v) * r * r

    from scipy import integrate  # here: the models need no scipy.integrate

    value, _ = integrate.quad(integrand, 0.0, radius, epsabs=0.0, epsrel=1e-13, limit=200)
    return 2.0 * law.wob / radius**2 * value


def equivalent_friction(speed, law: TorqueLaw, radius: float) -> np.ndarray:
    """Equivalent friction coefficient mu_eq = 3 T_dr / (2 R W_b) [1] (Fig. 3.19).

    The uniform coefficient that gives the same torque through Eq. A.1 (a constant mu gives
    T = (2/3) mu R W_b).

    Parameters
    ----------
    speed : array_like
        Bit speed [rad/s].
    law : TorqueLaw
        The law.
    radius : float
        Bit radius R [m].
    """
    if not radius > 0:
        raise ConfigError("radius", radius, "a bit radius > 0 [m]")
    if law.wob <= 0:
        raise ConfigError("law.wob", law.wob, "a weight on bit > 0 [N]")
    return 1.5 * slip_torque(speed, law) / (radius * law.wob)


# ---- identification -----------------------------------------------------------------------------

@dataclass(frozen=True)
class TorqueFit:
    """A torque law identified from measured (speed, TOB, WOB) rows.

    Attributes
    ----------
    law : TorqueLaw
        The fitted law at the mean weight on bit of the rows (for the constant-friction case
        lambda_s = lambda_k and lambda_d = lambda_str = 0).
    fit : rigdyn.identify.FitResult
        Estimates, standard errors and covariance of the fitted lambdas (units in ``fit.units``),
        residuals [N m].
    rms_nm : float
        Root-mean-square residual [N m].
    """

    law: TorqueLaw
    fit: object
    rms_nm: float


_FULL = ("lambda_s", "lambda_k", "lambda_d", "lambda_str")


def _law_units(unit: str) -> tuple[str, ...]:
    return ("m", "m", "s/rad" if unit == "rad/s" else "1/rpm", "m s/rad" if unit == "rad/s" else "m/rpm")


def _rows(speed, tob, wob) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    arrays = [np.asarray(a, dtype=float).ravel() for a in (speed, tob, wob)]
    n = arrays[0].size
    names = ("speed", "tob", "wob")
    for name, a in zip(names, arrays):
        if a.size != n or not np.all(np.isfinite(a)):
            raise ConfigError(name, f"{a.size} values", f"{n} finite values, one per row")
    if np.any(arrays[0] < 0) or np.any(arrays[2] <= 0):
        raise ConfigError("speed, wob", "negative speed or non-positive WOB", "speeds >= 0 [rad/s], WOB > 0 [N]")
    return arrays[0], arrays[1], arrays[2]


def fit_torque_law(speed, tob, wob, *, law_speed_unit: SpeedUnit | None = None, sigma=None,
                   constant_friction: bool = False, speed_unit: SpeedUnit | None = None) -> TorqueFit:
    """Fit the torque law (Eq. 3.1) to measured rows of (bit speed, TOB, WOB) by least squares.

    Each row is modelled at its own weight on bit, T_i = T_dr(w_i; W_i, lambda), with one set of
    lambdas for all rows (fit one WOB level at a time, as Table 3.3 does: see
    :func:`fit_torque_law_by_wob`). Bounds: every lambda >= 0. The decay rate makes the fit non-convex:
    it is started from four decay lengths and the best converged fit is kept.

    Parameters
    ----------
    speed : array_like (n,)
        Bit speed [rad/s], >= 0: always rad/s, whatever ``law_speed_unit`` says.
    tob : array_like (n,)
        Torque on bit [N m].
    wob : array_like (n,)
        Weight on bit [N], > 0.
    law_speed_unit : {'rpm', 'rad/s'}
        The reading of the law: the speed unit its fitted lambda_d [1/unit] and lambda_str [m/unit]
        refer to (Table 3.3 was fitted in rpm; chapter 4 reads it in rad/s, ``docs/readings.md``). It
        changes the numbers of lambda_d and lambda_str, not the fitted curve. Required.
    sigma : float or array_like (n,), optional
        Standard deviation of each TOB [N m]; given, the covariance is absolute, otherwise it is
        scaled by the residual scatter.
    constant_friction : bool
        Fit only lambda_k of a constant torque (2/3) lambda_k W_b (the 0.94 and 0.85 kN rows).
    speed_unit : {'rpm', 'rad/s'}, optional
        Deprecated name of ``law_speed_unit`` (it read as the unit of ``speed``, which is rad/s).

    Returns
    -------
    TorqueFit
        The best fit; check ``fit.fit.success`` and ``fit.fit.undetermined``, and
        :func:`rigdyn.identify.result.estimate_warnings` for estimates on a bound (lambda = 0) or with a
        standard error above 100 %.
    """
    from rigdyn.identify.fit import fit_least_squares

    if speed_unit is not None:
        if law_speed_unit is not None and law_speed_unit != speed_unit:
            raise ConfigError("speed_unit", speed_unit, f"the same as law_speed_unit = {law_speed_unit!r}, or left out")
        warnings.warn("fit_torque_law(speed_unit=...) is deprecated: the speed is always rad/s; name the law's "
                      "reading law_speed_unit=...", DeprecationWarning, stacklevel=2)
        law_speed_unit = speed_unit
    if law_speed_unit not in SPEED_SCALE:
        raise ConfigError("law_speed_unit", law_speed_unit,
                          "'rad/s' or 'rpm': the speed unit lambda_d and lambda_str refer to (the speed "
                          "argument is rad/s either way)")
    w, t, W = _rows(speed, tob, wob)
    scale = SPEED_SCALE[law_speed_unit]
    index = np.arange(w.size, dtype=float)
    absolute = sigma is not None
    if constant_friction:
        def model(i, lam_k):
            return (2.0 / 3.0) * lam_k * W[i.astype(int)]

        fit = fit_least_squares(model, index, t, [1.5 * np.mean(t / W)], names=("lambda_k",), units=("m",),
                                sigma=sigma, absolute_sigma=absolute, bounds=([0.0], [np.inf]))
        lam = fit["lambda_k"]
        law = TorqueLaw(float(np.mean(W)), lam, lam, 0.0, 0.0, law_speed_unit)
        return TorqueFit(law, fit, float(np.sqrt(np.mean(fit.residuals ** 2))))

    def model(i, ls, lk, ld, lstr):
        p = np.array([0.0, ls, lk, ld, lstr, scale])
        rows = i.astype(int)
        out = np.empty(rows.size)
        for j, r in enumerate(rows):
            p[0] = W[r]
            out[j] = slip_kernel(w[r], p)
        return out

    ratio = 1.5 * t / W  # the lambda a constant friction would need at each row [m]
    order = np.argsort(w)
    lam_k0 = float(np.mean(ratio[order[-max(1, w.size // 3):]]))
    lam_s0 = max(float(ratio[order[0]]), lam_k0) * 1.05
    typical = float(np.median(w[w > 0])) * scale if np.any(w > 0) else 1.0
    best = None
    for decay in (0.3, 1.0, 3.0, 10.0):  # multi-start over the decay rate: the fit is not convex in it
        p0 = [lam_s0, lam_k0, decay / typical, 1e-3 * lam_k0 / typical]
        try:
            fit = fit_least_squares(model, index, t, p0, names=_FULL, units=_law_units(law_speed_unit), sigma=sigma,
                                    absolute_sigma=absolute, bounds=([0.0] * 4, [np.inf] * 4))
        except (ValueError, np.linalg.LinAlgError):
            continue
        if best is None or (fit.success, -fit.rss) > (best.success, -best.rss):
            best = fit
    if best is None:
        raise ConfigError("rows", w.size, "rows the torque law can be fitted to")
    law = TorqueLaw(float(np.mean(W)), best["lambda_s"], best["lambda_k"], best["lambda_d"], best["lambda_str"],
                    law_speed_unit)
    return TorqueFit(law, best, float(np.sqrt(np.mean(best.residuals ** 2))))


def wob_groups(wob, tolerance: float = 300.0) -> list[np.ndarray]:
    """Indices of rows at one WOB level: sorted WOB values split where the gap exceeds ``tolerance`` [N]."""
    W = np.asarray(wob, dtype=float).ravel()
    if not tolerance > 0:
        raise ConfigError("tolerance", tolerance, "a WOB gap > 0 [N]")
    order = np.argsort(W)
    cuts = np.flatnonzero(np.diff(W[order]) > tolerance) + 1
    return [np.sort(g) for g in np.split(order, cuts)]


def fit_torque_law_by_wob(speed, tob, wob, *, tolerance: float = 300.0, **options) -> list[TorqueFit]:
    """One :func:`fit_torque_law` per WOB level (Table 3.3 style); ``options`` are passed on.

    Levels with fewer rows than five (the four lambdas need a residual) fall back to the
    constant-friction fit. Speeds [rad/s], TOB [N m], WOB [N]; name the law's reading
    ``law_speed_unit`` (see :func:`fit_torque_law`).
    """
    w, t, W = _rows(speed, tob, wob)
    fits = []
    sigma = options.pop("sigma", None)
    for rows in wob_groups(W, tolerance):
        s = None if sigma is None else np.broadcast_to(np.asarray(sigma, dtype=float), w.shape)[rows]
        constant = options.get("constant_friction", False) or rows.size < 5
        kwargs = options | {"constant_friction": constant}
        fits.append(fit_torque_law(w[rows], t[rows], W[rows], sigma=s, **kwargs))
    return fits


# ---- the torque-law identification of `rigdyn fit torque-law` ----------------------------------------

def _level_label(wob: float, stem: str | None) -> str:
    return f"{stem}: {wob / 1000:.2f} kN" if stem else f"{wob / 1000:.2f} kN"


def identify_torque_law(records, *, law_speed_unit: SpeedUnit, tob_sigma: float | None = None,
                        constant_friction: bool = False, levels_kn=None, wob_gap: float = 300.0,
                        curve_points: int = 200, use: int = 1):
    """Eq. 3.1 fitted per WOB level to measured tables of (bit speed, TOB, WOB), as Table 3.3.

    Parameters
    ----------
    records : xarray.Dataset or sequence of them
        Tables (dimension ``row``) as :func:`rigdyn.identify.records.read_record` returns them, with the
        columns ``bit_speed`` [rad/s], ``tob`` [N m] and ``wob`` [N] (SI: the file may say rpm, kN).
        Each file's rows are split into WOB levels separately (one file, one bit and rock).
    law_speed_unit : {'rpm', 'rad/s'}
        The reading of the fitted law: the speed unit lambda_d and lambda_str refer to.
    tob_sigma : float, optional
        Standard deviation of the TOB [N m]: the covariance is then absolute; otherwise it is scaled by
        the residual scatter of each level.
        A column ``level`` [1] (any numbers) says which rows form a level; without it, levels are split
        by ``wob_gap``.
    constant_friction : bool
        Fit every level as constant friction, T = (2/3) lambda_k W_b (levels of fewer than five rows are
        fitted so anyway).
    levels_kn : sequence of float, optional
        Fit only the levels whose mean WOB lies within ``wob_gap`` of one of these [kN].
    wob_gap : float
        Rows whose sorted WOB differ by more than this start a new level [N].
    curve_points : int
        Speeds of each fitted curve in the overlay.
    use : int
        Which level (1-based, in the order fitted: by file, then by WOB) goes into the ``fig4.8`` snippet
        (its WOB and law as ``[plant]`` and ``[plant.law]``).

    Returns
    -------
    rigdyn.identify.result.Identification
        lambda_s, lambda_k [m], lambda_d [1/(speed unit)], lambda_str [m/(speed unit)] per level, named
        ``lambda_k[2.19 kN]``; warnings for a lambda on its bound 0 or with a standard error above 100 %.
        The config is a ``fig4.8`` snippet with the law of level ``use``.

    Raises
    ------
    ConfigError
        A missing column or a unit of another quantity, a level selection that matches nothing.
    rigdyn.identify.fit.FitError
        A level whose fit did not converge or whose data do not determine some lambda.
    """
    import xarray as xr

    from rigdyn.identify.fit import FitError, check_fit
    from rigdyn.identify.records import require
    from rigdyn.identify.result import Identification, estimate_warnings

    if isinstance(records, xr.Dataset):
        records = [records]
    records = list(records)
    if not records:
        raise ConfigError("records", "none", "one or more tables of bit_speed, tob, wob")
    if law_speed_unit not in SPEED_SCALE:
        raise ConfigError("law_speed_unit", law_speed_unit, "'rad/s' or 'rpm'")
    if tob_sigma is not None and not (math.isfinite(tob_sigma) and tob_sigma > 0):
        raise ConfigError("tob_sigma", tob_sigma, "a standard deviation > 0 [N m]")
    stems = [r.attrs.get("file", f"record {i + 1}").rsplit(".", 1)[0] for i, r in enumerate(records)]
    names, values, units, blocks, warnings_, fits, levels = [], [], [], [], [], [], []
    row_data = {k: [] for k in ("bit_speed", "wob", "tob", "model", "level")}
    wanted = None if levels_kn is None else [1000.0 * float(v) for v in levels_kn]
    matched = set()
    for record, stem in zip(records, stems):
        require(record, {"bit_speed": "rad/s", "tob": "N m", "wob": "N"}, minimum=1, time_series=False)
        w, t, W = _rows(record["bit_speed"].values, record["tob"].values, record["wob"].values)
        if "level" in record.data_vars:  # the file says which rows form a level
            require(record, {"level": "1"})
            marks = record["level"].values
            groups = [np.flatnonzero(marks == m) for m in dict.fromkeys(marks)]
        else:
            groups = wob_groups(W, wob_gap)
        for rows in groups:
            mean_wob = float(np.mean(W[rows]))
            if wanted is not None:
                hit = [i for i, v in enumerate(wanted) if abs(v - mean_wob) <= wob_gap]
                if not hit:
                    continue
                matched.update(hit)
            label = _level_label(mean_wob, stem if len(records) > 1 else None)
            constant = constant_friction or rows.size < 5
            if rows.size < (1 if constant and tob_sigma is not None else 2 if constant else 5):
                raise ConfigError(f"level {label}", f"{rows.size} rows", "at least 2 rows (5 for the four lambdas)")
            sigma = None if tob_sigma is None else np.full(rows.size, tob_sigma)
            fit = fit_torque_law(w[rows], t[rows], W[rows], law_speed_unit=law_speed_unit, sigma=sigma,
                                 constant_friction=constant)
            if fit.fit.undetermined:
                raise FitError(f"level {label}: the data do not determine {', '.join(fit.fit.undetermined)} (the "
                               "Jacobian is rank-deficient at the estimate); fit the level with --constant-friction "
                               "if its torque does not vary with speed, or leave it out with --levels")
            check_fit(fit.fit, what=f"level {label}: the torque-law fit",
                      remedy="fitting the level with --constant-friction, or leaving it out (--levels)")
            law = fit.law
            level_names = tuple(f"{n}[{label}]" for n in _FULL)
            full_values = np.array([law.lambda_s, law.lambda_k, law.lambda_d, law.lambda_str])
            cov = np.zeros((4, 4))
            if constant:  # lambda_s := lambda_k and no decay: one estimate, shown in both places
                cov[:2, :2] = fit.fit.covariance[0, 0]
                level_warnings = estimate_warnings((level_names[1],), fit.fit.values, fit.fit.stderr,
                                                   (np.zeros(1), np.full(1, np.inf)))
            else:
                cov = fit.fit.covariance
                level_warnings = estimate_warnings(level_names, fit.fit.values, fit.fit.stderr,
                                                   (np.zeros(4), np.full(4, np.inf)))
            names += level_names
            values.append(full_values)
            blocks.append(cov)
            units += _law_units(law_speed_unit)
            warnings_ += [f"level {label}: {m}" for m in level_warnings]
            fits.append(fit.fit)
            levels.append({"label": label, "wob": law.wob, "rows": int(rows.size), "constant": constant,
                           "ok": not level_warnings, "law": law, "rms": fit.rms_nm, "file": stem})
            row_data["bit_speed"] += list(w[rows])
            row_data["wob"] += list(W[rows])
            row_data["tob"] += list(t[rows])
            row_data["model"] += [float(slip_torque(wi, law.with_wob(Wi))) for wi, Wi in zip(w[rows], W[rows])]
            row_data["level"] += [len(levels) - 1] * rows.size
    if wanted is not None and len(matched) < len(wanted):
        missing = [f"{wanted[i] / 1000:g}" for i in range(len(wanted)) if i not in matched]
        found = ", ".join(f"{float(np.mean(W[g])) / 1000:.2f}" for r in records
                          for W in [r["wob"].values] for g in wob_groups(W, wob_gap))
        raise ConfigError("--levels", ", ".join(missing), f"WOB levels of the data [kN]: {found}")
    values = np.concatenate(values)
    covariance = _block_diagonal(blocks)
    stderr = np.sqrt(np.diag(covariance))
    speed_max = max(float(np.max(r["bit_speed"].values)) for r in records)
    speed = np.linspace(0.0, 1.05 * speed_max, curve_points)
    curves = np.array([slip_torque(speed, lv["law"]) for lv in levels])
    measured = np.array(row_data["tob"])
    model = np.array(row_data["model"])
    overlay = xr.Dataset(
        {
            "bit_speed": ("row", row_data["bit_speed"], {"units": "rad/s", "long_name": "measured bit speed"}),
            "wob": ("row", row_data["wob"], {"units": "N", "long_name": "measured weight on bit"}),
            "tob": ("row", measured, {"units": "N m", "long_name": "measured torque on bit"}),
            "model_tob": ("row", model, {"units": "N m", "long_name": "Eq. 3.1 at the row's speed and WOB"}),
            "residual": ("row", measured - model, {"units": "N m", "long_name": "measured - model"}),
            "row_level": ("row", row_data["level"], {"units": "1", "long_name": "index of the row's WOB level"}),
            "level_wob": ("level", [lv["wob"] for lv in levels], {"units": "N", "long_name": "mean WOB of the level"}),
            "level_ok": ("level", [int(lv["ok"]) for lv in levels],
                         {"units": "1", "long_name": "1: every lambda identified, 0: not identified"}),
            "curve": (("level", "speed"), curves, {"units": "N m", "long_name": "fitted T_dr (Eq. 3.1)"}),
        },
        coords={"row": ("row", np.arange(1, measured.size + 1), {"units": "1", "long_name": "fitted row"}),
                "level": ("level", [lv["label"] for lv in levels], {"units": "1", "long_name": "WOB level"}),
                "speed": ("speed", speed, {"units": "rad/s", "long_name": "bit speed"})},
    )
    if not 1 <= use <= len(levels):
        raise ConfigError("--use", use, f"a level number 1 to {len(levels)} (in the order fitted)")
    chosen = levels[use - 1]["law"]
    config = {"scenario": "fig4.8",
              "note": f"the law of level {levels[use - 1]['label']} (--use {use}) in the 2-DOF rig of Fig. 4.8; "
                      "the others: " + ("; ".join(
                          f"{lv['label']}: lambda_s {lv['law'].lambda_s:.6g}, lambda_k {lv['law'].lambda_k:.6g}, "
                          f"lambda_d {lv['law'].lambda_d:.6g}, lambda_str {lv['law'].lambda_str:.6g}"
                          for i, lv in enumerate(levels) if i != use - 1) or "none"),
              "plant": {"wob_n": float(chosen.wob),
                        "law": {"lambda_s_m": chosen.lambda_s, "lambda_k_m": chosen.lambda_k,
                                "lambda_d_per_speed_unit": chosen.lambda_d,
                                "lambda_str_m_per_speed_unit": chosen.lambda_str, "speed_unit": law_speed_unit}}}
    settings = {"law_speed_unit": law_speed_unit, "tob_sigma_nm": tob_sigma,
                "covariance": "absolute (tob_sigma)" if tob_sigma is not None else "scaled by the residual scatter",
                "constant_friction": constant_friction, "levels_kn": None if levels_kn is None else list(levels_kn),
                "wob_gap_n": wob_gap, "bounds": "every lambda >= 0",
                "method": "trust-region reflective least squares, started from four decay lengths",
                "levels": [{"label": lv["label"], "wob_n": lv["wob"], "rows": lv["rows"],
                            "model": "constant friction" if lv["constant"] else "Eq. 3.1",
                            "rms_residual_nm": lv["rms"]} for lv in levels]}
    return Identification(kind="torque-law", names=tuple(names), values=values, stderr=stderr, covariance=covariance,
                          units=tuple(units), fit=fits[0], settings=settings, overlay=overlay,
                          config=config, warnings=tuple(warnings_), fits=tuple(fits))


def _block_diagonal(blocks) -> np.ndarray:
    n = sum(b.shape[0] for b in blocks)
    out = np.zeros((n, n))
    i = 0
    for b in blocks:
        k = b.shape[0]
        out[i:i + k, i:i + k] = b
        i += k
    return out
