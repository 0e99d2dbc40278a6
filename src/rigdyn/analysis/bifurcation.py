"""Parameter sweeps of periodically forced hybrid systems: continuation, Poincaré samples, windows.

A sweep steps one parameter of a :class:`~rigdyn.core.system.System` whose forcing is periodic with an
angular frequency [rad/s] that is itself a parameter (often the swept one). At each step it integrates
``transient_periods`` forcing periods on the event-accurate integrator, then ``sampling_periods`` more,
taking the stroboscopic samples at t = 2 pi i / omega, counting the located events, evaluating optional
observables on a dense grid, and classifying the response with
:func:`rigdyn.analysis.periodicity.classify_period`: no contact, impacting period-n, persistent contact
(in a contact mode throughout, no impact: a rub), or unclassified, which the largest Lyapunov exponent
of the stroboscopic map refines into quasi-periodic (near zero) or chaotic (clearly positive). The next
step continues from the final state (time restarts at 0, so the section phase is the same at every step;
the system must therefore be periodic in t with the forcing period and keep no absolute times in its
state). Runs of equal classification are the response *windows* of the sweep.

Most of a sweep's steps settle on a cycle long before ``transient_periods``: with
``SweepOptions.settle_atol`` the transient ends once the stroboscopic samples have settled, and one
cycle of the orbit stands for the sampling window, so a settled step costs its settling time plus one
cycle instead of the whole transient and window. Steps that do not settle are integrated in full.

A sweep can be split into ranges run in parallel (processes): each range is seeded by ``seed(params)``
at ``lead_in`` steps before its first value and continues from there, so ranges after the first follow
the serial sweep only where the attractor they reach is the same one.

Design notes: only the public :func:`rigdyn.integrate.solve.solve` is used, so any System works; the rig
says which guards are impacts and which modes are contact (``impact_guards``, ``contact_modes``).
"""

from __future__ import annotations

import enum
import math
import multiprocessing
import pickle
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import xarray as xr

from rigdyn.analysis.periodicity import classify_period
from rigdyn.core.progress import Progress
from rigdyn.core.system import System, Variable
from rigdyn.errors import ConfigError
from rigdyn.integrate.solution import Solution
from rigdyn.integrate.solve import solve

__all__ = ["Observables", "ResponseKind", "SweepOptions", "SweepResult", "Window", "response_windows",
           "stroboscopic_lyapunov", "sweep", "sweep_up_down"]


class ResponseKind(enum.IntEnum):
    """Classification of one sweep step."""

    NO_IMPACT = 0  # periodic (period n), never in a contact mode
    IMPACTING = 1  # periodic (period n) with impacts
    PERSISTENT_CONTACT = 2  # periodic, in a contact mode throughout with no impact (a rub)
    UNCLASSIFIED = 3  # no period up to max_period (Lyapunov exponent not computed or inconclusive)
    QUASI_PERIODIC = 4  # not periodic, largest Lyapunov exponent near zero
    CHAOTIC = 5  # not periodic, largest Lyapunov exponent clearly positive
    FAILED = 6  # the integration did not succeed (status on the step)


def response_label(kind: int, period: int) -> str:
    """Words for a classification: ``"no impact"``, ``"period-3 impacting"``, ``"quasi-periodic"``..."""
    kind = ResponseKind(int(kind))
    if kind == ResponseKind.NO_IMPACT:
        return "no impact" if period == 1 else f"period-{period} no impact"
    if kind == ResponseKind.IMPACTING:
        return f"period-{period} impacting"
    if kind == ResponseKind.PERSISTENT_CONTACT:
        return f"period-{period} persistent contact"
    return kind.name.lower().replace("_", "-")


@dataclass(frozen=True)
class Observables:
    """Quantities evaluated on the dense grid of each step's sampling window; the sweep keeps their maxima.

    ``function(t, x, mode, params) -> {name: array (n,)}`` must be picklable (a module-level function)
    for parallel sweeps; ``variables`` give each name its unit and long name.
    """

    function: Callable
    variables: tuple[Variable, ...]


