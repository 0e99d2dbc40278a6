"""Periodic orbits of forced hybrid systems, their monodromy and their continuation in one parameter.

A periodic orbit of period T solves ``flow(x0, T) = x0 + shift`` (``shift`` lets an angle advance by
2 pi per period, as a rotating pendulum does), where the flow is :func:`rigdyn.solve` with its guard
crossings located. Newton's method on x0 (:func:`periodic_orbit`) uses the monodromy matrix
(:func:`monodromy`): the product, along the orbit, of the variational flow of each smooth segment
between two events and the saltation matrix of each event (Leine and Nijmeijer 2004, Eq. 7.36)::

    S = DR + (f+ - DR f- - dR/dt) grad(g)^T / (grad(g) . f- + dg/dt)

for the guard ``g(t, x) = 0`` that fired, its reset ``R``, and the vector fields ``f-`` before and
``f+`` after the event. The variational equations of a segment are integrated with SciPy's DOP853
next to the state, with the Jacobian of the mode's vector field by central differences; the
gradients of guards and resets are central differences too, since a ``System`` gives them as
compiled functions only. Each state's difference step is scaled by its largest magnitude along the
orbit, not by 1 + |x|: in SI a rotor's displacement is ~1e-4 m, and a step of 1e-6 m across a
contact whose penetration is ~1e-5 m puts an error of 2e-4 into the monodromy. The eigenvalues of the monodromy are the Floquet multipliers.

:func:`continue_orbit` follows an orbit in one parameter by pseudo-arclength continuation (unknowns
x0 and the parameter, the tangent the null vector of the Jacobian ``[M - I, dF/dp]``, oriented by
the previous one) and reports two kinds of special point:

- a *fold*, where the parameter's arclength derivative changes sign, located by the secant method
  on that derivative along the arc (a multiplier passes +1 there);
- a *grazing*, where an interior minimum of a guard's distance along a smooth segment reaches zero
  or the number of events per period changes, located by bisection and the secant method in the
  parameter on orbits of the side that does not touch the guard.

States that only carry the forcing (its phase and rate) or running integrals are left out of the
unknowns (``unknowns``); a parameter that is not a field of ``system.params`` (a nested field, a
nondimensional group) is set by a function (``set_parameter``). Systems with delays or a ``sample``
kernel are refused: their state is not the vector x.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from scipy.integrate import solve_ivp

import rigdyn
from rigdyn.core.system import System
from rigdyn.errors import ConfigError
from rigdyn.integrate.solve import solve

__all__ = [
    "Continuation",
    "Fold",
    "Grazing",
    "PeriodicOrbit",
    "continue_orbit",
    "floquet_multipliers",
    "monodromy",
    "periodic_orbit",
]

_FD = 6e-6  # relative step of central differences: eps^(1/3), truncation and rounding ~ 4e-11


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit found by shooting.

    Attributes
    ----------
    x0 : array (n_states,)
        State at ``t0`` (units of ``system.states``).
    t0, period : float
        Start time and period [s].
    monodromy : array (n_states, n_states)
        Derivative of ``flow(x0, period)`` with respect to x0, saltations included.
    multipliers : array (n_states,) complex
        Floquet multipliers, largest modulus first.
    n_events : int
        Located guard crossings per period.
    event_t : array (n_events,)
        Their times [s].
    min_clearance : float
        Smallest interior minimum, over the smooth segments, of the distance of a guard from firing
        (``g`` for direction -1, ``-g`` for +1, ``|g|`` for 0); inf if there is none.
    residual : float
        Max norm of ``flow(x0, period) - x0 - shift``.
    converged : bool
        Whether Newton's method reached the tolerance.
    iterations : int
        Newton iterations.
    autonomous : bool
        Found on a Poincare section with the period as an unknown (``section``).
    """

    x0: np.ndarray
    t0: float
    period: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    n_events: int
    event_t: np.ndarray
    min_clearance: float
    residual: float
    converged: bool
    iterations: int
    autonomous: bool = False

    @property
    def stable(self) -> bool:
        """All multipliers inside the unit circle (for an autonomous orbit, all but the multiplier
        +1 along the flow, the one nearest +1)."""
        mult = self.multipliers
        if self.autonomous:
            mult = np.delete(mult, np.argmin(np.abs(mult - 1.0)))
        return bool(np.all(np.abs(mult) < 1.0))


