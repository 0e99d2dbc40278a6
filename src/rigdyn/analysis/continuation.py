"""Continuation of periodic orbits of hybrid systems in one parameter, and their bifurcations.

:func:`continue_orbit` follows a periodic orbit of :mod:`rigdyn.analysis.shooting` (forced, or
autonomous on a Poincare section) by pseudo-arclength continuation: the unknowns are the orbit's
initial state (and an autonomous orbit's period) and the parameter; the tangent is the null vector of
the Jacobian ``[M - I, dF/dp]``, oriented by the previous one. Between two accepted points it looks for

- a *fold*, where the parameter's arclength derivative changes sign (a multiplier passes +1);
- a *period doubling*, where a real multiplier passes -1 (``det(M + I)`` changes sign), kept with its
  eigenvector, from which :func:`switch_branch` starts the period-doubled branch;
- a *Neimark-Sacker* point, where a complex pair crosses the unit circle (the product over pairs of
  ``mu_i mu_j - 1`` changes sign while a complex pair lies near the circle);
- a *grazing*, where an interior minimum of a guard's distance along a smooth segment reaches zero or
  the number of events per period changes.

Folds, period doublings and Neimark-Sacker points are located by the secant method (with bisection)
on their test function along the arc; grazings by bisection and the secant method in the parameter
on orbits of the side that does not touch the guard. The multiplier tests are applied only between
points with the same events per period: across a grazing the monodromy jumps, and a multiplier that
jumps past -1 there belongs to the grazing, not to a period doubling.

With ``stop_at`` the continuation ends at the first point of the named kinds, one point past it
(following a branch down to its fold, or a period-doubling cascade one doubling at a time).

The section time ``t0`` of a forced orbit moves when an event comes within 2 % of a period of it: the
orbit is then restarted at the middle of its longest event-free interval, since an event at the
section makes the flow's end point non-smooth in the unknowns.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Collection
from dataclasses import dataclass, field, replace

import numpy as np
import xarray as xr

import rigdyn
from rigdyn.analysis.shooting import (
    PeriodicOrbit,
    _fixed,
    _indices,
    _Problem,
    _section,
    floquet_multipliers,
    monodromy,
    periodic_orbit,
)
from rigdyn.core.system import System
from rigdyn.errors import ConfigError
from rigdyn.integrate.solve import solve

__all__ = [
    "Continuation",
    "Fold",
    "Grazing",
    "NeimarkSacker",
    "PeriodDoubling",
    "PeriodicOrbit",
    "continue_orbit",
    "floquet_multipliers",
    "monodromy",
    "periodic_orbit",
    "switch_branch",
]


@dataclass(frozen=True)
class Fold:
    """A located fold (saddle-node) of the branch: the parameter's value and the orbit there."""

    parameter: float
    orbit: PeriodicOrbit


@dataclass(frozen=True)
class PeriodDoubling:
    """A located period doubling: the parameter, the orbit, and the eigenvector of its multiplier -1
    (over all states, zero outside the unknowns; unit max norm)."""

    parameter: float
    orbit: PeriodicOrbit
    eigenvector: np.ndarray


@dataclass(frozen=True)
class NeimarkSacker:
    """A located Neimark-Sacker (torus) point: the parameter, the orbit, and the angle [rad] of the
    multiplier pair on the unit circle."""

    parameter: float
    orbit: PeriodicOrbit
    angle: float


@dataclass(frozen=True)
class Grazing:
    """A located grazing: the parameter where a guard's clearance reaches zero, and the orbit on the
    side that does not touch the guard; ``events_before`` are its events per period and
    ``events_after`` those of the orbit found on the other side (-1: none converged there)."""

    parameter: float
    orbit: PeriodicOrbit
    events_before: int
    events_after: int


KINDS = {"fold": "folds", "period doubling": "period_doublings", "neimark-sacker": "neimark_sackers",
         "grazing": "grazings"}
"""The kinds of special point, and the Continuation attribute that lists each."""


