"""Identification of the top motor and gearing (thesis section 4.2) and of the flexible shaft (3.3.1).

The motor and gearing are a disk J_t w' + c_t w = T_t (Eq. 4.12). The thesis identifies it in three
steps, each a function here that works on the thesis tables and on a user's own records:

* Eq. 4.10, :func:`motor_torque_from_pair`: two steady drilling runs at the same requested torque
  give T_t = (w_2 T_b1 - w_1 T_b2) / (w_2 - w_1) (from T_t - T_b = c_t w at each);
* Eq. 4.11, :func:`motor_torque_from_estimate` and :func:`requested_torque_percent`: the converter's
  linear maps (units as consistent; the text swaps the labels);
* Eqs 4.13-4.15, :func:`identify_run_up_two_point`: c_t = T_t / w(t_f), J_t = T_t / w'(t_l) from a
  line fit over the first t_l = 0.7 s, and the bias estimate c_t t_l / (3 J_t).

Beyond the thesis, :func:`fit_run_up` fits the whole first-order response of a run-up record (no
bias from neglecting the damping). The free decay of the shaft uses the core routine shared with
the rotor rig (:func:`rigdyn.identify.free_decay.identify_free_decay`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rigdyn.errors import ConfigError
from rigdyn.identify.fit import FitResult, fit_least_squares
from rigdyn.identify.free_decay import FreeDecayResult, identify_free_decay

# Eq. 4.11 (section 4.2.1), units as consistent: T_t [N m] from T_hat [%], T_c [%] from T_t [N m]
ESTIMATE_SLOPE_NM_PER_PERCENT = -5.453
ESTIMATE_OFFSET_NM = 24.844
REQUEST_SLOPE_PERCENT_PER_NM = -0.229
REQUEST_OFFSET_PERCENT = 5.180
LINEAR_PART_S = 0.7  # t_l of Eq. 4.14 [s], section 4.2.2


def motor_torque_from_pair(speed_1, tob_1, speed_2, tob_2):
    """Eq. 4.10: motor torque T_t [N m] from two steady runs at the same requested torque.

    Parameters
    ----------
    speed_1, speed_2 : float or array
        Steady speeds of the two runs [rad/s], different.
    tob_1, tob_2 : float or array
        Their torques on bit [N m].

    Returns
    -------
    float or array
        T_t = (w_2 T_b1 - w_1 T_b2) / (w_2 - w_1) [N m].
    """
    w1, w2 = np.asarray(speed_1, dtype=float), np.asarray(speed_2, dtype=float)
    if np.any(w1 == w2):
        raise ConfigError("speed_2", speed_2, "a speed different from speed_1 (the pair must differ)")
    return (w2 * np.asarray(tob_1, dtype=float) - w1 * np.asarray(tob_2, dtype=float)) / (w2 - w1)


def damping_from_pair(speed_1, tob_1, speed_2, tob_2):
    """The motor damping c_t = (T_b2 - T_b1) / (w_1 - w_2) [N m s/rad] the same pair implies."""
    w1, w2 = np.asarray(speed_1, dtype=float), np.asarray(speed_2, dtype=float)
    return (np.asarray(tob_2, dtype=float) - np.asarray(tob_1, dtype=float)) / (w1 - w2)


def rounding_envelope(function, values: list[float], half_steps: list[float]) -> tuple[float, float]:
    """(min, max) of ``function(*values)`` over every value moved by up to its rounding half-step.

    Exact for functions monotone in each argument over the box (Eq. 4.10 is: linear in the torques
    and a ratio of linear functions in each speed), since the extremes then lie on its corners.
    """
    corners = [function(*(v + s * h for v, s, h in zip(values, signs, half_steps)))
               for signs in itertools.product((-1.0, 1.0), repeat=len(values))]
    return float(np.min(corners)), float(np.max(corners))


def half_step(printed: str) -> float:
    """Half a unit of the last printed digit of a number ("2.86" -> 0.005, "20.8" -> 0.05)."""
    text = printed.strip().lower().split("e")[0]
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** (-decimals)


def motor_torque_from_estimate(t_hat_percent):
    """Eq. 4.11: motor torque T_t [N m] from the converter's estimate T_hat [%] (negative: forward)."""
    return ESTIMATE_SLOPE_NM_PER_PERCENT * np.asarray(t_hat_percent, dtype=float) + ESTIMATE_OFFSET_NM


