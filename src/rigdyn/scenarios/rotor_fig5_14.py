"""Thesis Fig. 5.14 and Table 5.3: sweeps of the rotor with a snubber ring and their response windows.

``table5.3`` sweeps the spin speed up and down (about 70-90 rad/s, 0.01 rad/s where the windows are)
with continuation, 300 transient and 100 sampled periods per step (thesis section 5.6), classifies every
step and compares the window ends of the upward sweep with the thesis' numerical column. ``fig5.14``
draws the upward bifurcation diagram with the orbits (in the clearance circle) and time histories at the
speeds of the thesis' panels. Both run on the compiled event-accurate integrator.
"""

from __future__ import annotations

import math
from typing import Literal

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr

from rigdyn.analysis.bifurcation import (Observables, ResponseKind, SweepOptions, SweepResult, Window,
                                         response_label, response_windows, sweep, sweep_up_down)
from rigdyn.config import Config, FieldError
from rigdyn.core.system import Variable
from rigdyn.integrate.solve import solve
from rigdyn.plots import rotor as rplot
from rigdyn.core.system import Params
from rigdyn.rotor import contact_observables, jeffcott_rotor, linear_steady_state, table_5_3_windows
from rigdyn.rotor.model import SEPARATION_RULES
from rigdyn.rotor.twin import ROTOR_TWIN
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.rotor_common import EXPERIMENTS, RULES, RotorScenarioConfig, grazing_speed, rig_differences
from rigdyn.scenarios.registry import register

VELOCITY_SCALE_OMEGA = 80.0  # [rad/s]: velocities are compared in units of gamma * 80 rad/s
THESIS_DIGIT = 0.005  # half a unit of the last digit of Table 5.3 [rad/s]
WINDOW_REASON = "the sweep step at that speed (a window end is resolved to a step) plus half the printed last digit"
OBSERVABLES = Observables(contact_observables, (
    Variable("contact_force", "N", "normal contact force <F_s, N>"),
    Variable("support_deflection", "m", "snubber ring support deflection |s|"),
))
UPWARD_SEQUENCE = ("no impact", "period-3 impacting", "period-2 impacting", "period-1 impacting")


class SweepSettings(Config):
    """Integration, sampling and classification of each sweep step (thesis section 5.6 defaults)."""

    transient_periods: int = pydantic.Field(300, ge=0)  # forcing periods integrated before sampling
    sampling_periods: int = pydantic.Field(100, ge=2)  # forcing periods sampled, one stroboscopic sample each
    max_period: int = pydantic.Field(24, ge=1)  # largest period looked for [forcing periods]
    rtol: float = pydantic.Field(1e-8, gt=0, lt=1)  # relative tolerance of the integrator [1]
    atol: float = pydantic.Field(1e-10, gt=0)  # absolute tolerance of the integrator, in each state's unit (m, m/s, s)
    max_step: float | None = pydantic.Field(None, gt=0)  # largest integration step [s] ("none": no bound)
    event_tol: float = pydantic.Field(1e-12, gt=0)  # tolerance of the located event times [s]
    classify_atol: float = pydantic.Field(1e-6, gt=0)  # periodicity tolerance, states in gamma, gamma 80 rad/s [1]
    points_per_period: int = pydantic.Field(256, ge=1)  # dense grid for the peak force: ~20 points per contact
    lyapunov_periods: int = pydantic.Field(100, ge=0)  # map iterates for the Lyapunov exponent (0: off)
    lyapunov_threshold: float = pydantic.Field(0.01, gt=0)  # exponent per iterate: quasi-periodic below, chaotic above
    # Early end of the transient of a step that has settled on a cycle (SweepOptions.settle_atol; None:
    # never). 1e-8 in the classified units (gamma, gamma 80 rad/s) is 1 % of classify_atol and still
    # above the integration's noise floor on a settled orbit (~1e-10 at rtol 1e-8, atol 1e-10).
    settle_atol: float | None = pydantic.Field(1e-8, gt=0)  # tolerance for ending a settled transient early [1]
    # Lyapunov exponents from the two-copy System of rigdyn.rotor.twin (one compiled call per step, at the
    # sweep's tolerances) instead of two solves per iterate at rtol 1e-11 ("benettin").
    lyapunov_method: Literal["twin", "benettin"] = "twin"  # Lyapunov exponent estimator: two-copy system, or Benettin

    @pydantic.model_validator(mode="after")
    def _enough_samples(self):
        # after all fields: max_period is declared after sampling_periods, so a field validator of
        # sampling_periods would not see it (sampling_periods = 2 with max_period = 24 passed)
        periods, longest = self.sampling_periods, self.max_period
        self.require(periods >= 2 * longest, {
            "sampling_periods": f"an integer >= 2 * max_period = {2 * longest}",
            "max_period": f"an integer <= sampling_periods / 2 = {periods // 2}"})
        return self

    def options(self, gamma: float) -> SweepOptions:
        """The engine's options for the rotor: rotor states compared in units of gamma, gamma omega."""
        v = gamma * VELOCITY_SCALE_OMEGA
        return SweepOptions(
            transient_periods=self.transient_periods, sampling_periods=self.sampling_periods,
            points_per_period=self.points_per_period, rtol=self.rtol, atol=self.atol,
            max_step=self.max_step if self.max_step is not None else math.inf, event_tol=self.event_tol,
            classify_states=("x_r", "y_r", "vx_r", "vy_r"), classify_scales=(gamma, gamma, v, v),
            classify_atol=self.classify_atol, max_period=self.max_period, impact_guards=("impact",),
            contact_modes=("contact",), lyapunov_periods=self.lyapunov_periods,
            lyapunov_threshold=self.lyapunov_threshold,
            lyapunov_estimator=ROTOR_TWIN if self.lyapunov_method == "twin" else None,
            settle_atol=self.settle_atol)