@dataclass(frozen=True)
class _Settings:
    step: float
    max_step: float
    min_step: float
    max_points: int
    tol: float
    max_iter: int
    locate_tol: float
    bounds: tuple[float, float]
    scale: np.ndarray  # of each unknown and of the parameter (the last), for the arclength
    stop_at: tuple[str, ...] = ()  # kinds of special point (KINDS) that end the continuation


@dataclass(frozen=True)
class Continuation:
    """A branch of periodic orbits from :func:`continue_orbit` or :func:`switch_branch`.

    Attributes
    ----------
    name, unit : str
        The parameter's name and unit.
    parameter : array (n_points,)
        Its values along the branch.
    orbits : list of PeriodicOrbit
        The orbit at each point.
    arclength : array (n_points,)
        Pseudo-arclength of each point.
    folds, period_doublings, neimark_sackers, grazings : list
        Located special points, in the order they were passed.
    stop_reason : str
        Why the continuation ended.
    """

    name: str
    unit: str
    parameter: np.ndarray
    orbits: list[PeriodicOrbit]
    arclength: np.ndarray
    folds: list[Fold] = field(default_factory=list)
    grazings: list[Grazing] = field(default_factory=list)
    stop_reason: str = ""
    state_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = ()
    system: System | None = None
    period_doublings: list[PeriodDoubling] = field(default_factory=list)
    neimark_sackers: list[NeimarkSacker] = field(default_factory=list)
    problem: _Problem | None = field(default=None, repr=False, compare=False)
    settings: _Settings | None = field(default=None, repr=False, compare=False)

    def special_points(self) -> list[tuple[str, float]]:
        """Every located point as (kind, parameter value), in the order of the parameter."""
        points = [(kind, p.parameter) for kind, attr in KINDS.items() for p in getattr(self, attr)]
        return sorted(points, key=lambda kp: kp[1])

    @property
    def stable(self) -> np.ndarray:
        """Whether each point's orbit is stable (bool array (n_points,))."""
        return np.array([o.stable for o in self.orbits], dtype=bool)

    def to_xarray(self) -> xr.Dataset:
        """The branch as a Dataset over ``point`` (and ``state``, ``multiplier``), with units; the
        located points as variables over ``fold``, ``period_doubling``, ``neimark_sacker`` and
        ``grazing``."""
        n = len(self.orbits)
        par = {"units": self.unit, "long_name": self.name}
        x0 = np.array([o.x0 for o in self.orbits]).reshape(n, len(self.state_names))
        mult = np.array([o.multipliers for o in self.orbits]).reshape(n, -1)
        located = {
            f"{attr[:-1]}_{self.name}": (attr[:-1], np.array([p.parameter for p in getattr(self, attr)]),
                                         par | {"long_name": f"{self.name} at a located {kind}"})
            for kind, attr in KINDS.items()
        }
        ds = xr.Dataset(
            {
                "x0": (("point", "state"), x0, {"units": ", ".join(self.state_units),
                                                  "long_name": "state at the start of the period"}),
                "t0": ("point", np.array([o.t0 for o in self.orbits]), {"units": "s", "long_name": "start time"}),
                "period": ("point", np.array([o.period for o in self.orbits]), {"units": "s", "long_name": "period"}),
                "multiplier_real": (("point", "multiplier"), mult.real,
                                    {"units": "1", "long_name": "Floquet multiplier, real part"}),
                "multiplier_imag": (("point", "multiplier"), mult.imag,
                                    {"units": "1", "long_name": "Floquet multiplier, imaginary part"}),
                "n_events": ("point", np.array([o.n_events for o in self.orbits], dtype=np.int64),
                             {"units": "1", "long_name": "located events per period"}),
                "stable": ("point", self.stable, {"units": "1", "long_name": "all multipliers inside the unit circle"}),
                "arclength": ("point", self.arclength, {"units": "1", "long_name": "pseudo-arclength"}),
            } | located,
            coords={
                self.name: ("point", self.parameter, par),
                "point": ("point", np.arange(n), {"units": "1", "long_name": "continuation point"}),
                "state": ("state", list(self.state_names), {"units": "1", "long_name": "state name"}),
                "multiplier": ("multiplier", np.arange(mult.shape[1]),
                               {"units": "1", "long_name": "multiplier index, largest modulus first"}),
            },
        )
        ds.attrs["stop_reason"] = self.stop_reason
        if self.system is not None:
            ds.attrs |= {"system": self.system.name, "parameters_at_start": json.dumps(self.system.params.as_dict()),
                         "parameter_units": "SI", "rigdyn_version": rigdyn.__version__}
        return ds

    def samples(self, times: Callable[[System, PeriodicOrbit], np.ndarray], points=None) -> np.ndarray:
        """States of orbits at given times of their period: ``times(system, orbit)`` gives times [s]
        in ``[orbit.t0, orbit.t0 + orbit.period)`` (e.g. the multiples of the forcing period there, for
        a stroboscopic diagram). ``points`` are (parameter value, orbit) pairs, default the branch's
        points; a located point's ``(p.parameter, p.orbit)`` works too. Returns an array
        (n_points, n_times, n_states), NaN-padded where an orbit has fewer times."""
        points = list(zip(self.parameter, self.orbits)) if points is None else list(points)
        out = []
        for value, orbit in points:
            s = self.problem.at(value)
            t = np.sort(np.asarray(times(s, orbit), dtype=np.float64))
            if t.size == 0:
                out.append(np.empty((0, orbit.x0.size)))
                continue
            sol = solve(s, orbit.x0, (orbit.t0, orbit.t0 + orbit.period), save_at=t, rtol=self.problem.rtol,
                        atol=self.problem.atol, mode0=orbit.mode0, z0=self.problem.z0, event_tol=1e-13)
            out.append(sol.x)
        width = max((a.shape[0] for a in out), default=0)
        result = np.full((len(out), width, len(self.state_names)), np.nan)
        for i, a in enumerate(out):
            result[i, :a.shape[0]] = a
        return result