@dataclass(frozen=True)
class SweepOptions:
    """How each step is integrated, sampled and classified.

    Parameters
    ----------
    transient_periods, sampling_periods : int
        Forcing periods integrated before sampling, and sampled (one stroboscopic sample per period).
    points_per_period : int
        Dense output points per period in the sampling window, for observables and mode fractions.
    rtol, atol, max_step, event_tol : float
        Integrator settings (see :func:`rigdyn.integrate.solve.solve`); ``max_step`` [s], ``event_tol`` [s].
    classify_states : tuple of str, optional
        States compared by the classification (default: all).
    classify_scales : tuple of float, optional
        Scale of each classified state (its unit); samples are divided by it, so ``classify_atol`` is
        dimensionless. Default 1.
    classify_atol : float
        Tolerance of :func:`classify_period` on the scaled samples.
    max_period : int
        Largest period looked for (samples needed: 2 * max_period <= sampling_periods).
    angles : tuple of str
        Classified states that are angles [rad] (compared modulo 2 pi).
    impact_guards, contact_modes : tuple of str
        Guards whose crossings into a contact mode count as impacts, and the contact modes.
    lyapunov_periods : int
        Iterates of the stroboscopic map for the Lyapunov exponent of unclassified steps (0: off).
    lyapunov_threshold : float
        |lambda| per iterate below which a non-periodic step is quasi-periodic; above: chaotic.
    lyapunov_d0 : float
        Size of the Benettin perturbation in the scaled classified states.
    lyapunov_estimator : callable, optional
        ``f(system, x0, period, n_iterates, *, mode0, z0, states, scales, d0, max_step) -> lambda``, a
        drop-in for :func:`stroboscopic_lyapunov` (the default), e.g. a rig's twin system that integrates
        both copies in one compiled call (:data:`rigdyn.rotor.twin.ROTOR_TWIN`); picklable (module
        level) for parallel sweeps. If it also has a method ``window(system, x0, period, periods, *,
        save_at, mode0, z0, states, scales, d0, rtol, atol, max_step, event_tol) -> (Solution, lambda)``
        that integrates a sampling window together with the estimate over it, and ``lyapunov_periods
        == sampling_periods``, steps that did not settle (see ``settle_atol``) take their window and
        their exponent from that one run (the exponent over the window instead of after it).
    settle_atol : float, optional
        Ends the transient early once the orbit has settled on a cycle (None: never, every step
        integrates ``transient_periods`` and samples ``sampling_periods``). The transient runs in chunks;
        after each, the last ``settle_samples`` stroboscopic samples are classified: they have settled
        when they repeat with the classification's period n (n <= settle_samples // 2) to within
        ``settle_atol`` (scaled, like ``classify_atol``; well below it) while every shorter period
        misses ``classify_atol`` by a margin, so the rest of the transient could not change the
        classification. One more cycle (n periods) is then integrated with dense output, padded by
        fewer than n periods on each side so that it has the phase of the full procedure's window and
        the step ends on the same point of the cycle (the next step starts where it would have); when
        it continues the pattern, it is the step's sampling window: the ``sampling_periods`` samples,
        event counts, contact fraction and observable maxima are those of that cycle repeated (exact
        for the counts, to within ``settle_atol`` for the samples). Non-settling steps (chaotic,
        quasi-periodic, slowly converging or period > settle_samples // 2) run the full transient and
        window, as without this option.
    settle_samples : int
        Samples in the settle test (>= 4).
    """

    transient_periods: int = 300
    sampling_periods: int = 100
    points_per_period: int = 128
    rtol: float = 1e-9
    atol: float = 1e-12
    max_step: float = math.inf
    event_tol: float = 1e-12
    classify_states: tuple[str, ...] | None = None
    classify_scales: tuple[float, ...] | None = None
    classify_atol: float = 1e-6
    max_period: int = 24
    angles: tuple[str, ...] = ()
    impact_guards: tuple[str, ...] = ()
    contact_modes: tuple[str, ...] = ()
    lyapunov_periods: int = 0
    lyapunov_threshold: float = 0.01
    lyapunov_d0: float = 1e-7
    lyapunov_estimator: Callable | None = None
    settle_atol: float | None = None
    settle_samples: int = 16

    def __post_init__(self) -> None:
        if self.lyapunov_estimator is not None and not callable(self.lyapunov_estimator):
            raise ConfigError("SweepOptions.lyapunov_estimator", self.lyapunov_estimator, "a function or None")
        if self.settle_atol is not None and not (self.settle_atol > 0 and math.isfinite(self.settle_atol)):
            raise ConfigError("SweepOptions.settle_atol", self.settle_atol, "a number > 0 or None")
        if int(self.settle_samples) != self.settle_samples or self.settle_samples < 4:
            raise ConfigError("SweepOptions.settle_samples", self.settle_samples, "an integer >= 4")
        for name in ("transient_periods", "lyapunov_periods"):
            if int(getattr(self, name)) != getattr(self, name) or getattr(self, name) < 0:
                raise ConfigError(f"SweepOptions.{name}", getattr(self, name), "an integer >= 0")
        for name in ("sampling_periods", "points_per_period", "max_period"):
            if int(getattr(self, name)) != getattr(self, name) or getattr(self, name) < 1:
                raise ConfigError(f"SweepOptions.{name}", getattr(self, name), "an integer >= 1")
        if self.sampling_periods < 2 * self.max_period:
            raise ConfigError("SweepOptions.sampling_periods", self.sampling_periods,
                              f"at least 2 * max_period = {2 * self.max_period}")
        for name in ("rtol", "atol", "max_step", "event_tol", "classify_atol", "lyapunov_threshold",
                     "lyapunov_d0"):
            value = getattr(self, name)
            if not value > 0 or math.isnan(value):
                raise ConfigError(f"SweepOptions.{name}", value, "a number > 0")
        if self.classify_scales is not None:
            if self.classify_states is None or len(self.classify_scales) != len(self.classify_states):
                raise ConfigError("SweepOptions.classify_scales", self.classify_scales,
                                  "one scale > 0 per entry of classify_states")
            if not all(s > 0 for s in self.classify_scales):
                raise ConfigError("SweepOptions.classify_scales", self.classify_scales, "scales > 0")


@dataclass(frozen=True)
class Window:
    """A run of consecutive sweep steps with the same classification.

    ``first`` and ``last`` are the parameter values of its first and last steps in sweep order;
    ``before`` and ``after`` those of the neighbouring steps (NaN at the sweep's ends). The thesis
    writes an upward window as ``before < omega <= last``.
    """

    label: str
    kind: ResponseKind
    period: int
    first_index: int
    last_index: int
    first: float
    last: float
    before: float
    after: float

    @property
    def n_steps(self) -> int:
        return self.last_index - self.first_index + 1