def requested_torque_percent(motor_torque):
    """Eq. 4.11: requested torque T_c [%] for a motor torque T_t [N m]."""
    return REQUEST_SLOPE_PERCENT_PER_NM * np.asarray(motor_torque, dtype=float) + REQUEST_OFFSET_PERCENT


def motor_torque_at_request(t_c_percent):
    """The inverse of :func:`requested_torque_percent`: T_t [N m] for T_c [%]; T_c = 0 gives the floor."""
    return (np.asarray(t_c_percent, dtype=float) - REQUEST_OFFSET_PERCENT) / REQUEST_SLOPE_PERCENT_PER_NM


def damping_from_final_speed(motor_torque, final_speed):
    """Eq. 4.13: c_t = T_t / w(t_f) [N m s/rad]."""
    return np.asarray(motor_torque, dtype=float) / np.asarray(final_speed, dtype=float)


def two_point_bias(damping, inertia, linear_part: float = LINEAR_PART_S):
    """Eq. 4.15: the relative error c_t t_l / (3 J_t) [1] of J_t from the initial slope."""
    return np.asarray(damping, dtype=float) * linear_part / (3.0 * np.asarray(inertia, dtype=float))


@dataclass(frozen=True)
class RunUpIdentification:
    """J_t and c_t of a run-up record with standard errors.

    Attributes
    ----------
    inertia, inertia_stderr : float
        J_t [kg m^2].
    damping, damping_stderr : float
        c_t [N m s/rad].
    torque : float
        Motor torque used [N m] (the record's mean).
    method : str
        "two-point" (Eqs 4.13-4.14) or "first-order fit".
    bias : float
        Eq. 4.15 estimate of the relative error of J_t (two-point only; 0 for the fit) [1].
    fit : FitResult or None
        The underlying least-squares fit (first-order fit only).
    """

    inertia: float
    inertia_stderr: float
    damping: float
    damping_stderr: float
    torque: float
    method: str
    bias: float = 0.0
    fit: FitResult | None = None


def _record(t: ArrayLike, speed: ArrayLike, torque) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    w = np.asarray(speed, dtype=float)
    if t.ndim != 1 or t.shape != w.shape or t.size < 8:
        raise ConfigError("t, speed", (t.shape, w.shape), "two 1-D arrays of one length >= 8")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(w)) and np.all(np.diff(t) > 0)):
        raise ConfigError("t, speed", "non-finite or non-increasing values", "finite speeds at increasing times")
    T = np.broadcast_to(np.asarray(torque, dtype=float), t.shape)
    if not np.all(np.isfinite(T)):
        raise ConfigError("torque", "non-finite values", "a finite torque [N m] (scalar or per sample)")
    return t, w, np.array(T)