# --- the predictor-corrector ----------------------------------------------------------------


# Arclength is measured in the unknowns divided by their scale (each state's largest magnitude along
# the start orbit, the period of an autonomous one, 1 for the parameter): a rotor's displacements are
# ~1e-4 m and its spin speed ~80 rad/s, and an unscaled step along a period-doubling eigenvector would
# move the state by metres. Tangents ``tau`` are unit vectors in the scaled unknowns.

def _scale(prob: _Problem, y: np.ndarray) -> np.ndarray:
    """Scale of each unknown and of the parameter (1) at the point ``y``."""
    n = y.size - 1
    s = prob.at(y[n])
    x, T = prob.state(y[:n], s)
    sol = solve(s, x, (prob.t0, prob.t0 + T), save_at=np.linspace(prob.t0, prob.t0 + T, 201), rtol=prob.rtol,
                atol=prob.atol, mode0=prob.mode0, z0=prob.z0, event_tol=1e-13)
    peak = np.max(np.abs(sol.x), axis=0) if sol.x.size else np.abs(x)
    scale = np.append(prob.unknowns_of(np.where(peak > 0, peak, 1.0), T), 1.0)
    return np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)


def _tangent(jac: np.ndarray, previous: np.ndarray | None, scale: np.ndarray) -> np.ndarray:
    tau = np.linalg.svd(jac * scale)[2][-1]
    if previous is not None and tau @ previous < 0:
        tau = -tau
    return tau


def _correct(prob: _Problem, y_ref, tau, ds, scale, tol, max_iter):
    """Newton corrector on F = 0 and tau . (y - y_ref) / scale = ds, from the predictor
    y_ref + ds scale tau."""
    y = y_ref + ds * scale * tau
    n = y.size - 1
    for it in range(1, max_iter + 1):
        try:
            f, jac = prob.jacobian(y[:n], y[n])
        except (RuntimeError, ValueError, ZeroDivisionError, np.linalg.LinAlgError):
            return None, it
        g = np.concatenate([f, [tau @ ((y - y_ref) / scale) - ds]])
        try:
            dy = np.linalg.solve(np.vstack([jac, tau / scale]), -g)
        except np.linalg.LinAlgError:
            return None, it
        y = y + dy
        if not np.all(np.isfinite(y)):
            return None, it
        if np.max(np.abs(dy)) < tol * (1 + np.max(np.abs(y))):
            return y, it
    return None, max_iter


