"""The rotor's periodic orbits continued in spin speed: why the windows of the Table 5.3 sweep end.

A sweep shows where each response window of the rotor lies; continuation of the orbits shows why a
window ends. The scenario runs the sweep of ``table5.3`` (same config), takes one settled orbit from the
middle of each main window of the upward sweep (no impact, period-3, period-2, period-1), and follows it
down and up in spin speed with :func:`rigdyn.analysis.continuation.continue_orbit`, with the impacts and
separations located and the saltation matrices in the monodromy. Folds, period doublings,
Neimark-Sacker points and grazings are located on every branch; at the period-1 branch's period
doubling the continuation switches onto the period-2 branch (:func:`switch_branch`), and the period-2
window's own orbit is continued only if there is none. Every window end of the upward and downward sweeps
is then matched to the located points within one sweep step, or reported with what the branch does there.
"""

from __future__ import annotations

import json
import math

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr

from rigdyn.analysis.bifurcation import SweepResult
from rigdyn.analysis.continuation import KINDS, Continuation, continue_orbit, periodic_orbit, switch_branch
from rigdyn.config import Config
from rigdyn.plots import continuation as cplot
from rigdyn.plots import rotor as rplot
from rigdyn.rotor import jeffcott_rotor
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register
from rigdyn.scenarios.rotor_common import grazing_speed
from rigdyn.scenarios.rotor_fig5_14 import (
    UPWARD_SEQUENCE,
    SweepSettings,
    Table53Config,
    _var,
    direction_windows,
    grid,
    local_step,
    main_windows,
    run_sweeps,
    sweeps_dataset,
)

ROTOR_STATES = [0, 1, 2, 3]  # x_r, y_r and their rates are periodic; the relaxing ring's clock is not solved for
GRAZING_CLAIM = 1e-4  # [rad/s] the grazing of the no-impact branch against the closed form (issue acceptance)
MARKERS = {"fold": "^", "period doubling": "s", "neimark-sacker": "D", "grazing": "o"}


class ContinuationSettings(Config):
    """Step control and tolerances of the continuation of each branch."""

    step: float = pydantic.Field(0.05, gt=0)  # first arclength step (spin speed [rad/s]; states over their magnitude)
    max_step: float = pydantic.Field(0.5, gt=0)  # largest arclength step, same units as step
    max_points: int = pydantic.Field(40, ge=2)  # points per branch and direction at most
    rtol: float = pydantic.Field(1e-11, gt=0, lt=1)  # relative tolerance of the shooting and variational flows [1]
    atol: float = pydantic.Field(1e-12, gt=0)  # absolute tolerance, in each state's unit (m, m/s, s)
    locate_tol: float = pydantic.Field(1e-9, gt=0)  # tolerance of the located points' spin speed [rad/s]


class RotorContinuationConfig(Table53Config):
    """The ``table5.3`` sweep (rig ``rotor``), and the continuation of an orbit of each of its windows."""

    continuation: ContinuationSettings = ContinuationSettings()  # step control and tolerances of the branches


def _forcing_period(s) -> float:
    return 2.0 * math.pi / s.params.omega


def _seeds(up: SweepResult) -> dict[str, tuple[np.ndarray, str, int, float]]:
    """An orbit of the middle step of each main upward window: (state at phase 0, mode, period, omega)."""
    found = main_windows(up.windows(), UPWARD_SEQUENCE)
    seeds = {}
    for label, w in found.items():
        if w is None:
            continue
        i = (w.first_index + w.last_index) // 2
        mode = up.system.mode_names[int(up.sample_mode[i, 0])]
        seeds[label] = (up.samples[i, 0].copy(), mode, max(int(w.period), 1), float(up.values[i]))
    return seeds