def identify_run_up_two_point(t, speed, torque, *, linear_part: float = LINEAR_PART_S,
                              final_part: float = 0.1) -> RunUpIdentification:
    """Eqs 4.13-4.15 on a run-up record from rest under a constant torque.

    Parameters
    ----------
    t : array_like (n,)
        Times [s], increasing, starting when the torque is applied.
    speed : array_like (n,)
        Motor speed [rad/s].
    torque : float or array_like (n,)
        Motor torque [N m] (its mean is used).
    linear_part : float
        t_l [s]: the line fit runs over [t[0], t[0] + t_l] (0.7 s in the thesis).
    final_part : float
        Fraction of the record at its end averaged as the final speed w(t_f) (the motor must have
        settled there).

    Returns
    -------
    RunUpIdentification
        c_t = T / w(t_f) with the standard error of the mean final speed; J_t = T / slope with the
        slope's standard error; ``bias`` the Eq. 4.15 estimate of J_t's relative error.
    """
    t, w, T = _record(t, speed, torque)
    if not (0 < final_part < 1) or not linear_part > 0:
        raise ConfigError("linear_part, final_part", (linear_part, final_part), "t_l > 0 [s] and 0 < final_part < 1")
    torque_mean = float(np.mean(T))
    early = t <= t[0] + linear_part
    late = t >= t[0] + (1 - final_part) * (t[-1] - t[0])
    if np.count_nonzero(early) < 3 or np.count_nonzero(late) < 2:
        raise ConfigError("t", f"{t.size} samples over {t[-1] - t[0]} s", "a record sampled finely enough")
    coef, cov = np.polyfit(t[early] - t[0], w[early], 1, cov=True)
    slope, slope_err = float(coef[0]), float(math.sqrt(cov[0, 0]))
    final = float(np.mean(w[late]))
    final_err = float(np.std(w[late], ddof=1) / math.sqrt(np.count_nonzero(late)))
    damping = torque_mean / final
    inertia = torque_mean / slope
    return RunUpIdentification(inertia=inertia, inertia_stderr=inertia * slope_err / abs(slope), damping=damping,
                               damping_stderr=damping * final_err / abs(final), torque=torque_mean,
                               method="two-point", bias=float(two_point_bias(damping, inertia, linear_part)))


def first_order_response(t, torque, inertia: float, damping: float, initial_speed: float = 0.0) -> np.ndarray:
    """Speed [rad/s] of J w' + c w = T(t) from w(t[0]) = initial_speed, T held linear between samples.

    Exact for a constant torque (w = T/c + (w_0 - T/c) exp(-c (t - t_0) / J)); for a sampled torque
    each step uses the exact response to the step's mean torque.
    """
    t = np.asarray(t, dtype=float)
    T = np.broadcast_to(np.asarray(torque, dtype=float), t.shape)
    decay = np.exp(-damping / inertia * np.diff(t))
    mean_torque = 0.5 * (T[1:] + T[:-1])
    w = np.empty_like(t)
    w[0] = initial_speed
    for i in range(t.size - 1):
        w[i + 1] = w[i] * decay[i] + mean_torque[i] / damping * (1.0 - decay[i])
    return w


def fit_run_up(t, speed, torque, *, sigma=None) -> RunUpIdentification:
    """Fit J_t, c_t and the initial speed of J_t w' + c_t w = T(t) to a whole run-up record.

    Parameters
    ----------
    t : array_like (n,)
        Times [s], increasing.
    speed : array_like (n,)
        Motor speed [rad/s].
    torque : float or array_like (n,)
        Motor torque [N m]: a constant or the recorded torque at each sample.
    sigma : float, optional
        Speed noise [rad/s]; given, the covariance is absolute, otherwise scaled by the residuals.

    Returns
    -------
    RunUpIdentification
        Least-squares estimates with standard errors (``fit`` holds the covariance).
    """
    t, w, T = _record(t, speed, torque)
    start = identify_run_up_two_point(t, w, T) if t[-1] - t[0] > LINEAR_PART_S else None
    c0 = start.damping if start and np.isfinite(start.damping) and start.damping > 0 else float(np.mean(T) / np.max(w))
    j0 = start.inertia if start and np.isfinite(start.inertia) and start.inertia > 0 else c0 * (t[-1] - t[0]) / 5

    def model(tt, inertia, damping, w0):
        return first_order_response(tt, T, inertia, damping, w0)

    fit = fit_least_squares(model, t, w, [j0, c0, float(w[0])], names=("inertia", "damping", "initial_speed"),
                            units=("kg m^2", "N m s/rad", "rad/s"), sigma=sigma, absolute_sigma=sigma is not None,
                            bounds=([1e-12, 1e-12, -np.inf], [np.inf, np.inf, np.inf]))
    return RunUpIdentification(inertia=fit["inertia"], inertia_stderr=fit.error("inertia"), damping=fit["damping"],
                               damping_stderr=fit.error("damping"), torque=float(np.mean(T)),
                               method="first-order fit", fit=fit)