def _nontrivial(mult: np.ndarray, autonomous: bool) -> np.ndarray:
    """The multipliers without the +1 along the flow of an autonomous orbit."""
    return np.delete(mult, np.argmin(np.abs(mult - 1.0))) if autonomous and mult.size else mult


def _doubling_test(mult: np.ndarray) -> float:
    """det(M + I): changes sign when a real multiplier passes -1."""
    return float(np.real(np.prod(mult + 1.0)))


def _torus_test(mult: np.ndarray) -> float:
    """prod over pairs of (mu_i mu_j - 1): changes sign when a pair's product passes 1."""
    i, j = np.triu_indices(mult.size, 1)
    return float(np.real(np.prod(mult[i] * mult[j] - 1.0)))


def continue_orbit(system: System, x0, parameter: str, *, period: float | Callable[[System], float],
                   bounds: tuple[float, float], value: float | None = None,
                   set_parameter: Callable[[System, float], System] | None = None, unknowns=None, section=None,
                   step: float = 0.01, max_step: float | None = None, min_step: float = 1e-6,
                   max_points: int = 200, direction: int = 1, unit: str = "1", t0: float = 0.0, shift=None,
                   mode0: str | None = None, z0=None, tol: float = 1e-10, max_iter: int = 12, rtol: float = 1e-11,
                   atol: float = 1e-12, locate_tol: float = 1e-9, stop_at: Collection[str] = ()) -> Continuation:
    """Pseudo-arclength continuation of a periodic orbit in the parameter ``parameter``.

    Parameters
    ----------
    system : System
        The model at the start value of the parameter.
    x0 : array (n_states,)
        Guess of the orbit's state at ``t0`` (corrected first).
    parameter : str
        Name of a field of ``system.params``, or of the parameter ``set_parameter`` sets.
    period : float or callable
        The period [s], or a function of the System giving it (``lambda s: 2 * pi / s.params.w``);
        with ``section`` the guess of the period at the start value.
    bounds : (float, float)
        The continuation stops when the parameter leaves this interval.
    value : float, optional
        Start value (default: the field ``parameter`` of ``system.params``); needed with
        ``set_parameter``.
    set_parameter : callable, optional
        ``set_parameter(system, value) -> System`` for a parameter that is not a field of
        ``system.params`` (a nested field, a nondimensional group); it must not change the
        start system at the start value.
    unknowns, section : optional
        As for :func:`periodic_orbit`; a section's value may move with the parameter (a callable).
    step, max_step, min_step : float
        Initial, largest and smallest arclength step (in the scaled unknowns (x0, parameter)).
    max_points : int
        Points at most.
    direction : int
        +1 to start towards larger values of the parameter, -1 towards smaller.
    unit : str
        The parameter's unit, for the Dataset.
    t0, shift, mode0, z0 :
        As for :func:`periodic_orbit`.
    tol, max_iter : float, int
        Newton tolerance and iterations of the corrector.
    rtol, atol : float
        Integration tolerances.
    locate_tol : float
        Tolerance of the located points (in the parameter for grazings, in arclength otherwise).
    stop_at : collection of str
        Kinds of special point (``"fold"``, ``"period doubling"``, ``"neimark-sacker"``,
        ``"grazing"``) at the first of which the continuation ends, one point past it; a fold
        also ends it where the parameter turns but the fold could not be located.

    Returns
    -------
    Continuation
        The points, the located special points, and why it stopped.
    """
    stop_at = _stop_kinds(stop_at)
    if direction not in (-1, 1):
        raise ConfigError("direction", direction, "-1 or +1")
    if set_parameter is None:
        if parameter not in system.params.names():
            raise ConfigError("parameter", parameter, f"one of {', '.join(system.params.names())} "
                              "(or a set_parameter function)")
        value = float(getattr(system.params, parameter))

        def set_parameter(s: System, v: float) -> System:
            return s.with_params(s.params.replace(**{parameter: v}))
    elif value is None:
        raise ConfigError("value", None, "the start value of the parameter set by set_parameter")
    lo, hi = map(float, bounds)
    value = float(value)
    if not lo <= value <= hi:
        raise ConfigError("bounds", bounds, f"an interval holding the start value {parameter} = {value}")
    x0 = np.array(x0, dtype=np.float64).ravel()
    shift = np.zeros(x0.size) if shift is None else np.asarray(shift, dtype=np.float64)
    period_of = period if callable(period) else (lambda s, T=float(period): T)
    idx = _indices(unknowns, x0.size)
    k, value_of = _section(section, idx, x0)
    prob = _Problem(system, parameter, set_parameter, period_of, float(t0), shift, x0, idx, mode0, z0, rtol, atol,
                    k, value_of)
    start = prob.unknowns_of(x0, period_of(system))
    n = start.size
    x = _fixed(prob, start, value, tol, max_iter)[0]
    if x is None:
        return Continuation(parameter, unit, np.array([value]), [prob.orbit(start, value, False)], np.zeros(1),
                            stop_reason="no periodic orbit converged at the start value",
                            state_names=system.state_names, state_units=tuple(s.unit for s in system.states),
                            system=system, problem=prob)
    y = np.concatenate([x, [value]])
    settings = _Settings(step, 10 * step if max_step is None else max_step, min_step, max_points, tol, max_iter,
                         locate_tol, (lo, hi), _scale(prob, y), stop_at)
    tau = _tangent(prob.jacobian(x, value)[1], None, settings.scale)
    if np.sign(tau[n]) != direction and tau[n] != 0:
        tau = -tau
    return _follow(prob, y, tau, settings, unit)