def _var(dims, values, units: str, long_name: str) -> xr.Variable:
    return xr.Variable(dims, np.asarray(values), {"units": units, "long_name": long_name})


def grid(segments: tuple[tuple[float, float, float], ...]) -> np.ndarray:
    """Ascending spin speeds [rad/s] from (start, stop, step) segments, rounded to 1e-9 rad/s."""
    parts = [np.arange(a, b + 0.5 * h, h) for a, b, h in segments]
    return np.unique(np.round(np.concatenate(parts), 9))


def sweeps_dataset(results: dict[str, SweepResult]) -> xr.Dataset:
    """Sweeps aligned on ascending omega, stacked along a ``sweep`` dimension (e.g. up, down)."""
    keep = ["x_r_sample", "y_r_sample", "kind", "period", "residual", "n_impacts", "n_impact", "n_separation",
            "contact_fraction", "lyapunov", "status", "range_index", "max_contact_force", "max_support_deflection",
            "transient_periods", "sampled_periods"]
    parts = [r.to_xarray()[keep].swap_dims(step="omega").sortby("omega").drop_vars("step")
             for r in results.values()]
    ds = xr.concat(parts, dim="sweep", combine_attrs="override")
    ds = ds.assign_coords(sweep=("sweep", list(results), {"units": "1", "long_name": "sweep direction"}))
    ds["omega"].attrs = {"units": "rad/s", "long_name": "spin speed (forcing angular frequency)"}
    ds.attrs = {}
    return ds


def run_sweeps(config, omegas: np.ndarray, directions: str, workers: int) -> dict[str, SweepResult]:
    params = config.rotor_params()
    system = jeffcott_rotor(params)
    kw = dict(unit="rad/s", options=config.sweep.options(params.gamma), observables=OBSERVABLES,
              n_ranges=config.n_ranges, lead_in=config.lead_in, workers=workers)
    if directions == "up":
        return {"up": sweep(system, "omega", omegas, linear_steady_state, **kw)}
    up, down = sweep_up_down(system, "omega", omegas, linear_steady_state, **kw)
    return {"up": up, "down": down}


def direction_windows(ds: xr.Dataset, name: str) -> tuple[np.ndarray, list[Window]]:
    """Windows of one sweep of a :func:`sweeps_dataset`, in its sweep order."""
    sub = ds.sel(sweep=name)
    order = slice(None) if name == "up" else slice(None, None, -1)
    omega = ds["omega"].values[order]
    return omega, response_windows(omega, sub["kind"].values[order], sub["period"].values[order])


def main_windows(windows: list[Window], sequence: tuple[str, ...]) -> dict[str, Window | None]:
    """For each label in turn, the longest window with that label after the previous one found."""
    found: dict[str, Window | None] = {}
    start = 0
    for label in sequence:
        candidates = [w for w in windows if w.label == label and w.first_index >= start]
        best = max(candidates, key=lambda w: w.n_steps, default=None)
        found[label] = best
        if best is not None:
            start = best.last_index + 1
    return found