def identify_shaft_free_decay(t, twist, bha_inertia: float, *, inertia_stderr: float = 0.0) -> FreeDecayResult:
    """Torsional stiffness k [N m/rad] and damping c [N m s/rad] of the flexible shaft from a free decay.

    The BHA (inertia J [kg m^2]) on the shaft, clamped at the motor, released from a twist (Fig. 3.14b,
    J theta'' + c theta' + k theta = 0); the record ``twist`` [rad] at uniform times ``t`` [s]. The
    same core routine identifies the rotor's snubber ring (section 5.5).
    """
    return identify_free_decay(t, twist, bha_inertia, inertia_stderr=inertia_stderr, kind="torsional",
                               signal_unit="rad")


# ---- the motor identifications of `rigdyn fit motor` and `rigdyn fit motor-torque` -------------------

_TORQUE_COLUMNS = {  # how a record gives the motor torque: column -> (unit, meaning, map to N m)
    "motor_torque": ("N m", "the recorded motor torque T_t", None),
    "torque_estimate": ("1", "the converter's torque estimate T_hat, through Eq. 4.11", "estimate"),
    "command": ("1", "the requested torque T_c, through the inverse of Eq. 4.11", "request"),
}


def _record_torque(record) -> tuple[np.ndarray, str]:
    """Motor torque [N m] at each sample of ``record`` and how it was obtained (see docs/fit.md)."""
    from rigdyn.identify.records import require

    for column, (unit, meaning, mapping) in _TORQUE_COLUMNS.items():
        if column in record.variables:
            require(record, {column: unit})
            values = record[column].values
            if mapping == "estimate":  # Eq. 4.11 is written in percent; the record holds fractions
                return motor_torque_from_estimate(100.0 * values), meaning
            if mapping == "request":
                return motor_torque_at_request(100.0 * values), meaning
            return np.asarray(values, dtype=float), meaning
    name = record.attrs.get("file", "record")
    raise ConfigError(f"{name}: column motor_torque", "missing",
                      "one of 'motor_torque [N m]', 'torque_estimate [%]' (T_hat) or 'command [%]' (T_c)")