def switch_branch(branch: Continuation, point: PeriodDoubling, *, max_points: int | None = None,
                  bounds: tuple[float, float] | None = None, step: float | None = None,
                  stop_at: Collection[str] | None = None) -> Continuation:
    """The period-doubled branch born at ``point``, a period doubling located on ``branch``.

    The doubled problem (period 2T, shift doubled) has the period-T orbit as a solution too, and at the
    period doubling its Jacobian has a two-dimensional null space: the tangent of the period-T branch
    and the eigenvector of the multiplier -1. The continuation starts along the eigenvector, which
    leads onto the new branch on whichever side of the point it lies (super- or subcritical).

    Parameters
    ----------
    branch : Continuation
        The branch the point was located on (its problem and settings are reused).
    point : PeriodDoubling
        One of ``branch.period_doublings``.
    max_points, bounds, step, stop_at : optional
        Override the branch's settings (``stop_at`` as for :func:`continue_orbit`:
        ``("period doubling",)`` follows a cascade one doubling at a time).

    Returns
    -------
    Continuation
        The period-2T branch, starting at the period-doubling point.
    """
    if branch.problem is None or point not in branch.period_doublings:
        raise ConfigError("point", point.parameter, "a period doubling located on this branch")
    base = branch.problem
    orbit = point.orbit
    T = orbit.period
    doubled = replace(base, period=lambda s, f=base.period: 2.0 * f(s), shift=2.0 * base.shift, t0=orbit.t0,
                      base=orbit.x0.copy(), mode0=orbit.mode0)
    y = np.concatenate([doubled.unknowns_of(orbit.x0, 2.0 * T), [point.parameter]])
    old = branch.settings
    settings = replace(old, max_points=max_points or old.max_points, bounds=bounds or old.bounds,
                       step=step or old.step, scale=_scale(doubled, y),
                       stop_at=old.stop_at if stop_at is None else _stop_kinds(stop_at))
    tau = np.concatenate([doubled.unknowns_of(point.eigenvector, 0.0), [0.0]]) / settings.scale
    return _follow(doubled, y, tau / np.linalg.norm(tau), settings, branch.unit)