def response_windows(values, kind, period) -> list[Window]:
    """Split a sweep (in sweep order) into windows of equal (kind, period)."""
    values = np.asarray(values, dtype=float)
    kind = np.asarray(kind, dtype=int)
    period = np.asarray(period, dtype=int)
    if not (values.shape == kind.shape == period.shape and values.ndim == 1):
        raise ConfigError("values/kind/period", (values.shape, kind.shape, period.shape), "1-D arrays of one length")
    out: list[Window] = []
    start = 0
    for i in range(1, values.size + 1):
        if i == values.size or kind[i] != kind[start] or period[i] != period[start]:
            out.append(Window(response_label(kind[start], period[start]), ResponseKind(int(kind[start])),
                              int(period[start]), start, i - 1, float(values[start]), float(values[i - 1]),
                              float(values[start - 1]) if start > 0 else math.nan,
                              float(values[i]) if i < values.size else math.nan))
            start = i
    return out


@dataclass
class SweepResult:
    """Everything a sweep recorded, one row per step in sweep order (SI, units of the system's states).

    Attributes
    ----------
    values : array (n,)
        Swept parameter values, in ``unit``.
    samples : array (n, sampling_periods, n_states)
        Stroboscopic samples at t = 2 pi i / omega after the transient.
    sample_mode : array (n, sampling_periods)
        Mode index at each sample.
    kind, period, residual : arrays (n,)
        Classification (:class:`ResponseKind`), period (-1 if none) and its normalised residual.
    n_impacts : array (n,)
        Impacts (impact-guard crossings into a contact mode) in the sampling window.
    n_events : array (n, n_guards)
        Located crossings of each guard in the sampling window.
    contact_fraction : array (n,)
        Fraction of the dense sampling grid spent in a contact mode.
    maxima : dict of name -> array (n,)
        Largest value of each observable over the sampling window.
    lyapunov : array (n,)
        Largest Lyapunov exponent of the stroboscopic map per iterate (NaN where not computed).
    status : array (n,)
        :class:`rigdyn.errors.Status` of each step's integration.
    x_final, mode_final, z_final : arrays
        State at the end of each step (the seed of the next one).
    range_index : array (n,)
        Which parallel range computed the step.
    transient : array (n,)
        Forcing periods integrated before the sampling window (``transient_periods`` unless the step
        settled early, see ``SweepOptions.settle_atol``).
    sampled : array (n,)
        Forcing periods integrated in the sampling window: ``sampling_periods``, or the one cycle that
        stands for them in a settled step.
    """

    system: System
    parameter: str
    unit: str
    direction: str
    options: SweepOptions
    values: np.ndarray
    samples: np.ndarray
    sample_mode: np.ndarray
    kind: np.ndarray
    period: np.ndarray
    residual: np.ndarray
    n_impacts: np.ndarray
    n_events: np.ndarray
    contact_fraction: np.ndarray
    maxima: dict[str, np.ndarray]
    lyapunov: np.ndarray
    status: np.ndarray
    x_final: np.ndarray
    mode_final: np.ndarray
    z_final: np.ndarray
    range_index: np.ndarray
    transient: np.ndarray
    sampled: np.ndarray
    observables: tuple[Variable, ...] = field(default=())

    def windows(self) -> list[Window]:
        """Windows of equal classification, in sweep order."""
        return response_windows(self.values, self.kind, self.period)

    def labels(self) -> list[str]:
        return [response_label(k, n) for k, n in zip(self.kind, self.period)]

    def to_xarray(self) -> xr.Dataset:
        """The sweep as a Dataset on dims (step, sample), with units and long names."""
        o = self.options
        st, ss = ("step",), ("step", "sample")
        data = {}
        for i, s in enumerate(self.system.states):
            name = s.long_name or s.name
            data[s.name + "_sample"] = _var(ss, self.samples[..., i], s.unit, f"stroboscopic samples of {name}")
            data[s.name + "_final"] = _var(st, self.x_final[:, i], s.unit, f"{name} at the end of the step")
        kinds = ", ".join(f"{k.value}={k.name}" for k in ResponseKind)
        data |= {
            "sample_mode": _var(ss, self.sample_mode, "1", "mode at the sample: " + ", ".join(self.system.mode_names)),
            "kind": _var(st, self.kind, "1", f"classification: {kinds}"),
            "period": _var(st, self.period, "1", "period in forcing periods (-1: none)"),
            "residual": _var(st, self.residual, "1", "normalised periodicity residual"),
            "n_impacts": _var(st, self.n_impacts, "1", f"impacts in {o.sampling_periods} sampled periods"),
            "contact_fraction": _var(st, self.contact_fraction, "1", "fraction of time in contact"),
            "lyapunov": _var(st, self.lyapunov, "1", "largest Lyapunov exponent of the stroboscopic map per period"),
            "status": _var(st, self.status, "1", "integration status code (rigdyn.errors.Status)"),
            "mode_final": _var(st, self.mode_final, "1", "mode at the end of the step"),
            "range_index": _var(st, self.range_index, "1", "parallel range of the step"),
            "transient_periods": _var(st, self.transient, "1", "forcing periods integrated before the sampling window"),
            "sampled_periods": _var(st, self.sampled, "1",
                                    "forcing periods integrated in the sampling window (one cycle if settled)"),
        }
        for k, g in enumerate(self.system.guards):
            data[f"n_{g.name}"] = _var(st, self.n_events[:, k], "1", f"{g.name} events in the sampling window")
        for v in self.observables:
            data[f"max_{v.name}"] = _var(st, self.maxima[v.name], v.unit,
                                         f"largest {v.long_name or v.name} over the sampling window")
        coords = {
            self.parameter: ("step", self.values, {"units": self.unit, "long_name": f"swept {self.parameter}"}),
            "step": ("step", np.arange(self.values.size), {"units": "1", "long_name": "step in sweep order"}),
            "sample": ("sample", np.arange(1, o.sampling_periods + 1),
                       {"units": "1", "long_name": "forcing period after the transient"}),
        }
        attrs = {"direction": self.direction, "transient_periods": o.transient_periods,
                 "sampling_periods": o.sampling_periods, "rtol": o.rtol, "atol": o.atol,
                 "max_step": o.max_step if math.isfinite(o.max_step) else -1.0, "event_tol": o.event_tol,
                 "classify_atol": o.classify_atol, "max_period": o.max_period,
                 "settle_atol": o.settle_atol if o.settle_atol is not None else -1.0,
                 "settle_samples": o.settle_samples}
        return xr.Dataset(data, coords=coords, attrs=attrs)


