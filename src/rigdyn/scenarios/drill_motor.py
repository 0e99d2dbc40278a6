"""Tables 4.1 and 4.2: identification of the top motor and gearing (thesis section 4.2).

Table 4.1: Eq. 4.10 on each pair of steady drilling runs at the same requested torque gives the motor
torque T_t. The table is printed rounded (two decimals, one for 20.8), so next to each T_t we report
the rounding envelope: the range of Eq. 4.10 over every input moved by half a unit of its last
printed digit. A thesis value inside that envelope is reproduced as far as the table allows, and the
tolerance of each quantity is that envelope's half-width on the far side.

Table 4.2: c_t = T_t / w(t_f) (Eq. 4.13), the Eq. 4.15 error c_t t_l / (3 J_t) with t_l = 0.7 s, T_t
from the converter estimate (Eq. 4.11) and the averages used in chapter 4. Tolerances again come
from the rounding of the printed inputs plus half a unit of the printed result. A synthetic run-up
(the thesis averages plus seeded noise, marked as synthetic) shows the identification of a user's own
record: the two-point method of Eqs 4.13-4.14 and the full first-order fit.
"""

from __future__ import annotations

import math

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config, FieldError
from rigdyn.drillstring.motor import (LINEAR_PART_S, damping_from_final_speed, damping_from_pair, first_order_response,
                                      fit_run_up, half_step, identify_run_up_two_point, motor_torque_from_estimate,
                                      motor_torque_from_pair, rounding_envelope, two_point_bias)
from rigdyn.drillstring.presets import TABLE_4_1, TABLE_4_2, load_table
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register

THESIS_PAIR_TORQUE_NM = (45.29, 47.52, 45.30, 38.33)  # section 4.2.1, Eq. 4.10 on pairs (1,2) ... (7,8)
THESIS_MEAN_JT = 13.93  # [kg m^2], section 4.2.2
THESIS_MEAN_CT = 11.38  # [N m s/rad], section 4.2.2
ENVELOPE_REASON = ("the far-side half-width of the rounding envelope: every printed input moved by half a unit of "
                   "its last digit")
PRINTED_REASON = ENVELOPE_REASON + ", plus half a unit of the printed result"
MEAN_REASON = "half a unit of the printed mean plus the mean of the inputs' half-steps"


def _var(dims, values, units: str, long_name: str) -> tuple:
    """A Dataset variable with its units and long name."""
    return (dims, values, {"units": units, "long_name": long_name})


def _tolerance(nominal: float, envelope: tuple[float, float], printed: str | None = None) -> float:
    spread = max(envelope[1] - nominal, nominal - envelope[0])
    return spread + (half_step(printed) if printed is not None else 0.0)


def _error_explanation(thesis: float, error: float, damping: float, inertia: float, linear_part: float) -> str:
    """Why an Eq. 4.15 error of Table 4.2 differs from the printed one, from the row's own numbers."""
    decimals = 2
    if math.floor(error * 10**decimals) / 10**decimals == thesis:
        return (f"a thesis rounding: Eq. 4.15 on the printed c_t and J_t gives {error:.4f} %, which the thesis "
                f"truncates to {thesis} instead of rounding")
    implied = 100 * damping * linear_part / (3 * thesis)
    return (f"a thesis inconsistency within the row: the printed {thesis} % implies J_t = {implied:.2f} kg m^2 by "
            f"Eq. 4.15, not the printed {inertia} kg m^2")


def _motor_table(name: str, columns: tuple[str, ...], rows: int | None = None) -> str:
    """``name`` if it is a CSV stem in rigdyn/data with these numeric columns (and row count)."""
    shape = f"the stem of a CSV file in rigdyn/data with the numeric columns {', '.join(columns)}"
    shape += f" and {rows} rows" if rows else ""
    try:
        table = load_table(name)
    except (OSError, ValueError):  # no such file (ConfigError), or a name no file can have
        raise FieldError((), name, shape) from None
    if any(not isinstance(table.columns.get(c), np.ndarray) for c in columns) or (rows and len(table) != rows):
        raise FieldError((), name, shape)
    return name


class MotorPairsConfig(Config):
    """Table 4.1 has no settings beyond the data file."""

    table: str = TABLE_4_1  # CSV stem in rigdyn/data of the Table 4.1 steady drilling runs

    @pydantic.field_validator("table")
    @classmethod
    def _pairs_table(cls, name: str) -> str:
        return _motor_table(name, ("speed_rad_s", "tob_nm", "t_hat_percent"), rows=2 * len(THESIS_PAIR_TORQUE_NM))