def _stop_kinds(stop_at: Collection[str]) -> tuple[str, ...]:
    kinds = (stop_at,) if isinstance(stop_at, str) else tuple(stop_at)
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        raise ConfigError("stop_at", unknown, f"kinds among {', '.join(repr(k) for k in KINDS)}")
    return kinds


def _stop_reason(found: dict, stop_at: tuple[str, ...], name: str) -> str:
    """Why the continuation ends at a located point of a kind in ``stop_at`` ("" if none is)."""
    for kind in stop_at:
        if found[KINDS[kind]]:
            return f"stopped at the {kind} at {name} = {found[KINDS[kind]][0].parameter:.12g}"
    return ""


def _follow(prob: _Problem, y: np.ndarray, tau: np.ndarray, s: _Settings, unit: str) -> Continuation:
    """The predictor-corrector loop from the point ``y`` along ``tau``, with the special points."""
    n = y.size - 1
    name = prob.name
    lo, hi = s.bounds
    autonomous = prob.section_index is not None
    orbits, values, arc = [prob.orbit(y[:n], y[n])], [y[n]], [0.0]
    found = {attr: [] for attr in KINDS.values()}
    ds = s.step
    n_jumps = 0
    located_from = -1
    turned = ""  # why a fold in stop_at ended it without a located fold
    reason = f"reached {s.max_points} points"
    while True:
        stop = _stop_reason(found, s.stop_at, name)
        if stop or len(orbits) >= s.max_points:
            reason = stop or reason
            break
        # a step that would leave the bounds ends on them: the system is not evaluated outside them
        p_next = y[n] + ds * s.scale[n] * tau[n]
        bound = hi if p_next > hi else lo if p_next < lo else None
        if bound is not None:
            ds = (bound - y[n]) / (s.scale[n] * tau[n])
            if ds < s.min_step:
                reason = f"reached the bound {name} = {bound:.12g}"
                break
            x_b, its = _fixed(prob, y[:n] + ds * s.scale[:n] * tau[:n], bound, s.tol, s.max_iter)
            y_new = None if x_b is None else np.append(x_b, bound)
        else:
            y_new, its = _correct(prob, y, tau, ds, s.scale, s.tol, s.max_iter)
        if y_new is None:
            if (orbits[-1].min_clearance < np.inf and located_from != len(orbits)
                    and not _grazings_near(found["grazings"], y[n], s.locate_tol)):
                located_from = len(orbits)  # once from each point, not at every smaller step
                g = _locate_grazing(prob, y, orbits[-1], y + ds * s.scale * tau, None, s.tol, s.max_iter,
                                    s.locate_tol)
                if g is not None:
                    _add_grazing(found["grazings"], g, s.locate_tol)
            ds /= 2
            if ds >= s.min_step:
                continue
            jumped = None
            if _grazings_near(found["grazings"], y[n], 1e-3) and len(found["grazings"]) > n_jumps:
                n_jumps = len(found["grazings"])
                jumped = _jump(prob, found["grazings"], y, tau, s)
            if jumped is None:
                reason = f"corrector failed at {name} = {y[n]:.12g} with the smallest step"
                break
            y_new, tau_new, its = jumped
            ds = s.step
            orbit_new = prob.orbit(y_new[:n], y_new[n], True, its)
        else:
            orbit_new = prob.orbit(y_new[:n], y_new[n], True, its)
            if orbit_new.n_events != orbits[-1].n_events and ds > 0.25 * s.step:
                ds /= 2  # approach a change of the events in short steps: a long one may land on another branch
                continue
            tau_new = _tangent(prob.jacobian(y_new[:n], y_new[n])[1], tau, s.scale)
            _detect(prob, found, y, tau, ds, orbits[-1], y_new, orbit_new, tau_new, s, autonomous)
            if "fold" in s.stop_at and tau_new[n] * tau[n] < 0 and not found["folds"]:
                turned = f"{name} turned between {y[n]:.12g} and {y_new[n]:.12g} (the fold not located)"
        orbits.append(orbit_new)
        values.append(y_new[n])
        arc.append(arc[-1] + ds)
        y, tau = y_new, tau_new
        if bound is not None and y_new is not None:
            reason = f"reached the bound {name} = {y[n]:.12g}"
            break
        if turned:
            reason = turned
            break
        moved = prob.retimed(y[:n], y[n], orbit_new.event_t)
        if moved is not None:
            prob, xu = moved
            y = np.concatenate([xu, [y[n]]])
            tau = _tangent(prob.jacobian(xu, y[n])[1], None, s.scale)
            if tau[n] * tau_new[n] < 0:
                tau = -tau
        if its <= 3:
            ds = min(ds * 1.5, s.max_step)
    system = prob.system
    return Continuation(name, unit, np.array(values), orbits, np.array(arc), found["folds"], found["grazings"],
                        reason, system.state_names, tuple(v.unit for v in system.states), system,
                        found["period_doublings"], found["neimark_sackers"], prob, s)