def _branch(config: RotorContinuationConfig, seed, direction: int, bounds) -> Continuation:
    x0, mode, n, omega = seed
    c = config.continuation
    return continue_orbit(jeffcott_rotor(config.rotor_params(omega=omega)), x0, "omega",
                          period=lambda s, n=n: n * _forcing_period(s), bounds=bounds, unknowns=ROTOR_STATES,
                          step=c.step, max_step=c.max_step, max_points=c.max_points, direction=direction,
                          unit="rad/s", mode0=mode, rtol=c.rtol, atol=c.atol, locate_tol=c.locate_tol)


def branches(config: RotorContinuationConfig, up: SweepResult, bounds) -> list[tuple[str, Continuation]]:
    """The labelled branches: each window's orbit down and up, and the period-1 branch's doubling."""
    seeds = _seeds(up)
    out = []
    for label in ("no impact", "period-1 impacting", "period-3 impacting"):
        if label in seeds:
            out += [(label, _branch(config, seeds[label], d, bounds)) for d in (-1, 1)]
    doublings = [(b, pd) for label, b in out if label == "period-1 impacting" for pd in b.period_doublings]
    if doublings:
        b, pd = doublings[0]
        out.append(("period-2 impacting", switch_branch(b, pd, max_points=2 * config.continuation.max_points)))
    elif "period-2 impacting" in seeds:
        out += [("period-2 impacting", _branch(config, seeds["period-2 impacting"], d, bounds)) for d in (-1, 1)]
    return out


def _strobe(s, orbit) -> np.ndarray:
    """The multiples of the forcing period in [t0, t0 + period) [s]: the sweep's stroboscopic phase."""
    T = _forcing_period(s)
    first = math.ceil(orbit.t0 / T - 1e-9)
    times = (first + np.arange(round(orbit.period / T) + 1)) * T
    return times[(times >= orbit.t0 - 1e-12) & (times < orbit.t0 + orbit.period - 1e-12)]


def branch_dataset(labelled: list[tuple[str, Continuation]]) -> xr.Dataset:
    """All branches on one ``branch_point`` dimension (with their stroboscopic samples), the located
    points on ``special``."""
    cols = {k: [] for k in ("index", "label", "omega", "stable", "events", "period", "mult", "x", "y")}
    special = {k: [] for k in ("index", "kind", "omega", "x")}
    samples = []
    for k, (label, b) in enumerate(labelled):
        x = b.samples(_strobe)
        samples += list(x)
        for i, o in enumerate(b.orbits):
            T = _forcing_period(b.problem.at(b.parameter[i]))
            for key, value in zip(cols, (k, label, b.parameter[i], o.stable, o.n_events, o.period / T,
                                         float(np.max(np.abs(o.multipliers))))):
                cols[key].append(value)
        for kind, attr in KINDS.items():
            points = getattr(b, attr)
            if not points:
                continue
            at = b.samples(_strobe, [(p.parameter, p.orbit) for p in points])
            for p, xs in zip(points, at):
                for key, value in zip(special, (k, kind, p.parameter, xs[0, 0])):
                    special[key].append(value)
    width = max((a.shape[0] for a in samples), default=1)
    strobe = np.full((len(samples), width, 2), np.nan)
    for i, a in enumerate(samples):
        strobe[i, :a.shape[0]] = a[:, :2]
    bp, sp, bs = ("branch_point",), ("special",), ("branch_point", "branch_sample")
    ds = xr.Dataset({
        "branch_index": _var(bp, np.array(cols["index"], dtype=np.int64), "1", "branch of the point"),
        "branch_label": _var(bp, np.array(cols["label"], dtype=str), "1", "window whose orbit the branch starts from"),
        "branch_omega": _var(bp, np.array(cols["omega"]), "rad/s", "spin speed on the branch"),
        "branch_stable": _var(bp, np.array(cols["stable"], dtype=bool), "1", "all multipliers inside the unit circle"),
        "branch_events": _var(bp, np.array(cols["events"], dtype=np.int64), "1",
                              "impacts and separations per period of the orbit"),
        "branch_period": _var(bp, np.array(cols["period"]), "1", "period of the orbit in forcing periods"),
        "branch_max_multiplier": _var(bp, np.array(cols["mult"]), "1", "largest Floquet multiplier modulus"),
        "branch_x_r_sample": _var(bs, strobe[..., 0], "m", "x_r at the forcing's phase 0 along the orbit"),
        "branch_y_r_sample": _var(bs, strobe[..., 1], "m", "y_r at the forcing's phase 0 along the orbit"),
        "special_branch": _var(sp, np.array(special["index"], dtype=np.int64), "1", "branch of the located point"),
        "special_kind": _var(sp, np.array(special["kind"], dtype=str), "1",
                             "fold, period doubling, neimark-sacker or grazing"),
        "special_omega": _var(sp, np.array(special["omega"], dtype=np.float64), "rad/s", "spin speed of the point"),
        "special_x_r": _var(sp, np.array(special["x"], dtype=np.float64), "m",
                            "x_r at the forcing's phase 0 on the orbit there"),
    })
    ds.attrs["branch_stop_reasons"] = json.dumps([f"{label}: {b.stop_reason}" for label, b in labelled])
    return ds


