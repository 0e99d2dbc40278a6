"""Fig. 3.18 / 3.19: the bit-rock torque curves and equivalent friction coefficients of Table 3.3.

The law of Eq. 3.1 with the Table 3.3 parameters, read with the bit speed in rpm (the reading in
which the curves fall at low speed, pass a minimum and rise again, as Fig. 3.18 shows; chapter 4
reads the same numbers in rad/s, see ``docs/readings.md``). Checks: the closed form against
adaptive quadrature of Eq. A.1 and its continuity at 0+. Beyond the figure, the law is fitted to the
raw Tables 3.1 and 3.2 (one fit per WOB level, with standard errors), as a user would fit their own.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure
from scipy.optimize import minimize_scalar

from rigdyn.config import Config
from rigdyn.drillstring.presets import PDC_3_875_RADIUS, TABLE_3_1, TABLE_3_2, load_table, table_3_3_laws
from rigdyn.drillstring.torque import (SERIES_THRESHOLD, TorqueLaw, breakaway_torque, equivalent_friction,
                                       fit_torque_law_by_wob, slip_torque,
                                       slip_torque_quadrature)
from rigdyn.scenarios.base import Quantity, provenance
from rigdyn.scenarios.registry import register

RPM = math.pi / 30.0  # rad/s per rpm
_PARAMS = ("lambda_s", "lambda_k", "lambda_d", "lambda_str")


class TorqueLawConfig(Config):
    """Fig. 3.18 / 3.19 setup (speeds in rpm at this edge only)."""

    speed_max_rpm: pydantic.PositiveFloat = 60.0  # largest bit speed of the curves
    n_speeds: int = pydantic.Field(601, ge=11)  # bit speeds of the curves, from 0 to speed_max_rpm
    speed_unit: Literal["rpm", "rad/s"] = "rpm"  # bit-speed unit the Table 3.3 parameters are read in
    zero_rows: Literal["kinetic", "literal"] = "kinetic"  # zero rows 0.94, 0.85 kN: kinetic friction or printed zeros
    bit_radius_m: pydantic.PositiveFloat = PDC_3_875_RADIUS  # bit radius R of Eq. A.1 (3 7/8 in PDC bit)
    quadrature_speeds: int = pydantic.Field(40, ge=2)  # speeds checking the closed form against quadrature
    fit_raw_tables: bool = True  # also fit the law to the raw Tables 3.1 and 3.2, one fit per WOB level


def _minimum(law, w_max: float) -> tuple[float, float]:
    """Speed [rad/s] and value [N m] of the smallest T_dr on (0, w_max] (grid, then Brent)."""
    w = np.linspace(1e-6, w_max, 4001)
    i = int(np.argmin(slip_torque(w, law)))
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    if i in (0, w.size - 1) or lo == hi:
        return float(w[i]), float(slip_torque(w[i], law))
    found = minimize_scalar(lambda v: float(slip_torque(v, law)), bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-10})
    return float(found.x), float(found.fun)


def _continuity(law) -> float:
    """Largest jump [N m]: T_dr(1e-12 rad/s) against T_cf, and across the series/closed-form switch."""
    jumps = [abs(float(slip_torque(1e-12, law)) - breakaway_torque(law))]
    if law.lambda_d > 0:
        w_switch = SERIES_THRESHOLD / (law.lambda_d * law.speed_scale)
        below, above = (float(slip_torque(w_switch * (1 + s * 1e-13), law)) for s in (-1, 1))
        jumps.append(abs(above - below))
    return max(jumps)


def _raw_fits(config: TorqueLawConfig) -> dict[str, np.ndarray | list[str]]:
    """One Eq. 3.1 fit per WOB level of Tables 3.1 and 3.2 (law read in rpm), and whether each is identified:
    a fit with a lambda on its bound, undetermined or with a standard error above 100 % is not a result."""
    from rigdyn.identify.result import estimate_warnings

    labels, wobs, values, errors, rms, counts, identified, reasons = [], [], [], [], [], [], [], []
    for name, short in ((TABLE_3_1, "table3.1"), (TABLE_3_2, "table3.2")):
        t = load_table(name)
        fits = fit_torque_law_by_wob(t["bit_speed_rpm"] * RPM, t["tob_nm"], 1000.0 * t["wob_kn"],
                                     law_speed_unit="rpm")
        for fit in fits:
            bounds = (np.zeros(len(fit.fit.names)), np.full(len(fit.fit.names), np.inf))
            why = estimate_warnings(fit.fit.names, fit.fit.values, fit.fit.stderr, bounds)
            if not fit.fit.success:
                why = (f"the fit did not converge ({fit.fit.message})",) + why
            identified.append(not why)
            reasons.append("; ".join(why))
            labels.append(f"{short} {fit.law.wob / 1000:.2f} kN")
            wobs.append(fit.law.wob)
            law = fit.law
            values.append([law.lambda_s, law.lambda_k, law.lambda_d, law.lambda_str])
            errors.append([fit.fit.error(n) if n in fit.fit.names else np.nan for n in _PARAMS])
            rms.append(fit.rms_nm)
            counts.append(fit.fit.residuals.size)
    return {"labels": labels, "wob": np.array(wobs), "values": np.array(values), "errors": np.array(errors),
            "rms": np.array(rms), "counts": np.array(counts), "identified": np.array(identified, dtype=int),
            "reasons": reasons}


@register
class TorqueLawCurves:
    id = "fig3.18"
    title = "Fig. 3.18/3.19: bit-rock torque curves and equivalent friction (Table 3.3, rpm reading)"
    Config = TorqueLawConfig

    def quick_config(self) -> TorqueLawConfig:
        return TorqueLawConfig(n_speeds=121, quadrature_speeds=8, fit_raw_tables=False)

    def run(self, config: TorqueLawConfig, *, workers: int) -> xr.Dataset:
        laws = table_3_3_laws(config.speed_unit, config.zero_rows)
        speed = np.linspace(0.0, config.speed_max_rpm * RPM, config.n_speeds)
        torque = np.array([slip_torque(speed, law) for law in laws])
        mu = np.array([equivalent_friction(speed, law, config.bit_radius_m) for law in laws])
        check = np.linspace(0.0, config.speed_max_rpm * RPM, config.quadrature_speeds)
        quad_error = np.array([max(abs(float(slip_torque(w, law)) - slip_torque_quadrature(w, law, config.bit_radius_m))
                                   for w in check) for law in laws])
        continuity = np.array([_continuity(law) for law in laws])
        minima = [_minimum(law, config.speed_max_rpm * RPM) for law in laws]
        wob = np.array([law.wob for law in laws])
        ds = xr.Dataset(
            {
                "torque": (("wob", "speed"), torque, {"units": "N m", "long_name": "slip torque T_dr (Eq. 3.1)"}),
                "friction_coefficient": (("wob", "speed"), mu,
                                         {"units": "1",
                                          "long_name": "equivalent friction coefficient 3 T / (2 R W_b)"}),
                "breakaway_torque": ("wob", [breakaway_torque(law) for law in laws],
                                     {"units": "N m", "long_name": "break-away torque T_cf (Eq. 4.6)"}),
                "quadrature_error": ("wob", quad_error,
                                     {"units": "N m", "long_name": "max |closed form - quadrature of Eq. A.1|"}),
                "continuity_error": ("wob", continuity,
                                     {"units": "N m",
                                      "long_name": "largest jump: T_dr(0+) - T_cf and across the series switch"}),
                "min_torque": ("wob", [m[1] for m in minima],
                               {"units": "N m", "long_name": "smallest T_dr in the range"}),
                "min_torque_speed": ("wob", [m[0] for m in minima],
                                     {"units": "rad/s", "long_name": "bit speed of the smallest T_dr"}),
            },
            coords={"wob": ("wob", wob, {"units": "N", "long_name": "weight on bit W_b (Table 3.3 row)"}),
                    "speed": ("speed", speed, {"units": "rad/s", "long_name": "bit speed"})},
        )
        if config.fit_raw_tables:
            fits = _raw_fits(config)
            ds = ds.assign_coords(
                fit=("fit", fits["labels"], {"units": "1", "long_name": "raw table and WOB level fitted"}),
                fit_parameter=("fit_parameter", list(_PARAMS), {"units": "1", "long_name": "fitted lambda"}))
            ds["fit_wob"] = ("fit", fits["wob"], {"units": "N", "long_name": "mean WOB of the level"})
            units = "lambda_s, lambda_k [m]; lambda_d [1/rpm]; lambda_str [m/rpm]"
            ds["fit_value"] = (("fit", "fit_parameter"), fits["values"], {"units": units, "long_name": "fitted lambda"})
            ds["fit_stderr"] = (("fit", "fit_parameter"), fits["errors"],
                                {"units": units, "long_name": "standard error (NaN: not fitted)"})
            ds["fit_rms"] = ("fit", fits["rms"], {"units": "N m", "long_name": "rms residual of the fit"})
            ds["fit_rows"] = ("fit", fits["counts"], {"units": "1", "long_name": "table rows in the fit"})
            ds["fit_identified"] = ("fit", fits["identified"],
                                    {"units": "1", "long_name": "1: every lambda identified; 0: not identified "
                                                                "(on a bound, undetermined or standard error > 100 %)"})
            ds["fit_warning"] = ("fit", fits["reasons"], {"units": "1", "long_name": "why a fit is not identified"})
        ds.attrs.update(provenance(config))
        ds.attrs["speed_unit_of_parameters"] = config.speed_unit
        ds.attrs["bit_radius_m"] = config.bit_radius_m
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        row = ds.sel(wob=2190.0)
        v_min = float(row["min_torque_speed"]) / RPM
        t_min = float(row["min_torque"])
        t60 = float(row["torque"].interp(speed=60 * RPM)) if float(ds["speed"].max()) >= 60 * RPM - 1e-9 else math.nan
        t_cf = float(row["breakaway_torque"])
        quad, cont = float(ds["quadrature_error"].max()), float(ds["continuity_error"].max())
        unit = ds.attrs["speed_unit_of_parameters"]
        decaying = ds["min_torque_speed"] / RPM
        interior = decaying[(decaying > 0.01) & (decaying < float(ds["speed"].max()) / RPM - 0.01)]
        return {
            "min_torque_nm": Quantity(None, t_min, "N m", None, ok=bool(t_min < t_cf and t60 > t_min),
                                      claim=f"2.19 kN curve ({unit} reading) falls from T_cf = {t_cf:.3f} N m to a "
                                            "minimum and rises again (Fig. 3.18)"),
            "min_torque_speed_rpm": Quantity(None, v_min, "rpm", None, ok=bool(12.0 <= v_min <= 29.0),
                                             claim="the minimum lies between 12 and 29 rpm (spec)"),
            "torque_at_60rpm_nm": Quantity(None, t60, "N m", None, ok=bool(t60 > t_min),
                                           claim="at 60 rpm the torque has risen above its minimum"),
            "minimum_speed_range_rpm": Quantity(None, float(interior.max() - interior.min())
                                                if interior.size else math.nan,
                                                "rpm", None, ok=bool(interior.size and interior.min() >= 12.0
                                                                     and interior.max() <= 29.0),
                                                claim="every decaying row has its minimum in 12-29 rpm; reproduced: "
                                                      "the spread of those minima"),
            "quadrature_max_error_nm": Quantity(None, quad, "N m", None, ok=bool(quad < 1e-8),
                                                claim="closed form = quadrature of Eq. A.1 to 1e-8 N m"),
            "continuity_at_zero_nm": Quantity(None, cont, "N m", None, ok=bool(cont < 1e-8),
                                              claim="T_dr(0+) = T_cf to 1e-8 N m (series near 0)"),
        }

    def plot(self, ds: xr.Dataset) -> Figure:
        from rigdyn.plots.drillstring import measured_points, torque_curves

        panels = 3 if "fit" in ds.coords else 2
        fig = Figure(figsize=(4.2 * panels, 3.6))
        axes = fig.subplots(1, panels)
        unit = ds.attrs["speed_unit_of_parameters"]
        torque_curves(axes[0], ds["speed"].values, ds["wob"].values, ds["torque"].values)
        axes[0].set_title(f"Fig. 3.18: T_dr, Table 3.3 ({unit} reading)", fontsize=9)
        torque_curves(axes[1], ds["speed"].values, ds["wob"].values, ds["friction_coefficient"].values,
                      ylabel=r"$\mu$ [1]")
        axes[1].set_title("Fig. 3.19: equivalent friction coefficient", fontsize=9)
        if panels == 3:
            for name, label in ((TABLE_3_1, "Table 3.1 (2 3/4in PDC)"), (TABLE_3_2, "Table 3.2 (roller cone)")):
                t = load_table(name)
                measured_points(axes[2], t["bit_speed_rpm"] * RPM, t["tob_nm"], label=label,
                                marker="o" if name == TABLE_3_1 else "s")
            speed = np.linspace(0.0, 220 * RPM, 400)
            identified = ds["fit_identified"].values if "fit_identified" in ds else np.ones(ds.sizes["fit"], int)
            for i, (label, wob, values) in enumerate(zip(ds["fit"].values, ds["fit_wob"].values,
                                                         ds["fit_value"].values)):
                law = TorqueLaw(float(wob), *map(float, values), speed_unit="rpm")
                ok = bool(identified[i])
                axes[2].plot(speed / RPM, slip_torque(speed, law), "-" if ok else "--", lw=0.9 if ok else 0.7,
                             color=f"C{i + 2}", label=f"fit {label}" + ("" if ok else " (not identified)"))
            top = max(float(np.max(load_table(n)["tob_nm"])) for n in (TABLE_3_1, TABLE_3_2))
            axes[2].set_ylim(0.0, 1.25 * top)  # the measured range: a curve that is not identified may leave it
            axes[2].set(xlabel=r"$\dot\theta_b$ [rpm]", ylabel="TOB [N m]")
            axes[2].set_title("Eq. 3.1 fitted per WOB level to the raw tables (dashed: not identified)", fontsize=9)
            axes[2].legend(fontsize=5.5, frameon=False, ncol=2)
        fig.tight_layout()
        return fig