def _detect(prob, found, y, tau, ds, orbit, y_new, orbit_new, tau_new, s: _Settings, autonomous: bool) -> None:
    """Record the special points between the accepted points ``y`` and ``y_new``."""
    n = y.size - 1
    if orbit_new.n_events != orbit.n_events:
        if not _grazings_near(found["grazings"], y_new[n], 1e-3):
            g = _locate_grazing(prob, y, orbit, y_new, orbit_new, s.tol, s.max_iter, s.locate_tol)
            if g is not None:
                _add_grazing(found["grazings"], g, s.locate_tol)
        return
    if tau_new[n] * tau[n] < 0:
        y_f = _locate(prob, y, tau, ds, lambda ys: _tangent(prob.jacobian(ys[:n], ys[n])[1], tau, s.scale)[n], s)
        if y_f is not None:
            found["folds"].append(Fold(float(y_f[n]), prob.orbit(y_f[:n], y_f[n])))
        return  # a multiplier passes +1 at a fold; the other tests look for other multipliers

    def mults(ys):
        return _nontrivial(prob.multipliers(ys[:n], ys[n]), autonomous)

    before, after = _nontrivial(orbit.multipliers, autonomous), _nontrivial(orbit_new.multipliers, autonomous)
    if _doubling_test(before) * _doubling_test(after) < 0:
        y_pd = _locate(prob, y, tau, ds, lambda ys: _doubling_test(mults(ys)), s)
        if y_pd is not None:
            o = prob.orbit(y_pd[:n], y_pd[n])
            w, vecs = np.linalg.eig(o.monodromy)
            v = np.real(vecs[:, np.argmin(np.abs(w + 1.0))])
            full = np.zeros(o.x0.size)
            full[prob.idx] = v / np.max(np.abs(v))
            found["period_doublings"].append(PeriodDoubling(float(y_pd[n]), o, full))
    if _torus_test(before) * _torus_test(after) < 0:
        y_ns = _locate(prob, y, tau, ds, lambda ys: _torus_test(mults(ys)), s)
        if y_ns is not None:
            o = prob.orbit(y_ns[:n], y_ns[n])
            m = _nontrivial(o.multipliers, autonomous)
            pair = m[np.abs(m.imag) > 1e-8 * np.maximum(1.0, np.abs(m))]
            # a real pair whose product passes 1 (a neutral saddle) changes the test's sign too
            if pair.size and np.min(np.abs(np.abs(pair) - 1.0)) < 1e-4:
                angle = float(abs(np.angle(pair[np.argmin(np.abs(np.abs(pair) - 1.0))])))
                found["neimark_sackers"].append(NeimarkSacker(float(y_ns[n]), o, angle))