def _var(dims: tuple[str, ...], values, units: str, long_name: str) -> xr.Variable:
    return xr.Variable(dims, values, {"units": units, "long_name": long_name})


def _classify_indices(system: System, options: SweepOptions) -> tuple[np.ndarray, np.ndarray, list[int]]:
    names = options.classify_states or system.state_names
    for n in (*names, *options.angles):
        if n not in system.state_names:
            raise ConfigError("SweepOptions.classify_states", n, f"one of {', '.join(system.state_names)}")
    idx = np.array([system.state_names.index(n) for n in names])
    scales = np.ones(idx.size) if options.classify_scales is None else np.array(options.classify_scales, float)
    angles = [list(names).index(a) for a in options.angles]
    return idx, scales, angles


def _frequency_of(params, frequency) -> float:
    w = frequency(params) if callable(frequency) else getattr(params, frequency)
    if not (np.isfinite(w) and w > 0):
        raise ConfigError("frequency", w, "a forcing angular frequency > 0 [rad/s]")
    return float(w)


def stroboscopic_lyapunov(system: System, x0, period: float, n_iterates: int, *, mode0: str | None = None,
                          z0=None, states: Sequence[str] | None = None, scales=None, d0: float = 1e-7,
                          rtol: float = 1e-11, atol: float = 1e-14, max_step: float = math.inf,
                          event_tol: float = 1e-13) -> float:
    """Largest Lyapunov exponent of the stroboscopic map x -> phi_T(x), per iterate (Benettin).

    A copy of the trajectory displaced by ``d0`` (in the scaled ``states``) is integrated beside it one
    forcing period at a time and pulled back to distance ``d0`` after each; the exponent is the mean
    log growth per period. Both copies locate their own events, so the estimate includes the
    stretching at impacts. Time restarts at 0 each period (the system must be T-periodic).

    Parameters
    ----------
    system : System
        The model, with the parameter values of interest.
    x0 : array (n_states,)
        A state on the attractor (e.g. the end of a sweep step).
    period : float
        Forcing period T [s].
    n_iterates : int
        Periods averaged over.
    mode0, z0 : optional
        Mode name and discrete state of ``x0``.
    states, scales : optional
        States whose scaled distance is measured (default: all, scale 1).
    d0 : float
        Scaled separation of the two copies.
    rtol, atol, max_step, event_tol : float
        Integrator settings: tighter than the sweep's, since the copies are only ``d0`` apart.

    Returns
    -------
    float
        lambda [1/iterate]; NaN if an integration failed. Divide by T for 1/s.
    """
    names = list(states or system.state_names)
    idx = np.array([system.state_names.index(n) for n in names])
    sc = np.ones(idx.size) if scales is None else np.asarray(scales, dtype=float)
    ref = np.array(x0, dtype=float)
    direction = np.ones(idx.size) / math.sqrt(idx.size)
    pert = ref.copy()
    pert[idx] += d0 * direction * sc
    modes = [mode0, mode0]
    zs = [z0, z0]
    total = 0.0
    kw = dict(save_at=[period], rtol=rtol, atol=atol, max_step=max_step, event_tol=event_tol)
    for _ in range(int(n_iterates)):
        out = []
        for j, x in enumerate((ref, pert)):
            sol = solve(system, x, (0.0, period), mode0=modes[j], z0=zs[j], **kw)
            if not sol.ok:
                return math.nan
            out.append(sol)
            modes[j] = system.mode_names[int(sol.mode[-1])]
            zs[j] = sol.z
        ref, pert = out[0].x[-1].copy(), out[1].x[-1].copy()
        diff = (pert[idx] - ref[idx]) / sc
        d = float(np.linalg.norm(diff))
        if not d > 0:
            diff, d = direction * 1e-300, 1e-300  # coincident copies: restart along the first direction
        total += math.log(d / d0)
        pert[idx] = ref[idx] + (d0 / d) * diff * sc
    return total / int(n_iterates)


def _kind(periodic: bool, n_impacts: int, contact_fraction: float) -> ResponseKind:
    """Periodic steps are impacting (impacts counted), persistent contact (in contact throughout, no
    impact) or no impact (never in contact); contact entered before the window and left without a new
    impact is a transient, and stays unclassified like every non-periodic step."""
    if not periodic:
        return ResponseKind.UNCLASSIFIED
    if n_impacts > 0:
        return ResponseKind.IMPACTING
    if contact_fraction == 0.0:
        return ResponseKind.NO_IMPACT
    if contact_fraction == 1.0:
        return ResponseKind.PERSISTENT_CONTACT
    return ResponseKind.UNCLASSIFIED


# A settled cycle's shorter periods must miss classify_atol by this factor: the rest of the transient
# (a few settle_atol, far below classify_atol) cannot then bring one of them within the tolerance.
SETTLE_MARGIN = 2.0
# Transient chunks (forcing periods) between settle tests: at least this many, and growing with the
# periods integrated since the first chunk, so that a step that does not settle costs few calls.
SETTLE_CHUNK = 8
SETTLE_GROWTH = 3  # a later chunk is at least 1/SETTLE_GROWTH of the periods since the first
# The first chunk of a step is this fraction of the previous step's transient: neighbouring steps
# settle alike, and a hint that is too long shrinks geometrically from step to step.
SETTLE_HINT = 0.75