@dataclass(frozen=True)
class Fold:
    """A located fold (saddle-node) of the branch: the parameter's value and the orbit there."""

    parameter: float
    orbit: PeriodicOrbit


@dataclass(frozen=True)
class Grazing:
    """A located grazing: the parameter where a guard's clearance reaches zero, and the orbit on the
    side that does not touch the guard; ``events_before`` are its events per period and
    ``events_after`` those of the orbit found on the other side (-1: none converged there)."""

    parameter: float
    orbit: PeriodicOrbit
    events_before: int
    events_after: int


@dataclass(frozen=True)
class Continuation:
    """A branch of periodic orbits from :func:`continue_orbit`.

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
    folds, grazings : list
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

    def to_xarray(self) -> xr.Dataset:
        """The branch as a Dataset over ``point`` (and ``state``, ``multiplier``), with units; the
        located folds and grazings as variables over ``fold`` and ``grazing``."""
        n = len(self.orbits)
        par = {"units": self.unit, "long_name": self.name}
        x0 = np.array([o.x0 for o in self.orbits]).reshape(n, len(self.state_names))
        mult = np.array([o.multipliers for o in self.orbits]).reshape(n, -1)
        ds = xr.Dataset(
            {
                "x0": (("point", "state"), x0, {"units": ", ".join(self.state_units),
                                                  "long_name": "state at the start of the period"}),
                "period": ("point", np.array([o.period for o in self.orbits]), {"units": "s", "long_name": "period"}),
                "multiplier_real": (("point", "multiplier"), mult.real,
                                    {"units": "1", "long_name": "Floquet multiplier, real part"}),
                "multiplier_imag": (("point", "multiplier"), mult.imag,
                                    {"units": "1", "long_name": "Floquet multiplier, imaginary part"}),
                "n_events": ("point", np.array([o.n_events for o in self.orbits], dtype=np.int64),
                             {"units": "1", "long_name": "located events per period"}),
                "stable": ("point", np.array([o.stable for o in self.orbits]),
                           {"units": "1", "long_name": "all multipliers inside the unit circle"}),
                "arclength": ("point", self.arclength, {"units": "1", "long_name": "pseudo-arclength"}),
                "fold_" + self.name: ("fold", np.array([f.parameter for f in self.folds]),
                                      par | {"long_name": f"{self.name} at a fold"}),
                "grazing_" + self.name: ("grazing", np.array([g.parameter for g in self.grazings]),
                                         par | {"long_name": f"{self.name} at a grazing"}),
            },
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


# --- the vector fields, guards and resets of a System, called from Python ---------------------


class _Kernels:
    """Mode fields, guard conditions and resets of ``system`` as functions of (t, x)."""

    def __init__(self, system: System, z=None):
        if system.delays or system.sample is not None:
            raise ConfigError(f"{system.name}", "a system with delays or a sample kernel",
                              "a System whose state is x alone (no delays, no sample)")
        self.system = system
        self.p = system.params.to_array()
        self.z = np.zeros(len(system.discrete)) if z is None else np.array(z, dtype=np.float64)
        self.nu = len(system.inputs)
        self.xd = np.zeros(0)
        self.scale = np.ones(len(system.states))  # magnitude of each state, for difference steps
        self.time_scale = 1.0  # [s]

    def scaled_to(self, sol, period: float) -> _Kernels:
        """Difference steps from the trajectory ``sol``: each state's largest magnitude, the period."""
        peak = np.max(np.abs(sol.x), axis=0)
        self.scale = np.where(peak > 0, peak, 1.0)
        self.time_scale = float(period)
        return self

    def _u(self, t, x):
        u = np.zeros(self.nu)
        if self.system.input_law is not None:
            self.system.input_law(t, x, self.xd, self.z, self.p, u)
        return u

    def field(self, mode: int, t: float, x: np.ndarray) -> np.ndarray:
        dx = np.zeros_like(x)
        self.system.modes[mode].rhs(t, x, self._u(t, x), self.p, dx)
        return dx

    def jacobian(self, mode: int, t: float, x: np.ndarray) -> np.ndarray:
        return _central(lambda y: self.field(mode, t, y), x, self.scale)

    def condition(self, k: int, t: float, x: np.ndarray) -> float:
        return float(self.system.guards[k].condition(t, x, self._u(t, x), self.z, self.p))

    def reset(self, k: int, t: float, x: np.ndarray) -> np.ndarray:
        y = np.array(x, dtype=np.float64)
        reset = self.system.guards[k].reset
        if reset is not None:
            reset(t, y, self._u(t, x), self.z.copy(), self.p)
        return y