def _locate(prob, y, tau, ds, test: Callable[[np.ndarray], float], s: _Settings):
    """The point on the arc ``y + sigma tau`` (0 < sigma < ds, corrected) where ``test`` changes sign,
    by the secant method with a bisection safeguard; None if the corrector fails."""
    a, fa = 0.0, test(y)
    b, best = ds, None
    y_b, _ = _correct(prob, y, tau, ds, s.scale, s.tol, s.max_iter)
    if y_b is None:
        return None
    fb = test(y_b)
    best = y_b
    for _ in range(60):
        if abs(b - a) < s.locate_tol or fb == 0.0:
            break
        sigma = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not (min(a, b) < sigma < max(a, b)):
            sigma = 0.5 * (a + b)
        y_s, _its = _correct(prob, y, tau, sigma, s.scale, s.tol, s.max_iter)
        if y_s is None:
            return best
        f_s = test(y_s)
        best = y_s
        if np.sign(f_s) == np.sign(fa):
            a, fa = sigma, f_s
        else:
            b, fb = sigma, f_s
        if abs(f_s) < 1e-13:
            break
    return best


def _add_grazing(grazings: list[Grazing], g: Grazing, tol: float) -> None:
    """Record ``g`` unless the same grazing (within 1e3 tol in the parameter) is recorded."""
    if not _grazings_near(grazings, g.parameter, tol):
        grazings.append(g)


def _grazings_near(grazings: list[Grazing], value: float, tol: float) -> bool:
    return any(abs(g.parameter - value) < 1e3 * tol for g in grazings)


def _jump(prob, grazings, y, tau, s: _Settings):
    """Past the last grazing: an orbit at a fixed parameter a little beyond it (Newton from the
    grazing orbit), with a fresh tangent; None if none converges."""
    n = y.size - 1
    g = grazings[-1]
    sign = 1.0 if tau[n] >= 0 else -1.0
    for delta in (1e-4, 1e-3, 1e-2):
        value = g.parameter + sign * delta * (1 + abs(g.parameter))
        x = _fixed(prob, prob.unknowns_of(g.orbit.x0, g.orbit.period), value, s.tol, s.max_iter)[0]
        if x is not None:
            tau_new = _tangent(prob.jacobian(x, value)[1], None, s.scale)
            if tau_new[n] * sign < 0:
                tau_new = -tau_new
            return np.concatenate([x, [value]]), tau_new, 0
    return None


def _locate_grazing(prob, y_a, orbit_a, y_b, orbit_b, tol, max_iter, locate_tol):
    """Bisection in the parameter between a point ``a`` and a point ``b`` (None: no orbit found
    there), with secant steps on the clearance from the side of ``a`` while it has an interior
    minimum. Returns None when neither side has an interior minimum to follow."""
    n = y_a.size - 1
    side = orbit_a
    x_side, p_side = y_a[:n], y_a[n]
    other = y_b[n]
    if side.min_clearance == np.inf and orbit_b is not None and orbit_b.min_clearance < np.inf:
        side, x_side, p_side, other = orbit_b, y_b[:n], y_b[n], y_a[n]
    if side.min_clearance == np.inf:
        return None
    events_side, events_other = side.n_events, (orbit_b.n_events if side is orbit_a and orbit_b is not None
                                                else orbit_a.n_events if side is not orbit_a else -1)
    history = [(p_side, side.min_clearance)]
    for _ in range(80):
        trial = 0.5 * (p_side + other)
        if len(history) >= 2:
            (p1, c1), (p2, c2) = history[-2], history[-1]
            if c1 != c2:
                s = p2 - c2 * (p2 - p1) / (c2 - c1)
                if min(p_side, other) < s < max(p_side, other):
                    trial = s
        x_t = _fixed(prob, x_side, trial, tol, max_iter)[0]
        o_t = None if x_t is None else prob.orbit(x_t, trial)
        if o_t is not None and o_t.n_events == events_side and 0 <= o_t.min_clearance < np.inf:
            side, x_side, p_side = o_t, x_t, trial
            history.append((trial, o_t.min_clearance))
            if o_t.min_clearance < 1e-12:
                break
        else:
            other = trial
            history = history[-1:]
        if abs(other - p_side) < locate_tol:
            break
    return Grazing(float(p_side), side, events_side, events_other)