class _State(NamedTuple):
    """Where a step is: continuous state, mode name and discrete state."""

    x: np.ndarray
    mode: str | None
    z: np.ndarray | None


@dataclass(frozen=True)
class _Step:
    """What every step of a range shares: the system, the options and what the classification reads."""

    system: System
    options: SweepOptions
    observables: Observables | None
    idx: np.ndarray  # classified states
    scales: np.ndarray  # their units
    angles: list[int]  # which of them are angles
    contact: np.ndarray  # contact mode indices
    impact: np.ndarray  # impact guard indices

    @classmethod
    def of(cls, system: System, options: SweepOptions, observables: Observables | None) -> "_Step":
        idx, scales, angles = _classify_indices(system, options)
        contact = np.array([system.mode_index(m) for m in options.contact_modes], dtype=int)
        guards = [g.name for g in system.guards]
        impact = np.array([guards.index(n) for n in options.impact_guards], dtype=int)
        return cls(system, options, observables, idx, scales, angles, contact, impact)

    @property
    def states(self) -> list[str]:
        return [self.system.state_names[i] for i in self.idx]

    def scaled(self, x: np.ndarray) -> np.ndarray:
        """Classified states of samples ``x`` (m, n_states) in units of their scales."""
        return x[:, self.idx] / self.scales

    def classify(self, scaled: np.ndarray, max_period: int):
        return classify_period(scaled, max_period=max_period, atol=self.options.classify_atol, rtol=0.0,
                               angles=self.angles)


def _grid(T: float, skip: int, periods: int, ppp: int) -> np.ndarray:
    """Output times [s]: ``ppp`` per period over periods ``skip`` to ``skip + periods`` (both ends)."""
    save = T * np.arange(skip * ppp, (skip + periods) * ppp + 1) / ppp
    save[-1] = T * (skip + periods)  # exactly the end: rounding must not put it past the end of the run
    return save


def _integrate(system: System, state: _State, T: float, skip: int, periods: int, ppp: int,
               o: SweepOptions) -> Solution:
    """``skip + periods`` forcing periods from t = 0, saved ``ppp`` times per period over the last
    ``periods`` (from the window's start, inclusive, to its end)."""
    return solve(system, state.x, (0.0, T * (skip + periods)), save_at=_grid(T, skip, periods, ppp),
                 mode0=state.mode, z0=state.z, rtol=o.rtol, atol=o.atol, max_step=o.max_step,
                 event_tol=o.event_tol)


def _end_state(system: System, sol: Solution) -> _State:
    return _State(sol.x[-1].copy(), system.mode_names[int(sol.mode[-1])], sol.z.copy())


def _failed(step: _Step, status: int) -> dict:
    """The record of a step whose integration failed."""
    system, o = step.system, step.options
    nx, ng = system.n_states, len(system.guards)
    return {"status": int(status), "samples": np.full((o.sampling_periods, nx), np.nan),
            "sample_mode": np.full(o.sampling_periods, -1), "kind": int(ResponseKind.FAILED), "period": -1,
            "residual": math.nan, "n_impacts": 0, "n_events": np.zeros(ng, dtype=int), "contact_fraction": math.nan,
            "maxima": {v.name: math.nan for v in (step.observables.variables if step.observables else ())},
            "lyapunov": math.nan, "x_final": np.full(nx, np.nan), "mode_final": -1,
            "z_final": np.full(len(system.discrete), np.nan), "transient": 0, "sampled": 0}


def _window(step: _Step, params, sol: Solution, T: float, first: int, periods: int) -> dict:
    """Samples, event counts, contact fraction and observable maxima of a sampling window: ``periods``
    forcing periods from period ``first`` of the dense grid ``sol`` is saved on.

    A window shorter than ``sampling_periods`` is a settled cycle: the record is that of the cycle
    repeated over ``sampling_periods`` periods, as a window of them would have seen it.
    """
    o, system = step.options, step.system
    ppp, n_sampled, n_guards = o.points_per_period, o.sampling_periods, len(system.guards)
    grid = slice(first * ppp, (first + periods) * ppp + 1)
    t, x, mode = sol.t[grid], sol.x[grid], sol.mode[grid]
    strobe, strobe_mode = x[ppp::ppp].copy(), mode[ppp::ppp].copy()
    cycle = periods < n_sampled
    in_window = (sol.event_t >= t[0]) & ((sol.event_t < t[-1]) if cycle else True)
    event_t, guards = sol.event_t[in_window], sol.event_guard[in_window]
    impacts = np.isin(guards, step.impact) & np.isin(sol.event_mode_after[in_window], step.contact)
    counts = np.bincount(guards, minlength=n_guards)[:n_guards]
    n_impacts = int(np.sum(impacts))
    contact = np.isin(mode, step.contact)
    if cycle:
        repeats, rest = divmod(n_sampled, periods)
        in_rest = event_t < t[0] + rest * T  # the part of a cycle that ends the window
        counts = repeats * counts + np.bincount(guards[in_rest], minlength=n_guards)[:n_guards]
        n_impacts = repeats * n_impacts + int(np.sum(impacts[in_rest]))
        order = np.arange(n_sampled) % periods
        strobe, strobe_mode = strobe[order], strobe_mode[order]
        # the window's dense grid (n_sampled * ppp + 1 points) is the cycle's grid repeated
        contact = np.resize(contact[:-1], n_sampled * ppp + 1)
    maxima = {}
    if step.observables is not None:
        values = step.observables.function(t, x, mode, params)
        maxima = {v.name: float(np.max(values[v.name])) for v in step.observables.variables}
    return {"samples": strobe, "sample_mode": strobe_mode, "n_events": counts, "n_impacts": n_impacts,
            "contact_fraction": float(np.mean(contact)), "maxima": maxima}