@register
class MotorTorquePairs:
    id = "table4.1"
    title = "Table 4.1 / Eq. 4.10: motor torque from pairs of steady drilling runs"
    Config = MotorPairsConfig

    def quick_config(self) -> MotorPairsConfig:
        return MotorPairsConfig()

    def run(self, config: MotorPairsConfig, *, workers: int) -> xr.Dataset:
        t = load_table(config.table)
        w, tob = t["speed_rad_s"], t["tob_nm"]
        nominal, low, high, damping, tol = [], [], [], [], []
        for i in range(0, len(t), 2):
            values = [w[i], tob[i], w[i + 1], tob[i + 1]]
            steps = [half_step(t.text[c][j]) for c, j in
                     (("speed_rad_s", i), ("tob_nm", i), ("speed_rad_s", i + 1), ("tob_nm", i + 1))]
            value = float(motor_torque_from_pair(*values))
            env = rounding_envelope(motor_torque_from_pair, values, steps)
            nominal.append(value)
            low.append(env[0])
            high.append(env[1])
            damping.append(float(damping_from_pair(*values)))
            tol.append(_tolerance(value, env))
        estimate = motor_torque_from_estimate(t["t_hat_percent"]).reshape(-1, 2).mean(axis=1)
        pair = [f"{i + 1},{i + 2}" for i in range(0, len(t), 2)]
        ds = xr.Dataset(
            {
                "motor_torque": _var("pair", nominal, "N m", "T_t by Eq. 4.10 on the printed table"),
                "motor_torque_low": _var("pair", low, "N m", "rounding envelope of Eq. 4.10, low"),
                "motor_torque_high": _var("pair", high, "N m", "rounding envelope of Eq. 4.10, high"),
                "tolerance": _var("pair", tol, "N m", "far-side half-width of the envelope"),
                "implied_damping": _var("pair", damping, "N m s/rad", "c_t = (T_b2 - T_b1) / (w_1 - w_2) of the pair"),
                "motor_torque_from_estimate": _var("pair", estimate, "N m", "mean of Eq. 4.11 on the pair's T_hat"),
                "thesis_motor_torque": _var("pair", list(THESIS_PAIR_TORQUE_NM), "N m", "T_t printed in section 4.2.1"),
            },
            coords={"pair": _var("pair", pair, "1", "rows of Table 4.1")},
        )
        ds.attrs.update(provenance(config))
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        out = {}
        for i in range(ds.sizes["pair"]):
            thesis = float(ds["thesis_motor_torque"][i])
            low, high = float(ds["motor_torque_low"][i]), float(ds["motor_torque_high"][i])
            out[f"motor_torque_pair{i + 1}_nm"] = Quantity(thesis, float(ds["motor_torque"][i]), "N m",
                                                           float(ds["tolerance"][i]), basis="derived",
                                                           tolerance_reason=ENVELOPE_REASON)
            out[f"motor_torque_pair{i + 1}_envelope_low_nm"] = Quantity(
                None, low, "N m", None, ok=bool(low <= thesis <= high),
                claim=f"the thesis' {thesis} N m lies in the rounding envelope [low, high] of the printed table")
            out[f"motor_torque_pair{i + 1}_envelope_high_nm"] = Quantity(
                None, high, "N m", None, ok=bool(low <= thesis <= high),
                claim=f"the thesis' {thesis} N m lies in the rounding envelope [low, high] of the printed table")
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        setup = setup_of(self, ds)
        fig = Figure(figsize=(5, 3.4))
        ax = fig.subplots()
        x = np.arange(ds.sizes["pair"])
        nominal = ds["motor_torque"].values
        err = np.vstack([nominal - ds["motor_torque_low"].values, ds["motor_torque_high"].values - nominal])
        source = f"table {setup.config.table}" if "table" in setup.changes else "printed table"
        ax.errorbar(x, nominal, yerr=err, fmt="o", capsize=4, label=f"Eq. 4.10, {source} (rounding envelope)")
        if setup.thesis:
            ax.plot(x, ds["thesis_motor_torque"].values, "rx", ms=8, label="thesis")
        ax.set_xticks(x, [f"pair {p}" for p in ds["pair"].values])
        ax.set_xlabel("pair of steady runs (table rows) [1]")
        ax.set_ylabel(r"$T_t$ [N m]")
        ax.set_title(setup.title("Table 4.1", "motor torque from pairs of steady runs"), fontsize=9)
        ax.legend(fontsize=7, frameon=False)
        fig.tight_layout()
        return fig