def _window_end_why(got: float, printed: float, step: float) -> str:
    """Why a window end of the sweep misses the printed one."""
    if not math.isfinite(got):
        return "the sweep did not find this window"
    if step > 0.0101:
        return (f"a reduced sweep (step {step:.3g} rad/s and shorter transients; the thesis' step is 0.01 rad/s): "
                f"{got - printed:+.2f} rad/s from the printed end")
    return (f"unexplained: {got - printed:+.2f} rad/s from the printed end; the thesis prints neither its sweep's "
            "transient length nor its classification tolerance, and an end next to a fold or a period-doubling "
            "moves with both")


def local_step(omega: np.ndarray, value: float) -> float:
    """Largest grid spacing [rad/s] next to ``value`` (the resolution of a window end there)."""
    if not math.isfinite(value):
        return float(np.max(np.diff(omega)))
    i = int(np.argmin(np.abs(omega - value)))
    return float(np.max(np.diff(omega)[max(i - 1, 0):i + 1]))


def _settings_attrs(config) -> dict:
    attrs = {"phi0_rad": config.phi0, "separation_rule": SEPARATION_RULES[RULES[config.separation_rule]]}
    if config.experiment is not None:
        attrs["experiment"] = f"Table 5.1, Fig. {config.experiment}"
    return attrs


def rig_note(config: RotorScenarioConfig) -> str | None:
    """Why a thesis model number need not hold for this config's rig (None for the Table 5.2 rig)."""
    changed = rig_differences(config)
    if not changed:
        return None
    return ("the rig is not Table 5.2's (" + ", ".join(changed) + "): the thesis' number is of the Table 5.2 rig, "
            "shown for reference")


EXPERIMENT_STEP = 2 * math.pi * 0.1  # the rig's sweep step, 0.1 Hz of motor frequency [rad/s], Table 5.1
EXPERIMENT_REASON = ("the rig's 0.1 Hz motor-frequency step (0.63 rad/s, Table 5.1) plus the model sweep's step there "
                     "plus half the printed last digit")
EXPERIMENT_COLUMN = "5.8a"  # the reading: Table 5.3's experimental column is of the 477.5e-6 kg m upward sweeps


def experiment_quantities(config, omega: np.ndarray, found: dict[str, Window | None],
                          thesis: dict[str, dict[str, float]]) -> dict[str, Quantity]:
    """The model's upward windows at a Table 5.1 experiment's imbalance against Table 5.3's experimental column.

    The column is read as the 477.5e-6 kg m experiments (Figs 5.7a/5.8a, upward; ``docs/your-rig.md``):
    for those the comparison is a prediction; for the other conditions of Table 5.1 the column is of another
    imbalance and the numbers stand side by side, not comparable. What is expected to match is the order of
    the responses; the window ends are not: the thesis' model reproduces its numerical column with
    m rho = 9.5e-4 kg m (Table 5.2), about twice the imbalance of any experiment.
    """
    row = EXPERIMENTS[config.experiment]
    rig = config.rig()
    same = math.isclose(row["imbalance_kgm"], EXPERIMENTS[EXPERIMENT_COLUMN]["imbalance_kgm"]) and \
        row["sweep"].startswith("up")
    imbalance = rig.imbalance_mass_kg * rig.imbalance_radius_m
    limit = (f"a model limit: at the experiment's imbalance m rho = {imbalance:.4g} kg m the Table 5.2 model does not "
             "reproduce the rig's windows; the thesis' own model column uses m rho = 9.5e-4 kg m (Table 5.2), about "
             "twice any imbalance of Table 5.1, so Table 5.2's estimated parameters do not carry over to the "
             "measured imbalance")
    other = (f"Table 5.3's experimental column is read as the {EXPERIMENTS[EXPERIMENT_COLUMN]['imbalance_kgm']:.4g} "
             f"kg m upward sweeps (Figs 5.7a/5.8a); Fig. {config.experiment} ({row['sweep']}, m rho = "
             f"{row['imbalance_kgm']:.4g} kg m, point {row['point']}) is another experiment: shown beside it")
    ends = {"no_impact_to": ("no impact", "last", "experimental_to"),
            "period3_from": ("period-3 impacting", "before", "experimental_from"),
            "period3_to": ("period-3 impacting", "last", "experimental_to"),
            "period2_from": ("period-2 impacting", "before", "experimental_from"),
            "period2_to": ("period-2 impacting", "last", "experimental_to"),
            "period1_from": ("period-1 impacting", "before", "experimental_from"),
            "period1_to": ("period-1 impacting", "last", "experimental_to")}
    out: dict[str, Quantity] = {}
    for name, (label, end, column) in ends.items():
        value = thesis[label][column]
        w = found[label]
        got = getattr(w, end) if w is not None else math.nan
        key = f"experiment_{name}_rad_s"
        if not same:
            out[key] = Quantity(value, got, "rad/s", None, basis="not comparable", explanation=other, of_config=True)
            continue
        tolerance = EXPERIMENT_STEP + local_step(omega, value) + THESIS_DIGIT
        ok = abs(got - value) <= tolerance
        why = "the sweep did not find this window" if not math.isfinite(got) else \
            f"{limit}: {got - value:+.2f} rad/s from the rig's end"
        out[key] = Quantity(value, got, "rad/s", tolerance, basis="predicted", tolerance_reason=EXPERIMENT_REASON,
                            claim=f"Table 5.3, experimental column: {label}",
                            explanation=None if ok else why, of_config=True)
    order = all(found[label] is not None for label in UPWARD_SEQUENCE)
    out["experiment_response_sequence"] = Quantity(
        None, float(sum(found[label] is not None for label in UPWARD_SEQUENCE)), "1", None, ok=order,
        claim="at the experiment's imbalance the upward sweep passes through the rig's sequence of responses "
              "(no impact, period-3, period-2, period-1 impacting; value: how many of the four were found)",
        explanation=None if order else "a model result: the sweep's range or the model at this imbalance lacks a "
                                       "window of the rig's sequence", of_config=True)
    return out