def _central(fn: Callable[[np.ndarray], np.ndarray], x: np.ndarray, scale: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    cols = []
    for j in range(x.size):
        h = _FD * max(abs(x[j]), scale[j])
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        cols.append((np.atleast_1d(fn(xp)) - np.atleast_1d(fn(xm))) / (2 * h))
    return np.column_stack(cols)


def _time_derivative(fn: Callable[[float], np.ndarray], t: float, time_scale: float) -> np.ndarray:
    h = _FD * time_scale
    return (np.atleast_1d(fn(t + h)) - np.atleast_1d(fn(t - h))) / (2 * h)


def _saltation(kernels: _Kernels, guard: int, t: float, x_before, x_after, mode_before: int,
              mode_after: int) -> np.ndarray:
    """Saltation matrix of one event (guard index ``guard`` firing at time ``t``)."""
    xb, xa = np.asarray(x_before, dtype=np.float64), np.asarray(x_after, dtype=np.float64)
    dr = _central(lambda y: kernels.reset(guard, t, y), xb, kernels.scale)
    dr_dt = _time_derivative(lambda s: kernels.reset(guard, s, xb), t, kernels.time_scale)
    grad = _central(lambda y: np.array([kernels.condition(guard, t, y)]), xb, kernels.scale)[0]
    dg_dt = _time_derivative(lambda s: np.array([kernels.condition(guard, s, xb)]), t, kernels.time_scale)[0]
    f_minus, f_plus = kernels.field(mode_before, t, xb), kernels.field(mode_after, t, xa)
    rate = grad @ f_minus + dg_dt
    if rate == 0.0:
        raise ZeroDivisionError(f"guard {kernels.system.guards[guard].name!r} crossed tangentially at t = {t}")
    return dr + np.outer(f_plus - dr @ f_minus - dr_dt, grad) / rate


def _segment_variation(kernels: _Kernels, mode: int, t_a: float, t_b: float, x_a: np.ndarray,
                       rtol: float, atol: float) -> np.ndarray:
    n = x_a.size
    if t_b <= t_a:
        return np.eye(n)

    def augmented(t, y):
        x, phi = y[:n], y[n:].reshape(n, n)
        return np.concatenate([kernels.field(mode, t, x), (kernels.jacobian(mode, t, x) @ phi).ravel()])

    y0 = np.concatenate([x_a, np.eye(n).ravel()])
    out = solve_ivp(augmented, (t_a, t_b), y0, method="DOP853", rtol=rtol, atol=atol)
    return out.y[n:, -1].reshape(n, n)


def _clearance(kernels: _Kernels, sol, mode_at) -> float:
    """Smallest interior minimum of the guards' distances from firing along the saved trajectory,
    refined by a fine re-solve around each candidate and a parabola."""
    system = kernels.system
    best = np.inf
    t, x = sol.t, sol.x
    for k, g in enumerate(system.guards):
        sign = -g.direction
        dist = np.array([kernels.condition(k, t[i], x[i]) for i in range(t.size)])
        dist = np.abs(dist) if sign == 0 else sign * dist
        active = np.ones(t.size, dtype=bool) if g.active_in is None else np.isin(
            mode_at, [system.mode_index(m) for m in g.active_in])
        for i in range(1, t.size - 1):
            if not (active[i] and dist[i] <= dist[i - 1] and dist[i] < dist[i + 1]):
                continue
            if np.any((sol.event_t > t[i - 1]) & (sol.event_t < t[i + 1])):
                continue  # a minimum at an event, not inside a smooth segment
            fine = np.linspace(t[i - 1], t[i + 1], 201)
            sub = solve(system, x[i - 1], (t[i - 1], t[i + 1]), save_at=fine, rtol=1e-12, atol=1e-13,
                        mode0=system.mode_names[int(mode_at[i - 1])], z0=kernels.z)
            d = np.array([kernels.condition(k, s, y) for s, y in zip(sub.t, sub.x)])
            d = np.abs(d) if sign == 0 else sign * d
            j = int(np.clip(np.argmin(d), 1, d.size - 2))
            a, b, c = d[j - 1], d[j], d[j + 1]
            curv = a - 2 * b + c
            best = min(best, b - (a - c) ** 2 / (8 * curv) if curv > 0 else b)
    return best


def monodromy(system: System, x0, period: float, *, t0: float = 0.0, mode0: str | None = None, z0=None,
              rtol: float = 1e-11, atol: float = 1e-12, n_save: int = 801):
    """Monodromy matrix of the flow over one period from ``x0``, with a saltation matrix per event.

    Parameters
    ----------
    system : System
        The model (no delays, no ``sample``).
    x0 : array (n_states,)
        State at ``t0``.
    period : float
        Time span [s].
    t0 : float
        Start time [s] (the phase of the forcing).
    mode0 : str, optional
        Initial mode.
    z0 : array, optional
        Discrete states (kept fixed).
    rtol, atol : float
        Tolerances of the event-accurate flow and of the variational equations.
    n_save : int
        Output points of the flow (used for the grazing clearance).

    Returns
    -------
    (array (n, n), Solution)
        The monodromy and the event-accurate trajectory it was computed along.
    """
    x0 = np.asarray(x0, dtype=np.float64)
    sol = solve(system, x0, (t0, t0 + period), save_at=np.linspace(t0, t0 + period, max(n_save, 33)), rtol=rtol,
                atol=atol, mode0=mode0, z0=z0, event_tol=1e-13)
    if not sol.ok:
        raise RuntimeError(f"flow from x0 = {x0}: {sol.status.name}: {sol.status.message}")
    kernels = _Kernels(system, z0).scaled_to(sol, period)
    mode = system.mode_index(mode0) if mode0 else 0
    m = np.eye(x0.size)
    t_a, x_a = t0, x0
    for i in range(sol.event_t.size):
        t_e, k = float(sol.event_t[i]), int(sol.event_guard[i])
        m = _segment_variation(kernels, mode, t_a, t_e, x_a, rtol, atol) @ m
        mode_after = int(sol.event_mode_after[i])
        m = _saltation(kernels, k, t_e, sol.event_x_before[i], sol.event_x_after[i], mode, mode_after) @ m
        t_a, x_a, mode = t_e, np.array(sol.event_x_after[i]), mode_after
    m = _segment_variation(kernels, mode, t_a, t0 + period, x_a, rtol, atol) @ m
    return m, sol


def floquet_multipliers(monodromy_matrix: np.ndarray) -> np.ndarray:
    """Eigenvalues of a monodromy matrix, largest modulus first."""
    ev = np.linalg.eigvals(np.asarray(monodromy_matrix))
    return ev[np.argsort(-np.abs(ev), kind="stable")]


def _orbit(system, x0, period, t0, mode0, z0, shift, rtol, atol, idx, converged=True, iterations=0,
           autonomous=False):
    m, sol = monodromy(system, x0, period, t0=t0, mode0=mode0, z0=z0, rtol=rtol, atol=atol)
    m = m[np.ix_(idx, idx)]
    residual = float(np.max(np.abs((sol.x[-1] - x0 - shift)[idx])))
    clearance = _clearance(_Kernels(system, z0), sol, sol.mode)
    return PeriodicOrbit(np.array(x0, dtype=np.float64), float(t0), float(period), m, floquet_multipliers(m),
                         int(sol.event_t.size), sol.event_t.copy(), clearance, residual, converged, iterations,
                         autonomous)


def _indices(unknowns, n: int) -> np.ndarray:
    if unknowns is None:
        return np.arange(n)
    idx = np.asarray(unknowns, dtype=np.int64).ravel()
    if idx.size == 0 or np.any(idx < 0) or np.any(idx >= n) or np.unique(idx).size != idx.size:
        raise ConfigError("unknowns", unknowns, f"distinct state indices in 0 .. {n - 1}")
    return idx


def _section(section, idx: np.ndarray, x0: np.ndarray):
    """``section=(k, value)`` as (k, function of the System giving the value), checked."""
    if section is None:
        return None, None
    try:
        k, value = section
        k = int(k)
    except (TypeError, ValueError):
        raise ConfigError("section", section, "(state index, value or function of the System)") from None
    if k not in idx:
        raise ConfigError("section", section, f"a state index among the unknowns {idx.tolist()}")
    if value is None:
        value = float(x0[k])
    return k, (value if callable(value) else (lambda s, v=float(value): v))


def periodic_orbit(system: System, x0, period: float, *, t0: float = 0.0, shift=None, unknowns=None,
                   section=None, mode0: str | None = None, z0=None, tol: float = 1e-10, max_iter: int = 20,
                   rtol: float = 1e-11, atol: float = 1e-12) -> PeriodicOrbit:
    """A periodic orbit ``flow(x0, period) = x0 + shift`` by Newton's method from the guess ``x0``.

    Parameters
    ----------
    system : System
        A forced (time-periodic) model of period ``period``, or an autonomous one with ``section``.
    x0 : array (n_states,)
        Guess, e.g. the state after a settled simulation, at a time ``t0`` modulo the period.
    period : float
        Period [s] of the forcing (or a multiple of it for a subharmonic orbit); with ``section``
        the guess of the period, which is then solved for.
    t0 : float
        Start time [s].
    shift : array (n_states,), optional
        Advance of the state per period (2 pi on an angle for a rotation); default zeros.
    unknowns : sequence of int, optional
        The states solved for and checked for periodicity (default all). The others keep their
        values in ``x0``: states that only carry the forcing (a phase, a rate) or integrals.
        The monodromy and multipliers are then those of this block.
    section : (int, float or callable), optional
        For an autonomous orbit (a self-excited limit cycle, whose period is not set by a forcing):
        the Poincare section ``x[k] = value`` that the orbit starts on. State ``k`` is then held at
        ``value`` (None: its value in ``x0``; a callable: a function of the System), and the period
        is an unknown. The multiplier +1 along the flow is left out of ``stable``.
    mode0, z0 :
        Initial mode and discrete states, as for :func:`rigdyn.solve`.
    tol : float
        Tolerance on the max norm of the Newton step and of the residual.
    max_iter : int
        Newton iterations at most.
    rtol, atol : float
        Integration tolerances.

    Returns
    -------
    PeriodicOrbit
        ``converged`` says whether the tolerance was reached.
    """
    if not period > 0:
        raise ConfigError("period", period, "a number > 0 [s]")
    x = np.array(x0, dtype=np.float64).ravel()
    shift = np.zeros(x.size) if shift is None else np.asarray(shift, dtype=np.float64)
    idx = _indices(unknowns, x.size)
    k, value_of = _section(section, idx, x)
    prob = _Problem(system, "", lambda s, v: s, (lambda s, T=float(period): T), float(t0), shift, x, idx, mode0,
                    z0, rtol, atol, k, value_of)
    xu, iterations = _fixed(prob, prob.unknowns_of(x, float(period)), 0.0, tol, max_iter)
    if xu is None:
        return prob.orbit(prob.unknowns_of(x, float(period)), 0.0, False, iterations)
    return prob.orbit(xu, 0.0, True, iterations)


# --- continuation ----------------------------------------------------------------------------


@dataclass
class _Problem:
    """The periodicity condition in the unknowns ``xu`` and the parameter: ``xu = x[idx]``, or for an
    autonomous orbit on the section ``x[k] = value``, ``xu = (x[idx without k], period)``."""

    system: System
    name: str
    setter: Callable[[System, float], System]
    period: Callable[[System], float]
    t0: float
    shift: np.ndarray
    base: np.ndarray
    idx: np.ndarray
    mode0: str | None
    z0: object
    rtol: float
    atol: float
    section_index: int | None = None
    section_value: Callable[[System], float] | None = None

    def __post_init__(self):
        self.free = self.idx if self.section_index is None else self.idx[self.idx != self.section_index]

    def at(self, value: float) -> System:
        return self.setter(self.system, float(value))

    def unknowns_of(self, x, period: float) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        return x[self.free] if self.section_index is None else np.append(x[self.free], period)

    def state(self, xu, s: System) -> tuple[np.ndarray, float]:
        """The full initial state and the period for the unknowns ``xu`` on the System ``s``."""
        x = self.base.copy()
        if self.section_index is None:
            x[self.free] = xu
            return x, self.period(s)
        x[self.free] = xu[:-1]
        x[self.section_index] = self.section_value(s)
        return x, float(xu[-1])

    def residual(self, xu, value):
        """``(flow(x, T) - x - shift)[idx]`` at the parameter value, and the number of events."""
        s = self.at(value)
        x, T = self.state(xu, s)
        if not T > 0:
            raise ValueError(f"period {T} <= 0")
        sol = solve(s, x, (self.t0, self.t0 + T), save_at=[self.t0 + T], rtol=self.rtol, atol=self.atol,
                    mode0=self.mode0, z0=self.z0, event_tol=1e-13)
        if not sol.ok:
            raise RuntimeError(f"{self.name} = {value}: {sol.status.name}")
        return (sol.x[-1] - x - self.shift)[self.idx], sol.event_t.size

    def jacobian(self, xu, value):
        """``F`` and ``[dF/dxu, dF/dp]`` at (xu, value). ``dF/dp`` is a central difference, or a
        one-sided one where a neighbour has another number of events (near a grazing); ``dF/dT``
        of an autonomous orbit is the vector field at the end of the period."""
        s = self.at(value)
        x, T = self.state(xu, s)
        if not T > 0:
            raise ValueError(f"period {T} <= 0")
        m, sol = monodromy(s, x, T, t0=self.t0, mode0=self.mode0, z0=self.z0, rtol=self.rtol, atol=self.atol,
                           n_save=2)
        f = (sol.x[-1] - x - self.shift)[self.idx]
        h = 1e-5 * (1 + abs(value))
        (fp, kp), (fm, km) = self.residual(xu, value + h), self.residual(xu, value - h)
        k = sol.event_t.size
        if kp == k and km == k or kp != k and km != k:
            dp = (fp - fm) / (2 * h)
        elif kp == k:
            dp = (fp - f) / h
        else:
            dp = (f - fm) / h
        dfdx = (m - np.eye(x.size))[np.ix_(self.idx, self.free)]
        if self.section_index is not None:
            end = _Kernels(s, self.z0).field(int(sol.mode[-1]), self.t0 + T, sol.x[-1])
            dfdx = np.column_stack([dfdx, end[self.idx]])
        return f, np.column_stack([dfdx, dp])

    def orbit(self, xu, value, converged=True, iterations=0):
        s = self.at(value)
        x, T = self.state(xu, s)
        return _orbit(s, x, T, self.t0, self.mode0, self.z0, self.shift, self.rtol, self.atol, self.idx,
                      converged, iterations, self.section_index is not None)


def _tangent(jac: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
    tau = np.linalg.svd(jac)[2][-1]
    if previous is not None and tau @ previous < 0:
        tau = -tau
    return tau


def _correct(prob: _Problem, y_pred, y_ref, tau, ds, tol, max_iter):
    """Newton corrector on F = 0 and tau . (y - y_ref) = ds."""
    y = np.array(y_pred)
    n = y.size - 1
    for it in range(1, max_iter + 1):
        try:
            f, jac = prob.jacobian(y[:n], y[n])
        except (RuntimeError, ValueError, ZeroDivisionError, np.linalg.LinAlgError):
            return None, it
        g = np.concatenate([f, [tau @ (y - y_ref) - ds]])
        try:
            dy = np.linalg.solve(np.vstack([jac, tau]), -g)
        except np.linalg.LinAlgError:
            return None, it
        y = y + dy
        if not np.all(np.isfinite(y)):
            return None, it
        if np.max(np.abs(dy)) < tol * (1 + np.max(np.abs(y))):
            return y, it
    return None, max_iter


def _fixed(prob: _Problem, x, value, tol, max_iter):
    """Newton at a fixed parameter value: (unknowns, iterations), or (None, iterations)."""
    x = np.array(x)
    for it in range(1, max_iter + 1):
        try:
            f, jac = prob.jacobian(x, value)
            dx = np.linalg.solve(jac[:, :-1], -f)
        except (RuntimeError, ValueError, ZeroDivisionError, np.linalg.LinAlgError):
            return None, it
        x = x + dx
        if np.max(np.abs(dx)) < tol * (1 + np.max(np.abs(x))):
            return x, it
    return None, max_iter


def continue_orbit(system: System, x0, parameter: str, *, period: float | Callable[[System], float],
                   bounds: tuple[float, float], value: float | None = None,
                   set_parameter: Callable[[System, float], System] | None = None, unknowns=None, section=None,
                   step: float = 0.01, max_step: float | None = None,
                   min_step: float = 1e-6, max_points: int = 200, direction: int = 1, unit: str = "1",
                   t0: float = 0.0, shift=None, mode0: str | None = None, z0=None, tol: float = 1e-10,
                   max_iter: int = 12, rtol: float = 1e-11, atol: float = 1e-12,
                   locate_tol: float = 1e-9) -> Continuation:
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
        Tolerance of the located folds and grazings (in the parameter).

    Returns
    -------
    Continuation
        The points, the folds and grazings, and why it stopped.
    """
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
    max_step = 10 * step if max_step is None else max_step
    start = prob.unknowns_of(x0, period_of(system))
    n = start.size

    x = _fixed(prob, start, value, tol, max_iter)[0]
    if x is None:
        return Continuation(parameter, unit, np.array([value]), [prob.orbit(start, value, False)], np.zeros(1),
                            stop_reason="no periodic orbit converged at the start value",
                            state_names=system.state_names, state_units=tuple(s.unit for s in system.states),
                            system=system)
    y = np.concatenate([x, [value]])
    tau = _tangent(prob.jacobian(x, value)[1], None)
    if np.sign(tau[n]) != direction and tau[n] != 0:
        tau = -tau
    orbits, ys, arc = [prob.orbit(x, value)], [y], [0.0]
    folds, grazings = [], []
    ds = step
    n_jumps = 0
    located_from = -1
    reason = f"reached {max_points} points"
    while len(orbits) < max_points:
        y_new, its = _correct(prob, y + ds * tau, y, tau, ds, tol, max_iter)
        if y_new is None:
            if (orbits[-1].min_clearance < np.inf and located_from != len(orbits)
                    and not _grazings_near(grazings, y[n], locate_tol)):
                located_from = len(orbits)  # once from each point, not at every smaller step
                g = _locate_grazing(prob, y, orbits[-1], y + ds * tau, None, tol, max_iter, locate_tol)
                if g is not None:
                    grazings.append(g)
            ds /= 2
            if ds >= min_step:
                continue
            jumped = None
            if _grazings_near(grazings, y[n], 1e-3) and len(grazings) > n_jumps:
                n_jumps = len(grazings)
                jumped = _jump(prob, grazings, y, tau, tol, max_iter)
            if jumped is None:
                reason = f"corrector failed at {parameter} = {y[n]:.12g} with the smallest step"
                last = orbits[-1]
                if np.any(np.minimum(last.event_t - last.t0, last.t0 + last.period - last.event_t)
                          < 1e-3 * last.period):
                    reason += " (an event reaches the section time t0: start again with another t0)"
                break
            y_new, tau_new, its = jumped
            ds = step
            orbit_new = prob.orbit(y_new[:n], y_new[n], True, its)
        else:
            orbit_new = prob.orbit(y_new[:n], y_new[n], True, its)
            tau_new = _tangent(prob.jacobian(y_new[:n], y_new[n])[1], tau)
            if orbit_new.n_events != orbits[-1].n_events:
                if not _grazings_near(grazings, y_new[n], 1e-3):
                    g = _locate_grazing(prob, ys[-1], orbits[-1], y_new, orbit_new, tol, max_iter, locate_tol)
                    if g is not None:
                        grazings.append(g)
            elif tau_new[n] * tau[n] < 0:
                f = _locate_fold(prob, y, tau, ds, tau_new, tol, max_iter, locate_tol)
                if f is not None:
                    folds.append(f)
        ys.append(y_new)
        orbits.append(orbit_new)
        arc.append(arc[-1] + ds)
        y, tau = y_new, tau_new
        if not lo <= y[n] <= hi:
            reason = f"left the bounds at {parameter} = {y[n]:.12g}"
            break
        if its <= 3:
            ds = min(ds * 1.5, max_step)
    return Continuation(parameter, unit, np.array([v[n] for v in ys]), orbits, np.array(arc), folds, grazings,
                        reason, system.state_names, tuple(s.unit for s in system.states), system)


def _grazings_near(grazings: list[Grazing], value: float, tol: float) -> bool:
    return any(abs(g.parameter - value) < 1e3 * tol for g in grazings)


def _jump(prob, grazings, y, tau, tol, max_iter):
    """Past the last grazing: an orbit at a fixed parameter a little beyond it (Newton from the
    grazing orbit), with a fresh tangent; None if none converges."""
    n = y.size - 1
    g = grazings[-1]
    sign = 1.0 if tau[n] >= 0 else -1.0
    for delta in (1e-4, 1e-3, 1e-2):
        value = g.parameter + sign * delta * (1 + abs(g.parameter))
        x = _fixed(prob, prob.unknowns_of(g.orbit.x0, g.orbit.period), value, tol, max_iter)[0]
        if x is not None:
            tau_new = _tangent(prob.jacobian(x, value)[1], None)
            if tau_new[n] * sign < 0:
                tau_new = -tau_new
            return np.concatenate([x, [value]]), tau_new, 0
    return None


def _locate_fold(prob, y, tau, ds, tau_end, tol, max_iter, locate_tol):
    """Secant (with bisection safeguard) on the tangent's parameter component along the arc."""
    n = y.size - 1
    a, fa = 0.0, tau[n]
    b, fb = ds, tau_end[n]
    best = None
    for _ in range(60):
        s = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not (min(a, b) < s < max(a, b)):
            s = 0.5 * (a + b)
        y_s, _its = _correct(prob, y + s * tau, y, tau, s, tol, max_iter)
        if y_s is None:
            return None
        tau_s = _tangent(prob.jacobian(y_s[:n], y_s[n])[1], tau)
        best = y_s
        if abs(tau_s[n]) < 1e-12 or (best is not None and abs(b - a) < locate_tol):
            break
        if np.sign(tau_s[n]) == np.sign(fa):
            a, fa = s, tau_s[n]
        else:
            b, fb = s, tau_s[n]
        if abs(b - a) < locate_tol:
            break
    return Fold(float(best[n]), prob.orbit(best[:n], best[n]))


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