class MotorRunUpConfig(Config):
    """Table 4.2 and a synthetic run-up record (SI)."""

    table: str = TABLE_4_2  # CSV stem in rigdyn/data of the Table 4.2 run-ups
    linear_part_s: pydantic.PositiveFloat = LINEAR_PART_S  # t_l of Eq. 4.14: run-up start fitted by a line
    synthetic_duration_s: pydantic.PositiveFloat = 12.0  # length of the synthetic run-up record
    synthetic_step_s: pydantic.PositiveFloat = 0.01  # sampling step of the synthetic run-up record
    synthetic_noise_rad_s: float = pydantic.Field(0.01, ge=0.0)  # standard deviation of the synthetic speed's noise
    synthetic_torque_nm: pydantic.PositiveFloat = 28.414  # constant motor torque T_t of the synthetic run-up
    seed: int = 42  # seed of the synthetic record's noise

    @pydantic.field_validator("table")
    @classmethod
    def _run_up_table(cls, name: str) -> str:
        return _motor_table(name, ("tt_nm", "final_speed_rad_s", "ct_hat_nms_per_rad", "jt_hat_kgm2", "t_hat_percent",
                                   "error_percent"))

    @pydantic.model_validator(mode="after")
    def _enough_samples(self):
        # the two-point identification fits a line to the samples in [0, linear_part_s] (>= 3) and
        # averages the last tenth of the record (>= 2 samples), of at least 8 samples
        duration, step, linear = self.synthetic_duration_s, self.synthetic_step_s, self.linear_part_s
        self.require(linear < duration, {"linear_part_s": f"a time < synthetic_duration_s = {duration} [s]",
                                         "synthetic_duration_s": f"a duration > linear_part_s = {linear} [s]"})
        self.require(duration / step <= 1e7, {  # the record is held in memory, several arrays of it
            "synthetic_step_s": f"a step >= synthetic_duration_s / 1e7 = {duration / 1e7:g} [s] (10^7 samples)",
            "synthetic_duration_s": f"a duration <= 1e7 synthetic_step_s = {step * 1e7:g} [s] (10^7 samples)"})
        last = round(duration / step)  # index of the last sample k, at t = k step, as the run makes them
        k = min(last, math.floor(linear / step))
        for _ in range(2):  # the division rounds: settle k on the run's own comparison k step <= t_l
            k += k < last and (k + 1) * step <= linear
            k -= k >= 0 and k * step > linear
        early = k + 1  # samples with t <= linear_part_s
        threshold = (1 - 0.1) * (last * step)
        k = min(last, math.ceil(threshold / step))
        for _ in range(2):
            k -= k > 0 and (k - 1) * step >= threshold
            k += k <= last and k * step < threshold
        late = last - k + 1  # samples with t >= 90 % of the record
        where = (f"3 samples in linear_part_s = {linear} s and 2 in the last tenth of synthetic_duration_s = "
                 f"{duration} s")
        self.require(last >= 7 and early >= 3 and late >= 2, {
            "synthetic_step_s": f"a step small enough for {where}",
            "synthetic_duration_s": f"a duration long enough for 2 samples of synthetic_step_s = {step} s in its "
                                    "last tenth",
            "linear_part_s": f"a time long enough for 3 samples of synthetic_step_s = {step} s"})
        return self