class Table53Config(RotorScenarioConfig):
    """Thesis Table 5.3: upward and downward sweeps of the spin speed [rad/s] of the rig in ``rotor``.

    With ``experiment`` (a Table 5.1 condition) the model runs at that experiment's imbalance and its window
    ends are also compared with the experimental column of Table 5.3.
    """

    segments: tuple[tuple[float, float, float], ...] = (
        (70.0, 80.0, 0.05), (80.0, 87.0, 0.01), (87.0, 90.0, 0.05))  # spin speeds: [start, stop, step] segments [rad/s]
    sweep: SweepSettings = SweepSettings()
    n_ranges: int = pydantic.Field(1, ge=1)  # consecutive ranges the sweep is split into, run in parallel
    lead_in: int = pydantic.Field(10, ge=0)  # sweep steps before its first speed at which each later range starts

    @pydantic.field_validator("segments")
    @classmethod
    def _increasing(cls, value):
        if not value:
            raise FieldError((), value, "a non-empty list of [start, stop, step] segments [rad/s]")
        for i, (a, b, h) in enumerate(value):
            if not (0 < a < b and 0 < h <= b - a):
                raise FieldError((i,), (a, b, h), "[start, stop, step] with 0 < start < stop and 0 < step <= "
                                 "stop - start [rad/s]")
        return value

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets the run uses: the rig at the sweep's first speed."""
        return {"rotor": self.rotor_params(omega=float(grid(self.segments)[0]))}