def _settled_period(step: _Step, scaled: np.ndarray) -> int | None:
    """Period n of a cycle the last ``settle_samples`` samples have settled on (see SweepOptions)."""
    o = step.options
    if scaled.shape[0] < o.settle_samples:
        return None
    per = step.classify(scaled[-o.settle_samples:], o.settle_samples // 2)
    if not per.is_periodic or per.residual * o.classify_atol > o.settle_atol:
        return None
    if any(r <= SETTLE_MARGIN for r in per.residuals[:per.period - 1]):
        return None
    return per.period


def _chunk(done: int, first: int, o: SweepOptions) -> int:
    """Periods of the next transient chunk after ``done`` periods (``first``: the suggested first)."""
    first = max(first, o.settle_samples)
    n = first if done == 0 else max(SETTLE_CHUNK, (done - first) // SETTLE_GROWTH)
    return min(n, o.transient_periods - done)


def _settling_step(step: _Step, params, sysp: System, state: _State, T: float, first_chunk: int) -> dict:
    """A step with early settling: transient chunks until the samples settle, then one cycle."""
    o = step.options
    scaled = np.empty((0, step.idx.size))  # the stroboscopic samples so far, classified states scaled
    done = 0
    while True:
        period = _settled_period(step, scaled)
        if period is None and done >= o.transient_periods:
            return _unsettled_step(step, params, sysp, state, T, done)
        if period is None:
            n = _chunk(done, first_chunk, o)
            sol = _integrate(sysp, state, T, 0, n, 1, o)
            if not sol.ok or sol.t.size != n + 1:
                return _failed(step, sol.status)
            scaled = np.concatenate([scaled, step.scaled(sol.x[1:])])
            state, done = _end_state(step.system, sol), done + n
            continue
        # The cycle, in the phase of the full procedure: its window starts transient_periods (mod n)
        # and the step ends transient_periods + sampling_periods (mod n) periods after the step's start,
        # so the samples come in the same order and the next step starts from the same point of it.
        before, after = (o.transient_periods - done) % period, o.sampling_periods % period
        run = before + period + after
        sol = _integrate(sysp, state, T, 0, run, o.points_per_period, o)
        if not sol.ok or sol.t.size != run * o.points_per_period + 1:
            return _failed(step, sol.status)
        run_scaled = step.scaled(sol.x[o.points_per_period::o.points_per_period])
        confirm = step.classify(np.concatenate([scaled[-o.settle_samples:], run_scaled]),
                                min(o.max_period, (o.settle_samples + run) // 2))
        if confirm.period == period and confirm.residual * o.classify_atol <= o.settle_atol:
            record = _window(step, params, sol, T, before, period)
            return _classified(step, record, confirm, sol, done + before, period)
        # the run broke the pattern: it was more transient
        scaled = np.concatenate([scaled, run_scaled])
        state, done = _end_state(step.system, sol), done + run


def _unsettled_step(step: _Step, params, sysp: System, state: _State, T: float, transient: int) -> dict:
    """The full sampling window of a step that did not settle. Such a step is most likely not periodic
    and will need its Lyapunov exponent: when the estimator can integrate a window together with its
    estimate (a ``window`` method) over as many periods as the window has, it does both in one run."""
    o = step.options
    window = getattr(o.lyapunov_estimator, "window", None)
    if window is None or o.lyapunov_periods != o.sampling_periods:
        sol = _integrate(sysp, state, T, 0, o.sampling_periods, o.points_per_period, o)
        return _sampled_step(step, params, sysp, sol, T, transient)
    save = _grid(T, 0, o.sampling_periods, o.points_per_period)
    sol, lam = window(sysp, state.x, T, o.sampling_periods, save_at=save, mode0=state.mode, z0=state.z,
                      states=step.states, scales=step.scales, d0=o.lyapunov_d0, rtol=o.rtol, atol=o.atol,
                      max_step=o.max_step, event_tol=o.event_tol)
    return _sampled_step(step, params, sysp, sol, T, transient, lyapunov=lam)


def _sampled_step(step: _Step, params, sysp: System, sol: Solution, T: float, transient: int,
                  lyapunov: float | None = None) -> dict:
    """Classify a step from a full sampling window; a non-periodic one is refined by its Lyapunov
    exponent (``lyapunov``, or estimated from the window's end)."""
    o = step.options
    if not sol.ok or sol.t.size != o.sampling_periods * o.points_per_period + 1:
        return _failed(step, sol.status)
    record = _window(step, params, sol, T, 0, o.sampling_periods)
    per = step.classify(step.scaled(record["samples"]), o.max_period)
    record = _classified(step, record, per, sol, transient, o.sampling_periods)
    if not per.is_periodic and o.lyapunov_periods > 0:
        _refine(step, record, _estimate(step, record, sysp, T) if lyapunov is None else lyapunov)
    return record


def _classified(step: _Step, record: dict, per, sol: Solution, transient: int, sampled: int) -> dict:
    """Complete a window's record with its classification ``per`` and the end of the run ``sol``."""
    end = _end_state(step.system, sol)
    record |= {"status": int(sol.status), "period": per.period, "residual": per.residual,
               "kind": int(_kind(per.is_periodic, record["n_impacts"], record["contact_fraction"])),
               "lyapunov": math.nan, "x_final": end.x, "mode_final": step.system.mode_index(end.mode),
               "z_final": end.z, "transient": transient, "sampled": sampled}
    return record


def _estimate(step: _Step, record: dict, sysp: System, T: float) -> float:
    """The Lyapunov exponent of the stroboscopic map from the end of a step, per iterate."""
    o = step.options
    estimate = o.lyapunov_estimator or stroboscopic_lyapunov
    mode = step.system.mode_names[record["mode_final"]]
    return estimate(sysp, record["x_final"], T, o.lyapunov_periods, mode0=mode, z0=record["z_final"],
                    states=step.states, scales=step.scales, d0=o.lyapunov_d0, max_step=o.max_step)


def _refine(step: _Step, record: dict, lam: float) -> None:
    """Refine a non-periodic step into quasi-periodic or chaotic by its Lyapunov exponent."""
    o = step.options
    record["lyapunov"] = lam
    if abs(lam) <= o.lyapunov_threshold:
        record["kind"] = int(ResponseKind.QUASI_PERIODIC)
    elif lam > o.lyapunov_threshold:
        record["kind"] = int(ResponseKind.CHAOTIC)


def _step(step: _Step, params, state: _State, frequency, first_chunk: int = 0) -> dict:
    """Integrate, sample and classify one sweep step from ``state``."""
    o = step.options
    sysp = step.system.with_params(params)
    T = 2 * math.pi / _frequency_of(params, frequency)
    if o.settle_atol is not None:
        return _settling_step(step, params, sysp, state, T, first_chunk)
    # one call for the transient and the window, saved on the window's dense grid only
    sol = _integrate(sysp, state, T, o.transient_periods, o.sampling_periods, o.points_per_period, o)
    return _sampled_step(step, params, sysp, sol, T, o.transient_periods)


def _seed_state(seed, params, mode0, z0) -> _State:
    return _State(np.asarray(seed(params) if callable(seed) else seed, dtype=float), mode0, z0)


def _run_range(task: tuple, progress: Progress | None = None) -> list[dict]:
    """Seed a range at its lead-in, continue through the lead-in, then record its own steps (each
    counted on ``progress``)."""
    system, parameter, lead, values, seed, frequency, options, observables, mode0, z0 = task
    step = _Step.of(system, options, observables)
    steps = np.concatenate([lead, values])
    state = _seed_state(seed, system.params.replace(**{parameter: float(steps[0])}), mode0, z0)
    out = []
    first_chunk = 0  # from the previous step's settling time (0: none)
    for i, v in enumerate(steps):
        params = system.params.replace(**{parameter: float(v)})
        r = _step(step, params, state, frequency, first_chunk)
        if i >= len(lead):
            out.append(r)
            if progress is not None:
                progress.update()
        if r["kind"] == ResponseKind.FAILED:  # nothing to continue from: reseed
            state = _seed_state(seed, params, mode0, z0)
            first_chunk = 0
        else:
            state = _State(r["x_final"], system.mode_names[r["mode_final"]], r["z_final"])
            settled = r["sampled"] < options.sampling_periods
            first_chunk = int(SETTLE_HINT * r["transient"]) if settled else 0
    return out


def _tasks(system, parameter, values, seed, frequency, options, observables, mode0, z0, n_ranges, lead_in):
    bounds = np.linspace(0, values.size, n_ranges + 1).round().astype(int)
    tasks = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        if b <= a:
            continue
        lead = values[max(0, a - lead_in):a] if a > 0 else values[:0]
        tasks.append((system, parameter, lead, values[a:b], seed, frequency, options, observables, mode0, z0))
    return tasks


def _warm_up(task: tuple) -> None:
    """Compile the integrator of the task's system, and the Lyapunov estimator's, with one-period runs
    from its seed."""
    system, parameter, lead, values, seed, frequency, options, observables, mode0, z0 = task
    params = system.params.replace(**{parameter: float(np.concatenate([lead, values])[0])})
    x = np.asarray(seed(params) if callable(seed) else seed, dtype=float)
    T = 2 * math.pi / _frequency_of(params, frequency)
    sysp = system.with_params(params)
    solve(sysp, x, (0.0, T), save_at=[T], mode0=mode0, z0=z0)
    if options.lyapunov_periods > 0 and options.lyapunov_estimator is not None:
        idx, scales, _ = _classify_indices(system, options)
        options.lyapunov_estimator(sysp, x, T, 1, mode0=mode0, z0=z0, states=[system.state_names[i] for i in idx],
                                   scales=scales, d0=options.lyapunov_d0, max_step=options.max_step)


def _execute(tasks: list, workers: int) -> list[list[dict]]:
    total = sum(len(t[3]) for t in tasks)  # the sweep steps recorded (lead-ins not counted)
    if workers <= 1 or len(tasks) == 1:
        with Progress("sweep", total, "step") as progress:
            return [_run_range(t, progress) for t in tasks]
    # fork (where available) lets the workers inherit the integrator compiled here once, first
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else None)
    if "fork" in methods:
        _warm_up(tasks[0])
    # Pickled here, before the workers fork: pickling gives each numba kernel its serialisation id,
    # which the forked workers then inherit, so unpickling finds the very same kernels (and their
    # compiled integrator). Pickled by the pool's feeder thread after the fork, the kernels would be
    # rebuilt as new objects in each worker and the integrator compiled again there (~10 s).
    payloads = [pickle.dumps(t) for t in tasks]
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=context) as pool, \
            Progress("sweep", total, "step") as progress:
        futures = {pool.submit(_run_payload, p): len(t[3]) for p, t in zip(payloads, tasks)}
        for future in as_completed(futures):
            future.result()  # a failed range fails the sweep now, not after the others
            progress.update(futures[future])  # a worker's steps are counted when its range is done
        return [f.result() for f in futures]


def _run_payload(payload: bytes) -> list[dict]:
    return _run_range(pickle.loads(payload))


def _assemble(system, parameter, unit, direction, options, observables, values, ranges) -> SweepResult:
    rows = [r for rng in ranges for r in rng]
    range_index = np.concatenate([np.full(len(rng), i) for i, rng in enumerate(ranges)])
    stack = lambda key, dtype=float: np.array([r[key] for r in rows], dtype=dtype)  # noqa: E731
    variables = observables.variables if observables else ()
    return SweepResult(
        system=system, parameter=parameter, unit=unit, direction=direction, options=options,
        values=values, samples=stack("samples"), sample_mode=stack("sample_mode", int), kind=stack("kind", int),
        period=stack("period", int), residual=stack("residual"), n_impacts=stack("n_impacts", int),
        n_events=stack("n_events", int).reshape(len(rows), len(system.guards)),
        contact_fraction=stack("contact_fraction"),
        maxima={v.name: np.array([r["maxima"][v.name] for r in rows]) for v in variables},
        lyapunov=stack("lyapunov"), status=stack("status", int), x_final=stack("x_final"),
        mode_final=stack("mode_final", int), z_final=stack("z_final").reshape(len(rows), len(system.discrete)),
        range_index=range_index, transient=stack("transient", int), sampled=stack("sampled", int),
        observables=tuple(variables))


def _checked(system: System, parameter: str, values, frequency, options, n_ranges, lead_in, workers):
    """A sweep's values (array), forcing frequency and options, checked (ConfigError naming the
    argument otherwise)."""
    v = np.asarray(values, dtype=float).ravel()
    if v.size < 1 or not np.all(np.isfinite(v)):
        raise ConfigError("values", values, "at least one finite parameter value")
    for name, value, low in (("n_ranges", n_ranges, 1), ("lead_in", lead_in, 0), ("workers", workers, 1)):
        if int(value) != value or value < low:
            raise ConfigError(name, value, f"an integer >= {low}")
    if parameter not in system.params.names():
        raise ConfigError("parameter", parameter, f"one of {', '.join(system.params.names())}")
    options = options or SweepOptions()
    _classify_indices(system, options)
    return v, parameter if frequency is None else frequency, options


def sweep(system: System, parameter: str, values, seed, *, frequency: str | Callable | None = None,
          unit: str = "", options: SweepOptions | None = None, observables: Observables | None = None,
          mode0: str | None = None, z0=None, n_ranges: int = 1, lead_in: int = 5, workers: int = 1) -> SweepResult:
    """Sweep one parameter with continuation, in the order of ``values``.

    Parameters
    ----------
    system : System
        The model; its other parameters stay at ``system.params``.
    parameter : str
        Name of the swept field of ``system.params``.
    values : array (n,)
        Parameter values in sweep order (ascending for an upward sweep), in ``unit``.
    seed : array (n_states,) or callable
        Initial state of the first step, or ``seed(params) -> state`` (called at the start of each range
        and after a failed step).
    frequency : str or callable, optional
        The forcing angular frequency [rad/s]: a parameter name or ``frequency(params)``; default
        ``parameter`` (the swept parameter is the frequency).
    unit : str
        Unit of the parameter, for outputs.
    options : SweepOptions, optional
        Integration, sampling and classification settings.
    observables : Observables, optional
        Quantities whose maxima over each sampling window are recorded.
    mode0, z0 : optional
        Initial mode and discrete state of each seed.
    n_ranges, lead_in, workers : int
        Split the sweep into ``n_ranges`` consecutive ranges run on up to ``workers`` processes; each
        range after the first starts from ``seed`` ``lead_in`` steps before its first value.

    Returns
    -------
    SweepResult
    """
    values, frequency, options = _checked(system, parameter, values, frequency, options, n_ranges, lead_in, workers)
    tasks = _tasks(system, parameter, values, seed, frequency, options, observables, mode0, z0, n_ranges, lead_in)
    ranges = _execute(tasks, workers)
    direction = "up" if values.size > 1 and np.all(np.diff(values) > 0) else (
        "down" if values.size > 1 and np.all(np.diff(values) < 0) else "custom")
    return _assemble(system, parameter, unit, direction, options, observables, values, ranges)


def sweep_up_down(system: System, parameter: str, values, seed, *, frequency: str | Callable | None = None,
                  unit: str = "", options: SweepOptions | None = None, observables: Observables | None = None,
                  mode0: str | None = None, z0=None, n_ranges: int = 1, lead_in: int = 5,
                  workers: int = 1) -> tuple[SweepResult, SweepResult]:
    """An upward and a downward sweep over the same values, all their ranges run in one pool.

    ``values`` are sorted ascending for the upward sweep and descending for the downward one; each
    direction is split into ``n_ranges`` ranges (see :func:`sweep`). Returns ``(up, down)``.
    """
    values, frequency, options = _checked(system, parameter, values, frequency, options, n_ranges, lead_in, workers)
    up = np.sort(values)
    down = up[::-1].copy()
    common = (seed, frequency, options, observables, mode0, z0, n_ranges, lead_in)
    t_up = _tasks(system, parameter, up, *common)
    t_down = _tasks(system, parameter, down, *common)
    ranges = _execute(t_up + t_down, workers)
    return (_assemble(system, parameter, unit, "up", options, observables, up, ranges[:len(t_up)]),
            _assemble(system, parameter, unit, "down", options, observables, down, ranges[len(t_up):]))