@register
class MotorRunUp:
    id = "table4.2"
    title = "Table 4.2 / Eqs 4.13-4.15: motor inertia and damping from run-up tests"
    Config = MotorRunUpConfig

    def quick_config(self) -> MotorRunUpConfig:
        return MotorRunUpConfig()

    def run(self, config: MotorRunUpConfig, *, workers: int) -> xr.Dataset:
        t = load_table(config.table)
        n = len(t)
        ct = damping_from_final_speed(t["tt_nm"], t["final_speed_rad_s"])
        err = 100 * two_point_bias(t["ct_hat_nms_per_rad"], t["jt_hat_kgm2"], config.linear_part_s)
        tt = motor_torque_from_estimate(t["t_hat_percent"])
        tol_ct, tol_err, tol_tt = [], [], []
        for i in range(n):
            v = [t["tt_nm"][i], t["final_speed_rad_s"][i]]
            h = [half_step(t.text["tt_nm"][i]), half_step(t.text["final_speed_rad_s"][i])]
            env = rounding_envelope(lambda a, b: a / b, v, h)
            tol_ct.append(_tolerance(ct[i], env, t.text["ct_hat_nms_per_rad"][i]))
            v = [t["ct_hat_nms_per_rad"][i], t["jt_hat_kgm2"][i]]
            h = [half_step(t.text["ct_hat_nms_per_rad"][i]), half_step(t.text["jt_hat_kgm2"][i])]
            env = rounding_envelope(lambda c, j: 100 * c * config.linear_part_s / (3 * j), v, h)
            tol_err.append(_tolerance(err[i], env, t.text["error_percent"][i]))
            env = rounding_envelope(motor_torque_from_estimate, [t["t_hat_percent"][i]],
                                    [half_step(t.text["t_hat_percent"][i])])
            tol_tt.append(_tolerance(tt[i], env, t.text["tt_nm"][i]))
        # synthetic run-up: the thesis averages, seeded noise (clearly not a measurement)
        n_samples = int(round(config.synthetic_duration_s / config.synthetic_step_s)) + 1
        time = np.arange(n_samples) * config.synthetic_step_s
        clean = first_order_response(time, config.synthetic_torque_nm, THESIS_MEAN_JT, THESIS_MEAN_CT)
        noisy = clean + np.random.default_rng(config.seed).normal(0.0, config.synthetic_noise_rad_s, time.size)
        two_point = identify_run_up_two_point(time, noisy, config.synthetic_torque_nm, linear_part=config.linear_part_s)
        full = fit_run_up(time, noisy, config.synthetic_torque_nm)
        row = {"units": "1", "long_name": "row of Table 4.2"}
        ds = xr.Dataset(
            {
                "damping": _var("row", ct, "N m s/rad", "c_t = T_t / w(t_f) (Eq. 4.13)"),
                "damping_tolerance": _var("row", tol_ct, "N m s/rad", "rounding tolerance of c_t"),
                "thesis_damping": _var("row", t["ct_hat_nms_per_rad"], "N m s/rad", "c_t printed"),
                "error": _var("row", err, "%", "c_t t_l / (3 J_t) (Eq. 4.15) from the printed c_t, J_t"),
                "error_tolerance": _var("row", tol_err, "%", "rounding tolerance of the error"),
                "thesis_error": _var("row", t["error_percent"], "%", "error printed"),
                "motor_torque": _var("row", tt, "N m", "T_t from T_hat by Eq. 4.11"),
                "motor_torque_tolerance": _var("row", tol_tt, "N m", "rounding tolerance of T_t"),
                "thesis_motor_torque": _var("row", t["tt_nm"], "N m", "T_t printed"),
                "inertia": _var("row", t["jt_hat_kgm2"], "kg m^2", "J_t printed (Eq. 4.14)"),
                "synthetic_speed": _var("synthetic_time", noisy, "rad/s",
                                        "SYNTHETIC run-up: thesis means J_t, c_t plus noise"),
                "synthetic_estimates": (("method", "estimate"),
                                        [[two_point.inertia, two_point.inertia_stderr, two_point.damping,
                                          two_point.damping_stderr],
                                         [full.inertia, full.inertia_stderr, full.damping, full.damping_stderr]],
                                        {"units": "kg m^2 (J_t), N m s/rad (c_t)",
                                         "long_name": "identified from the synthetic run-up"}),
            },
            coords={"row": ("row", np.arange(1, n + 1), row),
                    "synthetic_time": _var("synthetic_time", time, "s", "time of the synthetic run-up"),
                    "method": _var("method", ["two-point (Eqs 4.13-4.14)", "first-order fit"], "1",
                                   "identification method"),
                    "estimate": _var("estimate", ["J_t", "J_t stderr", "c_t", "c_t stderr"], "1", "estimate")},
        )
        ds.attrs.update(provenance(config, seed=config.seed))
        ds.attrs["synthetic_truth"] = f"J_t = {THESIS_MEAN_JT} kg m^2, c_t = {THESIS_MEAN_CT} N m s/rad"
        ds.attrs["two_point_bias_percent"] = 100 * two_point.bias
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        out = {}
        linear_part = self._linear_part(ds)
        for i, r in enumerate(ds["row"].values):
            out[f"ct_row{r}_nms_per_rad"] = Quantity(float(ds["thesis_damping"][i]), float(ds["damping"][i]),
                                                      "N m s/rad", float(ds["damping_tolerance"][i]), basis="derived",
                                                      tolerance_reason=PRINTED_REASON)
            thesis_error, error, tolerance = (float(ds[name][i]) for name in ("thesis_error", "error", "error_tolerance"))
            why = None if abs(error - thesis_error) <= tolerance else _error_explanation(
                thesis_error, error, float(ds["thesis_damping"][i]), float(ds["inertia"][i]), linear_part)
            out[f"error_row{r}_percent"] = Quantity(thesis_error, error, "%", tolerance, basis="derived",
                                                    tolerance_reason=PRINTED_REASON, explanation=why)
            out[f"motor_torque_row{r}_nm"] = Quantity(float(ds["thesis_motor_torque"][i]), float(ds["motor_torque"][i]),
                                                      "N m", float(ds["motor_torque_tolerance"][i]), basis="derived",
                                                      tolerance_reason=PRINTED_REASON)
        out["mean_jt_kgm2"] = Quantity(THESIS_MEAN_JT, float(ds["inertia"].mean()), "kg m^2", 0.005 + 0.0005,
                                       basis="derived", tolerance_reason=MEAN_REASON)
        mean_ct, tolerance = float(ds["damping"].mean()), 0.005 + float(ds["damping_tolerance"].mean())
        why = None if abs(mean_ct - THESIS_MEAN_CT) <= tolerance else (
            f"a thesis inconsistency: the mean of the table's c_t (Eq. 4.13 on each row) is {mean_ct:.3f} and that of "
            f"its printed c_t {float(ds['thesis_damping'].mean()):.3f}; the printed {THESIS_MEAN_CT} is not the mean of "
            "the printed rows")
        out["mean_ct_nms_per_rad"] = Quantity(THESIS_MEAN_CT, mean_ct, "N m s/rad", tolerance, basis="derived",
                                              tolerance_reason=MEAN_REASON, explanation=why)
        est = ds["synthetic_estimates"].values
        two_point, full = est[0], est[1]
        for name, (value, stderr, truth, unit) in {
            "synthetic_first_order_fit_jt_kgm2": (full[0], full[1], THESIS_MEAN_JT, "kg m^2"),
            "synthetic_first_order_fit_ct_nms_per_rad": (full[2], full[3], THESIS_MEAN_CT, "N m s/rad"),
            "synthetic_two_point_ct_nms_per_rad": (two_point[2], two_point[3], THESIS_MEAN_CT, "N m s/rad"),
        }.items():
            out[name] = Quantity(None, value, unit, None, ok=bool(abs(value - truth) <= 3 * stderr),
                                 claim=f"recovers the synthetic value {truth} within 3 standard errors ({stderr:.3g})")
        bias = 100 * (two_point[0] / THESIS_MEAN_JT - 1)
        predicted = 100 * float(two_point_bias(THESIS_MEAN_CT, THESIS_MEAN_JT, self._linear_part(ds)))
        out["synthetic_two_point_jt_bias_percent"] = Quantity(
            None, bias, "%", None, ok=bool(bias > 0),
            claim=f"J_t from the initial slope (Eq. 4.14) is biased high as the damping is neglected; Eq. 4.15 "
                  f"puts the error at {predicted:.2f} %")
        return out

    @staticmethod
    def _config(ds: xr.Dataset) -> MotorRunUpConfig:
        return MotorRunUpConfig.model_validate_json(ds.attrs["config"])

    def _linear_part(self, ds: xr.Dataset) -> float:
        return self._config(ds).linear_part_s

    def plot(self, ds: xr.Dataset) -> Figure:
        setup = setup_of(self, ds)
        config = setup.config
        fig = Figure(figsize=(9, 3.8))
        left, right = fig.subplots(1, 2)
        rows = ds["row"].values
        if setup.thesis:
            left.plot(rows, ds["thesis_error"], "rx", ms=8, label="thesis")
        left.errorbar(rows, ds["error"], yerr=ds["error_tolerance"], fmt="o", capsize=3, label="Eq. 4.15")
        left.set(xlabel="row of the run-up table [1]", ylabel="error of $J_t$ [%]")
        left.set_title(f"two-point error of $J_t$, $t_l$ = {config.linear_part_s:g} s", fontsize=9)
        left.legend(fontsize=7, frameon=False)
        t = ds["synthetic_time"].values
        right.plot(t, ds["synthetic_speed"], ".", ms=1.5, color="0.5", label="synthetic record")
        est = ds["synthetic_estimates"].values
        torque = config.synthetic_torque_nm
        right.set_title(f"synthetic run-up: $T_t$ = {torque:g} N m, noise {config.synthetic_noise_rad_s:g} rad/s",
                        fontsize=9)
        what = "motor inertia and damping from run-up tests" + (f" (table {config.table})" if "table" in setup.changes
                                                                else "")
        fig.suptitle(setup.title("Table 4.2", what), fontsize=10)
        for m, label in enumerate(ds["method"].values):
            right.plot(t, first_order_response(t, torque, est[m, 0], est[m, 2]), lw=1.0, label=label)
        right.set(xlabel="t [s]", ylabel=r"$\dot\theta_t$ [rad/s]")
        right.legend(fontsize=7, frameon=False)
        fig.tight_layout()
        return fig