@register
class Table53:
    id = "table5.3"
    title = "Rotor response windows along the spin-speed sweep (Table 5.3), up and down"
    Config = Table53Config

    def quick_config(self) -> Table53Config:
        return Table53Config(segments=((80.9, 85.3, 0.05),), sweep=SweepSettings(
            transient_periods=150, sampling_periods=48, max_period=12, lyapunov_periods=40, points_per_period=16))

    def run(self, config: Table53Config, *, workers: int) -> xr.Dataset:
        omegas = grid(config.segments)
        ds = sweeps_dataset(run_sweeps(config, omegas, "up-down", workers))
        w_g = grazing_speed(config.rig().params())
        ds["grazing_frequency"] = xr.Variable((), math.nan if w_g is None else w_g, {
            "units": "rad/s", "long_name": "closed-form grazing frequency of the no-contact orbit (NaN: none)"})
        ds.attrs = provenance(config) | _settings_attrs(config) | {
            "lyapunov_threshold": config.sweep.lyapunov_threshold, "sampling_periods": config.sweep.sampling_periods}
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        thesis = table_5_3_windows()
        omega, up = direction_windows(ds, "up")
        found = main_windows(up, UPWARD_SEQUENCE)
        config = Table53Config.model_validate_json(ds.attrs["config"]) if "config" in ds.attrs else Table53Config()
        note = rig_note(config)
        q: dict[str, Quantity] = {}
        ends = {"no_impact_to": ("no impact", "last", thesis["no impact"]["numerical_to"]),
                "period3_from": ("period-3 impacting", "before", thesis["period-3 impacting"]["numerical_from"]),
                "period3_to": ("period-3 impacting", "last", thesis["period-3 impacting"]["numerical_to"]),
                "period2_from": ("period-2 impacting", "before", thesis["period-2 impacting"]["numerical_from"]),
                "period2_to": ("period-2 impacting", "last", thesis["period-2 impacting"]["numerical_to"]),
                "period1_from": ("period-1 impacting", "before", thesis["period-1 impacting"]["numerical_from"]),
                "period1_to": ("period-1 impacting", "last", thesis["period-1 impacting"]["numerical_to"])}
        for name, (label, end, value) in ends.items():
            w = found[label]
            got = getattr(w, end) if w is not None else math.nan
            tolerance = local_step(omega, value) + THESIS_DIGIT
            why = None if abs(got - value) <= tolerance else _window_end_why(got, value, local_step(omega, value))
            q[f"{name}_rad_s"] = Quantity(value, got, "rad/s", tolerance, basis="predicted",
                                          tolerance_reason=WINDOW_REASON,
                                          explanation=why if why is None or note is None else f"{note}; {why}")
        if config.experiment is not None:
            q |= experiment_quantities(config, omega, found, thesis)
        q |= self._gap(ds, omega, found, thesis)
        q |= self._impacts_per_orbit(ds, found)
        q |= self._downward(ds)
        return q

    @staticmethod
    def _gap(ds, omega, found, thesis) -> dict[str, Quantity]:
        w3, w2 = found["period-3 impacting"], found["period-2 impacting"]
        if w3 is None or w2 is None:
            nan = math.nan
            return {"gap_quasi_periodic_fraction": Quantity(None, nan, "1", None, claim="gap found", ok=False)}
        kind = ds["kind"].sel(sweep="up").values[w3.last_index + 1:w2.first_index]
        lam = ds["lyapunov"].sel(sweep="up").values[w3.last_index + 1:w2.first_index]
        n = max(kind.size, 1)
        qp = float(np.sum(kind == ResponseKind.QUASI_PERIODIC)) / n
        chaos = float(np.sum(kind == ResponseKind.CHAOTIC)) / n
        width_thesis = thesis["period-2 impacting"]["numerical_from"] - thesis["period-3 impacting"]["numerical_to"]
        threshold = float(ds.attrs.get("lyapunov_threshold", 0.01))
        finite = lam[np.isfinite(lam)]
        median = float(np.median(finite)) if finite.size else math.nan
        gap_why = (f"unexplained: in the model the gap is chaotic ({chaos:.0%} of its {kind.size} steps have a clearly "
                   f"positive exponent, median {median:.3g} per period; see gap_chaotic_fraction); the thesis calls "
                   "it quasi-periodic and prints no exponent to compare")
        return {
            "gap_width_rad_s": Quantity(width_thesis, w2.before - w3.last, "rad/s",
                                        2 * (local_step(omega, w3.last) + THESIS_DIGIT), basis="predicted",
                                        tolerance_reason="twice the window-end tolerance (" + WINDOW_REASON + ")",
                                        explanation="follows from the window ends period3_to_rad_s and "
                                                    "period2_from_rad_s: see those"),
            "gap_quasi_periodic_fraction": Quantity(
                None, qp, "1", None, ok=qp >= 0.5,
                claim="between the period-3 and period-2 windows the motion is quasi-periodic (thesis 5.6): "
                      "most gap steps have a largest Lyapunov exponent near zero",
                explanation=None if qp >= 0.5 else gap_why),
            "gap_chaotic_fraction": Quantity(
                None, chaos, "1", None, ok=chaos > qp,
                claim="the gap is rather chaotic: more of its steps have a clearly positive largest "
                      "Lyapunov exponent than one near zero"),
            "gap_median_lyapunov_per_period": Quantity(
                None, median, "1", None, ok=bool(abs(median) <= threshold),
                claim=f"quasi-periodic motion has a largest Lyapunov exponent of the stroboscopic map near "
                      f"zero (|lambda| <= {threshold} per forcing period)",
                explanation=None if abs(median) <= threshold else gap_why),
        }

    @staticmethod
    def _impacts_per_orbit(ds, found) -> dict[str, Quantity]:
        out = {}
        samples = int(ds.attrs.get("sampling_periods", ds.sizes["sample"]))
        for n in (3, 2, 1):
            w = found[f"period-{n} impacting"]
            if w is None:
                out[f"period{n}_one_impact_fraction"] = Quantity(None, math.nan, "1", None, ok=False,
                                                                 claim=f"one impact per period-{n} orbit")
                continue
            impacts = ds["n_impacts"].sel(sweep="up").values[w.first_index:w.last_index + 1]
            # with `samples` periods sampled, one impact per orbit counts samples / n, rounded either way
            one = np.abs(impacts * n / samples - 1) <= n / samples
            most = float(np.max(impacts) * n / samples)
            why = None if np.all(one) else (
                f"a model result: {int(np.sum(~one))} of {one.size} steps of the window have another impact pattern "
                f"(up to {most:g} impacts per orbit); the thesis "
                "does not say how many impacts its orbits have")
            out[f"period{n}_one_impact_fraction"] = Quantity(
                None, float(np.mean(one)), "1", None, ok=bool(np.all(one)),
                claim=f"one impact per period-{n} orbit (the expected pattern) at every step of the window; "
                      "value: fraction of its steps that have it", explanation=why)
            out[f"period{n}_max_impacts_per_orbit"] = Quantity(
                None, most, "1", None, ok=bool(np.all(one)),
                claim=f"most impacts per period-{n} orbit over the window's steps (1 expected)", explanation=why)
        return out

    @staticmethod
    def _downward(ds) -> dict[str, Quantity]:
        if "down" not in ds["sweep"].values:
            return {}
        omega, down = direction_windows(ds, "down")
        out = {}
        for label in UPWARD_SEQUENCE[1:]:
            candidates = [w for w in down if w.label == label]
            w = max(candidates, key=lambda w: w.n_steps, default=None)
            key = label.split()[0].replace("-", "")
            lo, hi = (min(w.first, w.last), max(w.first, w.last)) if w else (math.nan, math.nan)
            claim = (f"downward sweep: the {label} window of the upward sweep appears too "
                     "(Table 5.3 gives the upward sweep only; hysteresis moves its ends)")
            out[f"down_{key}_lowest_rad_s"] = Quantity(None, lo, "rad/s", None, claim=claim, ok=w is not None)
            out[f"down_{key}_highest_rad_s"] = Quantity(None, hi, "rad/s", None, claim=claim, ok=w is not None)
        no_impact = [w for w in down if w.label == "no impact"]
        last = no_impact[-1].first if no_impact else math.nan
        out["down_no_impact_from_rad_s"] = Quantity(
            None, last, "rad/s", None, ok=bool(no_impact),
            claim="downward sweep: impacts stop and the no-impact response returns at the low speeds")
        return out

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        setup = setup_of(self, ds)
        fig = matplotlib.figure.Figure(figsize=(11, 8), layout="constrained")
        axes = fig.subplots(3, 1, sharex=True, height_ratios=(3, 3, 1.4))
        thesis = table_5_3_windows()
        spans = [(w["numerical_from"], w["numerical_to"]) for k, w in thesis.items() if k != "no impact"]
        grey = " (grey: thesis Table 5.3 impacting windows)" if setup.thesis else ""
        for ax, name in zip(axes[:2], ("up", "down")):
            if name not in ds["sweep"].values:
                continue
            sub = ds.sel(sweep=name)
            if setup.thesis:
                rplot.mark_windows(ax, spans)
            rplot.bifurcation_diagram(ax, ds["omega"].values, sub["x_r_sample"].values, kind=sub["kind"].values,
                                      title=f"{name}ward sweep, finest part{grey}")
        fig.suptitle(setup.title("Table 5.3", "rotor response windows along the spin-speed sweep"), fontsize=10)
        for name, style in (("up", "-"), ("down", "--")):
            if name in ds["sweep"].values:
                axes[2].plot(ds["omega"], ds["lyapunov"].sel(sweep=name), style, lw=0.8, marker=".", ms=2, label=name)
        axes[2].axhline(0.0, color="0.5", lw=0.5)
        axes[2].set_ylabel(r"$\lambda$ per forcing period [1]")
        axes[2].set_xlabel(r"$\omega$ [rad/s]")
        axes[2].legend(fontsize=7, frameon=False)
        # the windows lie where the sweep is finest: show that range
        omega = ds["omega"].values
        steps = np.diff(omega)
        fine = omega[1:][steps <= steps.min() * (1 + 1e-6)]
        lo, hi = fine.min() - 0.3, fine.max() + 0.1
        axes[2].set_xlim(lo, hi)
        shown = (omega >= lo) & (omega <= hi)
        x = ds["x_r_sample"].values[:, shown] * rplot.SCALE
        if np.any(np.isfinite(x)):
            pad = 0.05 * (np.nanmax(x) - np.nanmin(x))
            for ax in axes[:2]:
                ax.set_ylim(np.nanmin(x) - pad, np.nanmax(x) + pad)
        return fig


