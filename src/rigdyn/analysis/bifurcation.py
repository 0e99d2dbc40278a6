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
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from rigdyn.analysis.periodicity import classify_period
from rigdyn.core.system import System, Variable
from rigdyn.errors import ConfigError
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

    def __post_init__(self) -> None:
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
                 "classify_atol": o.classify_atol, "max_period": o.max_period}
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


def _step(system: System, params, x, mode, z, frequency, options: SweepOptions, idx, scales, angles,
          observables: Observables | None) -> dict:
    """Integrate, sample and classify one sweep step."""
    o = options
    sysp = system.with_params(params)
    T = 2 * math.pi / _frequency_of(params, frequency)
    ppp = o.points_per_period
    k = np.arange(o.transient_periods * ppp, (o.transient_periods + o.sampling_periods) * ppp + 1)
    save = T * k / ppp
    t_end = T * (o.transient_periods + o.sampling_periods)
    save[-1] = t_end
    sol = solve(sysp, x, (0.0, t_end), save_at=save, mode0=mode, z0=z, rtol=o.rtol, atol=o.atol,
                max_step=o.max_step, event_tol=o.event_tol)
    nx, ng = system.n_states, len(system.guards)
    res = {"status": int(sol.status), "samples": np.full((o.sampling_periods, nx), np.nan),
           "sample_mode": np.full(o.sampling_periods, -1), "kind": int(ResponseKind.FAILED), "period": -1,
           "residual": math.nan, "n_impacts": 0, "n_events": np.zeros(ng, dtype=int), "contact_fraction": math.nan,
           "maxima": {v.name: math.nan for v in (observables.variables if observables else ())},
           "lyapunov": math.nan, "x_final": np.full(nx, np.nan), "mode_final": -1,
           "z_final": np.full(len(system.discrete), np.nan)}
    if not sol.ok or sol.t.size != save.size:
        return res
    strobe = sol.x[ppp::ppp]
    res["samples"], res["sample_mode"] = strobe, sol.mode[ppp::ppp]
    window = sol.event_t >= T * o.transient_periods
    guards = sol.event_guard[window]
    res["n_events"] = np.bincount(guards, minlength=ng)[:ng]
    contact = np.array([system.mode_index(m) for m in o.contact_modes], dtype=int)
    impact = np.array([[g.name for g in system.guards].index(n) for n in o.impact_guards], dtype=int)
    into_contact = np.isin(sol.event_mode_after[window], contact)
    res["n_impacts"] = int(np.sum(np.isin(guards, impact) & into_contact))
    res["contact_fraction"] = float(np.mean(np.isin(sol.mode, contact)))
    if observables is not None:
        values = observables.function(sol.t, sol.x, sol.mode, params)
        res["maxima"] = {v.name: float(np.max(values[v.name])) for v in observables.variables}
    per = classify_period(strobe[:, idx] / scales, max_period=o.max_period, atol=o.classify_atol, rtol=0.0,
                          angles=angles)
    res["period"], res["residual"] = per.period, per.residual
    res["kind"] = int(_kind(per.is_periodic, res["n_impacts"], res["contact_fraction"]))
    res["x_final"], res["mode_final"], res["z_final"] = sol.x[-1].copy(), int(sol.mode[-1]), sol.z.copy()
    if not per.is_periodic and o.lyapunov_periods > 0:
        lam = stroboscopic_lyapunov(sysp, sol.x[-1], T, o.lyapunov_periods, mode0=system.mode_names[int(sol.mode[-1])],
                                    z0=sol.z, states=[system.state_names[i] for i in idx], scales=scales,
                                    d0=o.lyapunov_d0, max_step=o.max_step)
        res["lyapunov"] = lam
        if abs(lam) <= o.lyapunov_threshold:
            res["kind"] = int(ResponseKind.QUASI_PERIODIC)
        elif lam > o.lyapunov_threshold:
            res["kind"] = int(ResponseKind.CHAOTIC)
    return res


def _run_range(task: tuple) -> list[dict]:
    """Seed a range at its lead-in, continue through the lead-in, then record its own steps."""
    system, parameter, lead, values, seed, frequency, options, observables, mode0, z0 = task
    idx, scales, angles = _classify_indices(system, options)
    first = np.concatenate([lead, values])[0]
    params = system.params.replace(**{parameter: float(first)})
    x = np.asarray(seed(params) if callable(seed) else seed, dtype=float)
    mode, z = mode0, z0
    out = []
    for i, v in enumerate(np.concatenate([lead, values])):
        params = system.params.replace(**{parameter: float(v)})
        r = _step(system, params, x, mode, z, frequency, options, idx, scales, angles, observables)
        if i >= len(lead):
            out.append(r)
        if r["kind"] == ResponseKind.FAILED:  # nothing to continue from: reseed
            x = np.asarray(seed(params) if callable(seed) else seed, dtype=float)
            mode, z = mode0, z0
        else:
            x, mode, z = r["x_final"], system.mode_names[r["mode_final"]], r["z_final"]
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
    """Compile the integrator of the task's system with a one-period run from its seed."""
    system, parameter, lead, values, seed, frequency, options, observables, mode0, z0 = task
    params = system.params.replace(**{parameter: float(np.concatenate([lead, values])[0])})
    x = np.asarray(seed(params) if callable(seed) else seed, dtype=float)
    T = 2 * math.pi / _frequency_of(params, frequency)
    solve(system.with_params(params), x, (0.0, T), save_at=[T], mode0=mode0, z0=z0)


def _execute(tasks: list, workers: int) -> list[list[dict]]:
    if workers <= 1 or len(tasks) == 1:
        return [_run_range(t) for t in tasks]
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
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=context) as pool:
        return list(pool.map(_run_payload, payloads))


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
        range_index=range_index, observables=tuple(variables))


def _check_values(values) -> np.ndarray:
    v = np.asarray(values, dtype=float).ravel()
    if v.size < 1 or not np.all(np.isfinite(v)):
        raise ConfigError("values", values, "at least one finite parameter value")
    return v


def _check_split(n_ranges, lead_in, workers):
    for name, value, low in (("n_ranges", n_ranges, 1), ("lead_in", lead_in, 0), ("workers", workers, 1)):
        if int(value) != value or value < low:
            raise ConfigError(name, value, f"an integer >= {low}")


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
    values = _check_values(values)
    _check_split(n_ranges, lead_in, workers)
    options = options or SweepOptions()
    if parameter not in system.params.names():
        raise ConfigError("parameter", parameter, f"one of {', '.join(system.params.names())}")
    frequency = parameter if frequency is None else frequency
    _classify_indices(system, options)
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
    up = np.sort(_check_values(values))
    down = up[::-1].copy()
    _check_split(n_ranges, lead_in, workers)
    options = options or SweepOptions()
    if parameter not in system.params.names():
        raise ConfigError("parameter", parameter, f"one of {', '.join(system.params.names())}")
    frequency = parameter if frequency is None else frequency
    _classify_indices(system, options)
    common = (seed, frequency, options, observables, mode0, z0, n_ranges, lead_in)
    t_up = _tasks(system, parameter, up, *common)
    t_down = _tasks(system, parameter, down, *common)
    ranges = _execute(t_up + t_down, workers)
    return (_assemble(system, parameter, unit, "up", options, observables, up, ranges[:len(t_up)]),
            _assemble(system, parameter, unit, "down", options, observables, down, ranges[len(t_up):]))