def identify_motor(record, *, window_s=None, linear_part: float = LINEAR_PART_S, final_part: float = 0.1,
                   speed_sigma: float | None = None):
    """J_t and c_t from a run-up record, by the first-order fit and by Eqs 4.13-4.15.

    Parameters
    ----------
    record : xarray.Dataset
        A time series (coordinate ``time`` [s]) with ``motor_speed`` [rad/s] and the torque as
        ``motor_torque`` [N m], ``torque_estimate`` (T_hat, a fraction; % in the file) or ``command``
        (T_c, a fraction); the last two are mapped to N m by the thesis rig's Eq. 4.11.
    window_s : (float, float), optional
        The part of the record fitted [s]; it must start when the torque is applied (w' = T / J_t there).
    linear_part : float
        t_l of Eq. 4.14 [s]: the initial line fit of the two-point method.
    final_part : float
        Fraction of the window at its end averaged as the final speed of Eq. 4.13.
    speed_sigma : float, optional
        Speed noise [rad/s]: absolute covariance; otherwise scaled by the residual scatter.

    Returns
    -------
    rigdyn.identify.result.Identification
        ``motor_inertia_kgm2`` [kg m^2], ``motor_damping_nms_per_rad`` [N m s/rad], ``initial_speed_rad_s``
        [rad/s] of the fit, and ``two_point_motor_inertia_kgm2``, ``two_point_motor_damping_nms_per_rad`` of
        Eqs 4.13-4.14 (J_t biased high by about the Eq. 4.15 error, given in ``settings``). The config is a
        ``fig4.8`` snippet with the fitted J_t and c_t.
    """
    import xarray as xr

    from rigdyn.identify.fit import check_fit
    from rigdyn.identify.records import cut_window, require
    from rigdyn.identify.result import Identification, estimate_warnings

    require(record, {"motor_speed": "rad/s"}, minimum=8, time_series=True)
    torque_all, torque_source = _record_torque(record)
    record = record.assign(_torque=("time", torque_all))
    record = cut_window(record, window_s, 8)
    t, w, T = record["time"].values, record["motor_speed"].values, record["_torque"].values
    if speed_sigma is not None and not (math.isfinite(speed_sigma) and speed_sigma > 0):
        raise ConfigError("--speed-sigma", speed_sigma, "a standard deviation > 0 [rad/s]")
    if t[-1] - t[0] <= linear_part:
        raise ConfigError("--window", f"{t[-1] - t[0]:g} s of record",
                          f"a run-up longer than the linear part t_l = {linear_part:g} s of Eq. 4.14")
    full = fit_run_up(t, w, T, sigma=speed_sigma)
    check_fit(full.fit, what="the first-order run-up fit of J_t, c_t",
              remedy="a window that starts when the torque is applied and ends after the speed settles (--window)")
    two = identify_run_up_two_point(t, w, T, linear_part=linear_part, final_part=final_part)
    names = ("motor_inertia_kgm2", "motor_damping_nms_per_rad", "initial_speed_rad_s",
             "two_point_motor_inertia_kgm2", "two_point_motor_damping_nms_per_rad")
    units = ("kg m^2", "N m s/rad", "rad/s", "kg m^2", "N m s/rad")
    values = np.array([full.inertia, full.damping, full.fit["initial_speed"], two.inertia, two.damping])
    covariance = np.full((5, 5), np.nan)  # the two methods' cross terms are not estimated
    covariance[:3, :3] = full.fit.covariance
    covariance[3:, 3:] = np.diag([two.inertia_stderr ** 2, two.damping_stderr ** 2])
    stderr = np.array([*full.fit.stderr, two.inertia_stderr, two.damping_stderr])
    lower = np.array([1e-12, 1e-12, -np.inf, -np.inf, -np.inf])
    warnings_ = estimate_warnings(names[:2], values[:2], stderr[:2], (lower[:2], np.full(2, np.inf)))
    warnings_ += estimate_warnings(names[3:], values[3:], stderr[3:])
    model = first_order_response(t, T, full.inertia, full.damping, full.fit["initial_speed"])
    early = t <= t[0] + linear_part
    line = np.where(early, T.mean() / two.inertia * (t - t[0]), np.nan)
    overlay = xr.Dataset(
        {"measured": ("time", w, {"units": "rad/s", "long_name": "measured motor speed"}),
         "model": ("time", model, {"units": "rad/s", "long_name": "first-order fit J_t w' + c_t w = T_t"}),
         "model_two_point": ("time", line, {"units": "rad/s", "long_name": "initial line of Eq. 4.14"}),
         "residual": ("time", w - model, {"units": "rad/s", "long_name": "measured - first-order fit"}),
         "motor_torque": ("time", T, {"units": "N m", "long_name": f"motor torque ({torque_source})"})},
        coords={"time": ("time", t, {"units": "s", "long_name": "time"})})
    settings = {"window_s": [float(t[0]), float(t[-1])], "samples": int(t.size), "torque": torque_source,
                "mean_torque_nm": float(T.mean()), "linear_part_s": linear_part, "final_part": final_part,
                "speed_sigma_rad_s": speed_sigma,
                "covariance": "absolute (speed_sigma)" if speed_sigma is not None else "scaled by the residual scatter",
                "two_point_bias_eq_4_15": two.bias,
                "two_point_note": "J_t from the initial slope neglects the damping: biased high by about the "
                                  "Eq. 4.15 error; the first-order fit is not",
                "method": "trust-region reflective least squares of the exact first-order response"}
    config = {"scenario": "fig4.8", "plant": {"motor_inertia_kgm2": float(full.inertia),
                                              "motor_damping_nms_per_rad": float(full.damping)}}
    return Identification(kind="motor", names=names, values=values, stderr=stderr, covariance=covariance,
                          units=units, fit=full.fit, settings=settings, overlay=overlay, config=config,
                          warnings=warnings_, fits=(full.fit,))