def _end(w) -> float:
    """A window's end: midway between its extreme step and the neighbour's [rad/s] (the boundary lies
    between them)."""
    return w.last if not math.isfinite(w.after) else 0.5 * (w.last + w.after)


def _start(w) -> float:
    return w.first if not math.isfinite(w.before) else 0.5 * (w.first + w.before)


def window_ends(ds: xr.Dataset) -> dict[str, tuple[str, float, float]]:
    """The ends of the main windows of both sweeps: name -> (window label, end speed, step there) [rad/s].

    An end lies midway between the window's extreme step and its neighbour's, within half a step of the
    boundary.
    """
    ends = {}
    ascending = ds["omega"].values
    omega, up = direction_windows(ds, "up")
    for label, w in main_windows(up, UPWARD_SEQUENCE).items():
        if w is None:
            continue
        key = label.split()[0].replace("-", "").replace("no", "no_impact")
        if label != "no impact":
            ends[f"up_{key}_from"] = (label, _start(w), local_step(ascending, w.first))
        ends[f"up_{key}_to"] = (label, _end(w), local_step(ascending, w.last))
    if "down" in ds["sweep"].values:
        omega, down = direction_windows(ds, "down")
        for label in UPWARD_SEQUENCE[1:]:
            w = max((w for w in down if w.label == label), key=lambda w: w.n_steps, default=None)
            if w is None:
                continue
            key = label.split()[0].replace("-", "")
            ends[f"down_{key}_highest"] = (label, _start(w), local_step(ascending, w.first))
            ends[f"down_{key}_lowest"] = (label, _end(w), local_step(ascending, w.last))
        no_impact = [w for w in down if w.label == "no impact"]
        if no_impact:
            last = no_impact[-1]
            ends["down_no_impact_from"] = ("no impact", _start(last), local_step(ascending, last.first))
    return ends