class Fig514Config(RotorScenarioConfig):
    """Thesis Fig. 5.14 (model side): upward bifurcation diagram and four panels of orbits, of the rig in ``rotor``."""

    omega_min: float = pydantic.Field(79.0, gt=0)  # lowest spin speed of the upward sweep [rad/s]
    omega_max: float = pydantic.Field(86.0, gt=0)  # highest spin speed of the sweep [rad/s]
    omega_step: float = pydantic.Field(0.02, gt=0)  # spin-speed step of the sweep [rad/s]
    panel_omegas: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (75.51, 82.13, 83.73, 85.10), min_length=1)  # spin speeds of the orbit panels, as the thesis' [rad/s]
    panel_periods: int = pydantic.Field(6, ge=1)  # forcing periods drawn in each panel
    panel_points_per_period: int = pydantic.Field(200, ge=8)  # points per forcing period in the panels
    sweep: SweepSettings = SweepSettings()
    n_ranges: int = pydantic.Field(2, ge=1)  # consecutive ranges the sweep is split into, run in parallel
    lead_in: int = pydantic.Field(10, ge=0)  # sweep steps before its first speed at which each later range starts

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets the run uses: the rig at the sweep's first speed."""
        return {"rotor": self.rotor_params(omega=float(self.omega_min))}

    @pydantic.model_validator(mode="after")
    def _above_min(self):
        # after all fields, so that the field the user set is named (omega_min = 90 named omega_max)
        self.require_order("omega_min", "omega_max", strict=True, unit="rad/s")
        span = self.omega_max - self.omega_min
        self.require(self.omega_step <= span, {
            "omega_step": f"a step <= omega_max - omega_min = {span:g} [rad/s]",
            "omega_max": f"a speed >= omega_min + omega_step = {self.omega_min + self.omega_step:g} [rad/s]",
            "omega_min": f"a speed <= omega_max - omega_step = {self.omega_max - self.omega_step:g} [rad/s]"})
        return self