def identify_motor_torque(record, *, tob_sigma: float | None = None, speed_sigma: float = 0.0, use: int = 1):
    """Eq. 4.10 generalised: T_t and c_t of each requested torque from steady runs, T_b = T_t - c_t w.

    Two rows at one requested torque give Eq. 4.10 exactly; more rows give the least-squares line.

    Parameters
    ----------
    record : xarray.Dataset
        A table with ``command`` (T_c, the requested torque, a fraction: % in the file), ``speed``
        [rad/s] (steady motor speed) and ``tob`` [N m] (torque on bit); rows with the same command form
        a group of at least two different speeds.
    tob_sigma : float, optional
        Standard deviation of each TOB [N m]; with ``speed_sigma`` the weights are the effective
        variances tob_sigma^2 + c_t^2 speed_sigma^2 and the covariance is absolute. Without it, a group
        of three or more rows scales the covariance by its residual scatter, and a pair has no standard
        errors (a warning says so).
    speed_sigma : float
        Standard deviation of each steady speed [rad/s] (only with ``tob_sigma``).
    use : int
        Which group (1-based, in the file's order) gives ``motor_torque_nm`` of the ``fig4.8`` snippet.

    Returns
    -------
    rigdyn.identify.result.Identification
        ``motor_torque_nm[T_c = -6.00 %]`` [N m] and ``motor_damping_nms_per_rad[...]`` [N m s/rad] per group.
    """
    import xarray as xr

    from rigdyn.identify.fit import check_fit, fit_least_squares
    from rigdyn.identify.records import require
    from rigdyn.identify.result import Identification, estimate_warnings

    require(record, {"command": "1", "speed": "rad/s", "tob": "N m"}, minimum=2, time_series=False)
    if tob_sigma is not None and not (math.isfinite(tob_sigma) and tob_sigma > 0):
        raise ConfigError("--tob-sigma", tob_sigma, "a standard deviation > 0 [N m]")
    if not (math.isfinite(speed_sigma) and speed_sigma >= 0):
        raise ConfigError("--speed-sigma", speed_sigma, "a standard deviation >= 0 [rad/s]")
    if speed_sigma > 0 and tob_sigma is None:
        raise ConfigError("--speed-sigma", speed_sigma, "0 unless --tob-sigma is given too")
    name = record.attrs.get("file", "record")
    command, w, tob = (record[c].values for c in ("command", "speed", "tob"))
    keys = list(dict.fromkeys(np.round(command, 12)))
    names, units, values, blocks, fits, warnings_, groups = [], [], [], [], [], [], []
    for key in keys:
        rows = np.flatnonzero(np.round(command, 12) == key)
        label = f"T_c = {100 * key:.2f} %"
        if rows.size < 2 or np.unique(w[rows]).size < 2:
            raise ConfigError(f"{name}: {label}", f"{rows.size} rows at {np.unique(w[rows]).size} speeds",
                              "at least two rows at different steady speeds per requested torque")
        x, y = w[rows], tob[rows]

        def line(speed, torque, damping):
            return torque - damping * speed

        slope = (y[-1] - y[0]) / (x[-1] - x[0])
        p0 = [float(y[0] - slope * x[0]), float(-slope)]
        group_names = (f"motor_torque_nm[{label}]", f"motor_damping_nms_per_rad[{label}]")
        if tob_sigma is None and rows.size == 2:
            fit = fit_least_squares(line, x, y, p0, names=group_names, units=("N m", "N m s/rad"), sigma=1.0,
                                    absolute_sigma=True)
            fit = check_fit(fit, what=f"{label}: Eq. 4.10")
            cov = np.full((2, 2), np.nan)
            group_warnings = [f"{n}: no standard error: two rows determine Eq. 4.10 exactly; give the TOB noise "
                              "(--tob-sigma) or record more rows at this requested torque" for n in group_names]
        else:
            damping = max(p0[1], 0.0)
            for _ in range(3):  # effective variance: the speed noise enters through the slope c_t
                sigma = None if tob_sigma is None else math.sqrt(tob_sigma ** 2 + (damping * speed_sigma) ** 2)
                fit = fit_least_squares(line, x, y, p0, names=group_names, units=("N m", "N m s/rad"), sigma=sigma,
                                        absolute_sigma=tob_sigma is not None)
                damping = fit.values[1]
            fit = check_fit(fit, what=f"{label}: Eq. 4.10")
            cov = fit.covariance
            group_warnings = list(estimate_warnings(group_names, fit.values, fit.stderr))
        names += group_names
        units += ["N m", "N m s/rad"]
        values += list(fit.values)
        blocks.append(cov)
        fits.append(fit)
        warnings_ += group_warnings
        groups.append({"label": label, "rows": [int(r) + 1 for r in rows], "ok": not group_warnings,
                       "motor_torque_nm": float(fit.values[0]), "motor_damping_nms_per_rad": float(fit.values[1])})
    if not 1 <= use <= len(groups):
        raise ConfigError("--use", use, f"a group number 1 to {len(groups)}")
    n = len(values)
    covariance = np.zeros((n, n))
    for i, b in enumerate(blocks):
        covariance[2 * i:2 * i + 2, 2 * i:2 * i + 2] = b
    stderr = np.sqrt(np.diag(covariance))
    group_of_row = np.zeros(w.size, dtype=int)
    for i, g in enumerate(groups):
        group_of_row[np.array(g["rows"]) - 1] = i
    model = np.array([groups[g]["motor_torque_nm"] - groups[g]["motor_damping_nms_per_rad"] * s
                      for g, s in zip(group_of_row, w)])
    overlay = xr.Dataset(
        {"speed": ("row", w, {"units": "rad/s", "long_name": "steady speed"}),
         "measured": ("row", tob, {"units": "N m", "long_name": "measured torque on bit"}),
         "model": ("row", model, {"units": "N m", "long_name": "T_t - c_t w of the row's group"}),
         "residual": ("row", tob - model, {"units": "N m", "long_name": "measured - model"}),
         "row_group": ("row", group_of_row, {"units": "1", "long_name": "index of the row's requested torque"}),
         "group_ok": ("group", [int(g["ok"]) for g in groups], {"units": "1", "long_name": "1: identified"}),
         "group_motor_torque": ("group", [g["motor_torque_nm"] for g in groups],
                                {"units": "N m", "long_name": "T_t (Eq. 4.10)"}),
         "group_damping": ("group", [g["motor_damping_nms_per_rad"] for g in groups],
                           {"units": "N m s/rad", "long_name": "c_t implied by the group"})},
        coords={"row": ("row", record["row"].values, {"units": "1", "long_name": "row of the file"}),
                "group": ("group", [g["label"] for g in groups], {"units": "1", "long_name": "requested torque"})})
    settings = {"tob_sigma_nm": tob_sigma, "speed_sigma_rad_s": speed_sigma, "groups": groups, "use": use,
                "covariance": ("absolute (effective variance tob_sigma^2 + c_t^2 speed_sigma^2)" if tob_sigma is not None
                               else "scaled by the residual scatter (none for a pair)"),
                "method": "T_b = T_t - c_t w per requested torque (Eq. 4.10 for a pair)"}
    config = {"scenario": "fig4.8", "motor_torque_nm": groups[use - 1]["motor_torque_nm"]}
    return Identification(kind="motor-torque", names=tuple(names), values=np.array(values), stderr=stderr,
                          covariance=covariance, units=tuple(units), fit=fits[0], settings=settings, overlay=overlay,
                          config=config, warnings=tuple(warnings_), fits=tuple(fits))
