"""Periodic orbits of forced and autonomous hybrid systems by shooting, and their monodromy.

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
orbit, not by ``1 + |x|``: in SI a rotor's displacement is ~1e-4 m, and a step of 1e-6 m across a
contact whose penetration is ~1e-5 m puts an error of 2e-4 into the monodromy. The eigenvalues of
the monodromy are the Floquet multipliers.

An autonomous orbit (a self-excited limit cycle) starts on a Poincare section ``x[k] = value`` and
its period is an unknown (``section``). States that only carry the forcing (its phase and rate) or
running integrals are left out of the unknowns (``unknowns``). Systems with delays or a ``sample``
kernel are refused: their state is not the vector x.
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from rigdyn.core.codegen import compile_module
from rigdyn.core.system import System
from rigdyn.errors import ConfigError
from rigdyn.integrate.solve import solve

__all__ = ["PeriodicOrbit", "floquet_multipliers", "monodromy", "periodic_orbit"]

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
    mode0 : str or None
        Mode at ``t0`` (None: the System's first).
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
    mode0: str | None = None

    @property
    def stable(self) -> bool:
        """All multipliers inside the unit circle (for an autonomous orbit, all but the multiplier
        +1 along the flow, the one nearest +1)."""
        mult = self.multipliers
        if self.autonomous:
            mult = np.delete(mult, np.argmin(np.abs(mult - 1.0)))
        return bool(np.all(np.abs(mult) < 1.0))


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


_VARIATIONAL = """
@jit
def field(t, x, p, xd, z, nu, out):
    u = np.zeros(nu)
    {law}
    rhs(t, x, u, p, out)


@jit
def augmented(t, y, p, xd, z, nu, scale):
    n = scale.size
    x = y[:n].copy()
    dy = np.empty_like(y)
    f = np.empty(n)
    field(t, x, p, xd, z, nu, f)
    for i in range(n):  # loops, not array assignments: those compile numba's shape check and its message
        dy[i] = f[i]
    jac = np.empty((n, n))
    fp, fm = np.empty(n), np.empty(n)
    for j in range(n):
        h = FD * max(abs(x[j]), scale[j])
        xj = x[j]
        x[j] = xj + h
        field(t, x, p, xd, z, nu, fp)
        x[j] = xj - h
        field(t, x, p, xd, z, nu, fm)
        x[j] = xj
        for i in range(n):
            jac[i, j] = (fp[i] - fm[i]) / (2.0 * h)
    product = (jac @ y[n:].reshape((n, n))).ravel()
    for i in range(n * n):
        dy[n + i] = product[i]
    return dy
"""


@functools.cache
def _variational_field(rhs, input_law):
    """A compiled ``(t, y, p, xd, z, nu, scale) -> dy`` of the state and its variational equations
    ``Phi' = J Phi`` for one mode (J by central differences, steps as :func:`_central`): one call per
    stage of the variational integration instead of 2 n + 1 calls of the mode's kernels from Python.
    Written out by :mod:`rigdyn.core.codegen`, so that its machine code is cached on disk like the
    integrators'."""
    kernels = {"rhs": rhs} | ({} if input_law is None else {"law": input_law})
    law = "" if input_law is None else "law(t, x, xd, z, p, u)"
    module = compile_module("variational", _VARIATIONAL.format(law=law), kernels, {"FD": _FD})
    return module.augmented


def _segment_variation(kernels: _Kernels, mode: int, t_a: float, t_b: float, x_a: np.ndarray,
                       rtol: float, atol: float) -> np.ndarray:
    n = x_a.size
    if t_b <= t_a:
        return np.eye(n)
    system = kernels.system
    augmented = _variational_field(system.modes[mode].rhs, system.input_law)
    args = (kernels.p, kernels.xd, kernels.z, kernels.nu, np.ascontiguousarray(kernels.scale, dtype=np.float64))
    y0 = np.concatenate([x_a, np.eye(n).ravel()])
    out = solve_ivp(lambda t, y: augmented(t, y, *args), (t_a, t_b), y0, method="DOP853", rtol=rtol, atol=atol)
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
                         autonomous, mode0)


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

    def multipliers(self, xu, value) -> np.ndarray:
        """Floquet multipliers of the ``idx`` block at (xu, value), largest modulus first."""
        s = self.at(value)
        x, T = self.state(xu, s)
        m, _ = monodromy(s, x, T, t0=self.t0, mode0=self.mode0, z0=self.z0, rtol=self.rtol, atol=self.atol,
                         n_save=2)
        return floquet_multipliers(m[np.ix_(self.idx, self.idx)])

    def retimed(self, xu, value, event_t) -> tuple[_Problem, np.ndarray] | None:
        """The same orbit on the section at the middle of its longest event-free interval (a forced
        orbit only): the new problem and unknowns, or None if no event lies near ``t0``."""
        s = self.at(value)
        x, T = self.state(xu, s)
        phase = np.sort((np.asarray(event_t) - self.t0) % T)
        if self.section_index is not None or phase.size == 0 or min(phase[0], T - phase[-1]) > 0.02 * T:
            return None
        gaps = np.diff(np.concatenate([phase, [phase[0] + T]]))
        i = int(np.argmax(gaps))
        t_new = self.t0 + (phase[i] + 0.5 * gaps[i]) % T
        sol = solve(s, x, (self.t0, t_new), save_at=[t_new], rtol=self.rtol, atol=self.atol, mode0=self.mode0,
                    z0=self.z0, event_tol=1e-13)
        if not sol.ok:
            return None
        base = sol.x[-1].copy()
        moved = dataclasses.replace(self, t0=float(t_new), base=base, mode0=s.mode_names[int(sol.mode[-1])])
        return moved, moved.unknowns_of(base, T)

    def orbit(self, xu, value, converged=True, iterations=0):
        s = self.at(value)
        x, T = self.state(xu, s)
        return _orbit(s, x, T, self.t0, self.mode0, self.z0, self.shift, self.rtol, self.atol, self.idx,
                      converged, iterations, self.section_index is not None)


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