def thesis_label(omega: float) -> str:
    """The Table 5.3 (numerical) response at ``omega``: the window with from < omega <= to."""
    for label, w in table_5_3_windows().items():
        if w["numerical_from"] < omega <= w["numerical_to"]:
            return label
    return "not in Table 5.3"


@register
class Fig514:
    id = "fig5.14"
    title = "Rotor bifurcation diagram, orbits in the clearance and time histories (Fig. 5.14, model)"
    Config = Fig514Config

    def quick_config(self) -> Fig514Config:
        return Fig514Config(omega_min=80.9, omega_max=85.3, omega_step=0.1, panel_periods=4, n_ranges=1,
                            sweep=SweepSettings(transient_periods=150, sampling_periods=48, max_period=12,
                                                lyapunov_periods=0, points_per_period=16))

    def run(self, config: Fig514Config, *, workers: int) -> xr.Dataset:
        omegas = grid(((config.omega_min, config.omega_max, config.omega_step),))
        result = run_sweeps(config, omegas, "up", workers)["up"]
        ds = sweeps_dataset({"up": result})
        ds = xr.merge([ds, self._panels(config, result)], combine_attrs="override")
        ds.attrs = provenance(config) | _settings_attrs(config) | {"sampling_periods": config.sweep.sampling_periods}
        return ds

    @staticmethod
    def _panels(config: Fig514Config, result: SweepResult) -> xr.Dataset:
        """Each panel continues from the sweep's state at the nearest lower speed, settles, is classified
        by a one-step sweep, and is then integrated ``panel_periods`` more for the plots."""
        params = config.rotor_params()
        system = jeffcott_rotor(params)
        options = config.sweep.options(params.gamma)
        n_t = config.panel_periods * config.panel_points_per_period + 1
        out = {k: [] for k in ("t", "x_r", "y_r", "mode", "kind", "period", "n_impacts")}
        for w in config.panel_omegas:
            below = np.flatnonzero(result.values <= w)
            if below.size and result.status[below[-1]] == 0:
                i = below[-1]
                seed, mode0 = result.x_final[i], system.mode_names[result.mode_final[i]]
            else:
                seed, mode0 = linear_steady_state(params.replace(omega=w)), None
            one = sweep(system, "omega", [w], seed, unit="rad/s", options=options, mode0=mode0)
            T = 2 * math.pi / w
            t = np.linspace(0.0, config.panel_periods * T, n_t)
            sol = solve(system.with_params(params.replace(omega=w)), one.x_final[0], (0.0, t[-1]), save_at=t,
                        mode0=system.mode_names[one.mode_final[0]], rtol=options.rtol, atol=options.atol)
            out["t"].append(sol.t)
            out["x_r"].append(sol["x_r"])
            out["y_r"].append(sol["y_r"])
            out["mode"].append(sol.mode)
            out["kind"].append(one.kind[0])
            out["period"].append(one.period[0])
            out["n_impacts"].append(one.n_impacts[0])
        pd, pt = ("panel",), ("panel", "panel_time")
        omega = {"units": "rad/s", "long_name": "spin speed of the panel"}
        return xr.Dataset({
            "panel_t": _var(pt, out["t"], "s", "time within the panel"),
            "panel_x_r": _var(pt, out["x_r"], "m", "rotor centre, horizontal"),
            "panel_y_r": _var(pt, out["y_r"], "m", "rotor centre, vertical"),
            "panel_mode": _var(pt, out["mode"], "1", "mode index (0 free, 1 contact)"),
            "panel_kind": _var(pd, out["kind"], "1", "classification code (ResponseKind)"),
            "panel_period": _var(pd, out["period"], "1", "period in forcing periods"),
            "panel_n_impacts": _var(pd, out["n_impacts"], "1", "impacts in the sampled periods"),
            "gamma": _var((), params.gamma, "m", "radial clearance"),
        }, coords={"panel": ("panel", np.array(config.panel_omegas), omega)})

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        config = Fig514Config.model_validate_json(ds.attrs["config"]) if "config" in ds.attrs else Fig514Config()
        note = rig_note(config)
        q = {}
        for i, w in enumerate(ds["panel"].values):
            expected = thesis_label(float(w))
            got = response_label(int(ds["panel_kind"].values[i]), int(ds["panel_period"].values[i]))
            q[f"response_at_{w:.2f}_rad_s".replace(".", "_")] = Quantity(
                None, float(ds["panel_period"].values[i]), "1", None, ok=got == expected,
                claim=f"Table 5.3 (numerical) gives '{expected}' at {w:.2f} rad/s; reproduced: '{got}' (value: period)",
                explanation=None if got == expected else note)
        return q

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        n = ds.sizes["panel"]
        fig = matplotlib.figure.Figure(figsize=(3.2 * n, 9), layout="constrained")
        grid_ = fig.add_gridspec(3, n, height_ratios=(1.3, 1.2, 0.8))
        ax = fig.add_subplot(grid_[0, :])
        rplot.bifurcation_diagram(ax, ds["omega"].values, ds["x_r_sample"].sel(sweep="up").values,
                                  title=setup_of(self, ds).title("Fig. 5.14 (model)",
                                                                 "upward sweep, stroboscopic samples of x_r"))
        gamma = float(ds["gamma"])
        for i, w in enumerate(ds["panel"].values):
            label = response_label(int(ds["panel_kind"].values[i]), int(ds["panel_period"].values[i]))
            t, x, y = (ds[k].values[i] for k in ("panel_t", "panel_x_r", "panel_y_r"))
            per = int(round(2 * math.pi / w / (t[1] - t[0])))
            samples = np.stack([x[::per], y[::per]], axis=1)
            rplot.orbit(fig.add_subplot(grid_[1, i]), x, y, gamma, samples=samples,
                        title=f"$\\omega$ = {w:.2f} rad/s: {label}")
            rplot.time_history(fig.add_subplot(grid_[2, i]), t, x, contact=ds["panel_mode"].values[i] == 1)
        return fig