def end_orbits(config: RotorContinuationConfig, ends: dict, labelled) -> xr.Dataset:
    """The orbit of each end's window at the end's speed, by Newton's method from the nearest point of
    that window's branches: stability, largest multiplier modulus, and how much the sweep's transient
    shrinks a disturbance of it (|mu|^(transient periods / orbit period))."""
    c = config.continuation
    rows = []
    for name, (label, value, _step) in ends.items():
        candidates = [(abs(v - value), b, i) for lab, b in labelled if lab == label
                      for i, v in enumerate(b.parameter)
                      if label != "no impact" or b.orbits[i].n_events == 0]
        row = (math.nan, math.nan, math.nan, False)
        if candidates:
            _, b, i = min(candidates, key=lambda c: c[0])
            o = b.orbits[i]
            system = jeffcott_rotor(config.rotor_params(omega=value))
            n = round(o.period / _forcing_period(b.problem.at(b.parameter[i])))
            orbit = periodic_orbit(system, o.x0, n * _forcing_period(system), t0=o.t0, unknowns=ROTOR_STATES,
                                   mode0=o.mode0, rtol=c.rtol, atol=c.atol)
            if orbit.converged:
                mu = float(np.max(np.abs(orbit.multipliers)))
                row = (mu, mu ** (config.sweep.transient_periods / n), float(orbit.n_events), orbit.stable)
        rows.append(row)
    d = ("window_end",)
    return xr.Dataset({
        "end_label": _var(d, np.array([ends[k][0] for k in ends], dtype=str), "1", "the window the end is of"),
        "end_omega": _var(d, np.array([ends[k][1] for k in ends]), "rad/s", "window end: midway between the "
                          "window's extreme step and its neighbour's"),
        "end_step": _var(d, np.array([ends[k][2] for k in ends]), "rad/s", "sweep step at the window end"),
        "end_max_multiplier": _var(d, np.array([r[0] for r in rows]), "1",
                                   "largest multiplier modulus of the window's orbit there (NaN: none converged)"),
        "end_decay": _var(d, np.array([r[1] for r in rows]), "1",
                          "that modulus to the power transient periods / orbit period"),
        "end_events": _var(d, np.array([r[2] for r in rows]), "1", "events per period of that orbit"),
        "end_stable": _var(d, np.array([r[3] for r in rows], dtype=bool), "1", "that orbit is stable"),
    }, coords={"window_end": ("window_end", list(ends), {"units": "1", "long_name": "window end"})})


def _unmatched_why(ds: xr.Dataset, name: str, label: str, nearest: str) -> str:
    """Why an end has no located point within a step: what the window's orbit does there."""
    e = ds.sel(window_end=name)
    mu, decay = float(e["end_max_multiplier"]), float(e["end_decay"])
    transient = int(ds.attrs.get("transient_periods", 0))
    if not math.isfinite(mu):
        return f"unmatched: {nearest}; no {label} orbit converged at the end"
    if not bool(e["end_stable"]):
        return (f"unmatched: {nearest}; the {label} orbit at the end is unstable (largest multiplier modulus "
                f"{mu:.3f}): the sweep leaves it where it lost stability or never reached it")
    if decay > 1e-4:
        return (f"unmatched: {nearest}; the {label} orbit at the end is stable but slow: largest multiplier "
                f"modulus {mu:.3f}, so the sweep's {transient} transient periods shrink a disturbance only to "
                f"{decay:.2g} of itself and the step is not classified as settled (critical slowing down next "
                "to the located point)")
    return (f"unmatched: {nearest}; the {label} orbit at the end is stable (largest multiplier modulus {mu:.3f}, "
            f"a disturbance shrinks to {decay:.1e} over the transient): the sweep is on another attractor there "
            "(a coexisting one, or a slow departure from an orbit that has just lost its stability), and the "
            "window ends where that motion does, which no point of this branch marks")


@register
class RotorContinuation:
    id = "continuation.rotor"
    title = "Rotor orbits continued in spin speed: folds, period doublings and grazings at the sweep's window ends"
    Config = RotorContinuationConfig

    def quick_config(self) -> RotorContinuationConfig:
        return RotorContinuationConfig(
            segments=((80.9, 85.3, 0.05),),
            sweep=SweepSettings(transient_periods=150, sampling_periods=48, max_period=12, lyapunov_periods=0,
                                points_per_period=16),
            continuation=ContinuationSettings(step=0.15, max_step=0.8, max_points=10, rtol=1e-9, atol=1e-11,
                                              locate_tol=1e-6))

    def run(self, config: RotorContinuationConfig, *, workers: int) -> xr.Dataset:
        omegas = grid(config.segments)
        results = run_sweeps(config, omegas, "up-down", workers)
        labelled = branches(config, results["up"], (float(omegas[0]), float(omegas[-1])))
        branch_ds = branch_dataset(labelled)
        sweeps = sweeps_dataset(results)
        ds = sweeps.copy()
        ds.update(branch_ds)
        ds.update(end_orbits(config, window_ends(sweeps), labelled))
        w_g = grazing_speed(config.rig().params())
        ds["grazing_frequency"] = _var((), math.nan if w_g is None else w_g, "rad/s",
                                       "closed-form grazing frequency of the no-contact orbit (NaN: none)")
        ds.attrs = provenance(config) | branch_ds.attrs | {"transient_periods": config.sweep.transient_periods}
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        q: dict[str, Quantity] = {}
        kinds, where = ds["special_kind"].values, ds["special_omega"].values
        for name in ds["window_end"].values:
            label = str(ds["end_label"].sel(window_end=name).values)
            value, step = float(ds["end_omega"].sel(window_end=name)), float(ds["end_step"].sel(window_end=name))
            d = np.abs(where - value)
            j = int(np.argmin(d)) if d.size else -1
            located = float(where[j]) if j >= 0 else math.nan
            ok = bool(j >= 0 and d[j] <= step * (1 + 1e-6))
            nearest = (f"the nearest located point is a {kinds[j]} at {located:.4f} rad/s ({located - value:+.3f} "
                       "rad/s)" if j >= 0 else "no point was located")
            q[f"{name}_rad_s"] = Quantity(
                None, located, "rad/s", None, ok=ok,
                explanation=None if ok else _unmatched_why(ds, name, label, nearest),
                claim=f"{name.split('_')[0]}ward sweep: the {label} window's end at {value:.3f} rad/s lies within one "
                      f"sweep step ({step:.3g} rad/s) of a located fold, period doubling, Neimark-Sacker point or "
                      "grazing; value: the nearest located point")
        w_g = float(ds["grazing_frequency"])
        grazes = [float(o) for o, k, b in zip(where, kinds, ds["special_branch"].values)
                  if k == "grazing" and ds["branch_label"].values[ds["branch_index"].values == b][0] == "no impact"]
        located = min(grazes, key=lambda g: abs(g - w_g)) if grazes else math.nan
        q["no_impact_grazing_rad_s"] = Quantity(
            None, located, "rad/s", None, ok=bool(abs(located - w_g) <= GRAZING_CLAIM),
            claim=f"the no-impact branch's located grazing lies within {GRAZING_CLAIM:g} rad/s of the closed-form "
                  f"grazing speed {w_g:.6f} rad/s (rotor.linear)")
        return q

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        setup = setup_of(self, ds)
        fig = matplotlib.figure.Figure(figsize=(11, 8), layout="constrained")
        axes = fig.subplots(2, 1, sharex=True)
        for ax, name in zip(axes, ("up", "down")):
            if name not in ds["sweep"].values:
                continue
            sub = ds.sel(sweep=name)
            rplot.bifurcation_diagram(ax, ds["omega"].values, sub["x_r_sample"].values, kind=sub["kind"].values,
                                      title=f"{name}ward sweep (dots) and the continued branches "
                                            "(solid: stable, dashed: unstable)")
            cplot.branches(ax, ds["branch_index"].values, ds["branch_omega"].values, ds["branch_x_r_sample"].values,
                           ds["branch_stable"].values, scale=rplot.SCALE)
            cplot.special_points(ax, ds["special_kind"].values, ds["special_omega"].values, ds["special_x_r"].values,
                                 MARKERS, scale=rplot.SCALE)
        axes[-1].set_xlabel(r"$\omega$ [rad/s]")
        lo, hi = float(ds["omega"].min()), float(ds["omega"].max())
        axes[-1].set_xlim(lo, hi)
        fig.suptitle(setup.title("Table 5.3", "rotor branches of periodic orbits over the sweep"), fontsize=10)
        return fig
