"""The 1-DOF drill string's self-excited stick-slip orbit, continued in the mean top speed.

With a constant top speed (``top_amplitude = 0``) the 1-DOF model of :mod:`rigdyn.drillstring.models`
is autonomous and, for the Fig. 4.3 parameters, settles onto a stick-slip limit cycle. Its period is
not set by a forcing, so the orbit is found on the Poincare section "bit speed = top speed, in slip"
(:func:`rigdyn.analysis.continuation.periodic_orbit` with ``section``), and the section moves with
the top speed when the orbit is continued (:func:`rigdyn.analysis.continuation.continue_orbit`).

Each period of the orbit is a slip arc from the break-away state (twist ``(T_cf - c w_t) / k``, bit at
rest) to the next stop (bit speed 0, string torque ``T_st < T_cf``) and a stick phase in which the
string winds up at ``w_t`` until it holds the break-away torque again; the stick phase forgets the
state, so the nontrivial Floquet multiplier is 0. The stick duration is ``(theta_b - theta_s) / w_t``,
read here from the event times.

The stick phase vanishes where the slip arc from the break-away state touches bit speed 0 instead of
crossing it: there the string torque at the stop reaches the break-away torque, the stop's rate of
crossing ``J dw_b/dt = T_st - T_cf`` falls to 0 (a grazing of the stop guard, seen from the side where
the guard fires, so the orbits there have no interior minimum of the guard's distance for the
continuation to follow) and the stick duration shrinks like the square root of the distance in top
speed. It is located as the simple root, in the top speed, of the smallest bit speed of that arc
continued past 0 in the slip mode's field (the bit-rock law's smooth extension to w < 0); beyond the
root the arc no longer reaches 0, and no orbit with a stick phase exists.

Everything is SI: top and bit speeds [rad/s], twist [rad], torques [N m], times [s].
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import rigdyn
from rigdyn.analysis.continuation import Continuation, PeriodicOrbit, continue_orbit, periodic_orbit
from rigdyn.core.system import System
from rigdyn.drillstring.models import OneDofParams, one_dof
from rigdyn.drillstring.torque import breakaway_torque
from rigdyn.errors import ConfigError
from rigdyn.integrate.solve import solve

__all__ = ["StickSlipBranch", "stick_slip_branch", "stick_slip_measures", "stick_slip_orbit"]

BIT_SPEED = 1  # index of the bit speed in the 1-DOF state (twist, bit_speed)


@dataclass(frozen=True)
class StickSlipBranch:
    """The stick-slip orbit along the top speed, from :func:`stick_slip_branch`.

    Attributes
    ----------
    top_speed : array (n_points,)
        Mean top speed w_t of each point [rad/s], increasing.
    period : array (n_points,)
        Period of the orbit [s].
    stick_duration : array (n_points,)
        Time per period the bit is stuck [s] (from the stop event that sticks it to the break-away).
    bit_speed_min, bit_speed_max : array (n_points,)
        Range of the bit speed over the period [rad/s] (the minimum is 0 while the bit sticks).
    twist : array (n_points,)
        Twist where the orbit crosses the section (bit speed = top speed, accelerating) [rad].
    multiplier : array (n_points,)
        The nontrivial Floquet multiplier [1] (the other is the +1 along the flow); 0 while the orbit
        sticks.
    n_events : array (n_points,)
        Located events per period [1] (2: a stop and a break-away).
    leg : array (n_points,)
        -1 for points of the downward continuation, 0 for the start orbit, +1 for the upward one.
    stick_vanishes_at : float
        Top speed where the stick phase vanishes [rad/s]; NaN when it does not within the bounds.
    vanishing_period, vanishing_bit_speed_max : float
        Period [s] and largest bit speed [rad/s] of the orbit there (NaN if none).
    stop_reason_down, stop_reason_up : str
        Why each continuation ended (the core's reason, and for the upward one where the stick
        phase vanishes).
    params : OneDofParams
        The parameters at the start speed.
    down, up : Continuation
        The two continuations, for their orbits and any special points the core located.
    """

    top_speed: np.ndarray
    period: np.ndarray
    stick_duration: np.ndarray
    bit_speed_min: np.ndarray
    bit_speed_max: np.ndarray
    twist: np.ndarray
    multiplier: np.ndarray
    n_events: np.ndarray
    leg: np.ndarray
    stick_vanishes_at: float
    vanishing_period: float
    vanishing_bit_speed_max: float
    stop_reason_down: str
    stop_reason_up: str
    params: OneDofParams
    down: Continuation | None = field(default=None, repr=False, compare=False)
    up: Continuation | None = field(default=None, repr=False, compare=False)

    def to_xarray(self) -> xr.Dataset:
        """The branch as a Dataset over ``point`` with the coordinate ``top_speed``; the point where
        the stick phase vanishes as scalar variables; units (SI) on every variable."""
        speed = {"units": "rad/s"}
        ds = xr.Dataset(
            {
                "period": ("point", self.period, {"units": "s", "long_name": "period of the stick-slip orbit"}),
                "stick_duration": ("point", self.stick_duration,
                                   {"units": "s", "long_name": "stick duration per period"}),
                "bit_speed_min": ("point", self.bit_speed_min,
                                  speed | {"long_name": "smallest bit speed over the period"}),
                "bit_speed_max": ("point", self.bit_speed_max,
                                  speed | {"long_name": "largest bit speed over the period"}),
                "twist": ("point", self.twist, {"units": "rad", "long_name": "twist on the section "
                                                "(bit speed = top speed, accelerating)"}),
                "multiplier": ("point", self.multiplier,
                               {"units": "1", "long_name": "nontrivial Floquet multiplier"}),
                "n_events": ("point", self.n_events, {"units": "1", "long_name": "located events per period"}),
                "leg": ("point", self.leg, {"units": "1", "long_name": "continuation leg (-1 down, 0 start, +1 up)"}),
                "stick_vanishes_at": ((), self.stick_vanishes_at,
                                      speed | {"long_name": "top speed where the stick phase vanishes"}),
                "vanishing_period": ((), self.vanishing_period,
                                     {"units": "s", "long_name": "period where the stick phase vanishes"}),
                "vanishing_bit_speed_max": ((), self.vanishing_bit_speed_max,
                                            speed | {"long_name": "largest bit speed where the stick phase vanishes"}),
            },
            coords={
                "top_speed": ("point", self.top_speed, speed | {"long_name": "mean top speed"}),
                "point": ("point", np.arange(self.top_speed.size), {"units": "1", "long_name": "branch point"}),
            },
        )
        ds.attrs |= {"stop_reason_down": self.stop_reason_down, "stop_reason_up": self.stop_reason_up,
                     "system": "drillstring_1dof", "parameters_at_start": json.dumps(self.params.as_dict()),
                     "parameter_units": "SI", "rigdyn_version": rigdyn.__version__}
        return ds


def _check_autonomous(params: OneDofParams) -> None:
    if params.top_amplitude != 0.0:
        raise ConfigError("OneDofParams.top_amplitude", params.top_amplitude,
                          "0 (a constant top speed: the stick-slip orbit is then autonomous)")
    if not params.top_speed > 0:
        raise ConfigError("OneDofParams.top_speed", params.top_speed, "a number > 0 [rad/s]")


def _with_top_speed(system: System, value: float) -> System:
    """``system`` at the top speed ``value`` [rad/s]; a ValueError (which the continuation's corrector
    takes for a failed step) for a top speed <= 0, where the bit, which never turns backwards, cannot
    slip on the section bit speed = top speed."""
    if not value > 0:
        raise ConfigError("top_speed", value, "a number > 0 [rad/s]")
    return system.with_params(system.params.replace(top_speed=float(value)))


def _section_value(system: System) -> float:
    return float(system.params.top_speed)


def stick_slip_orbit(params: OneDofParams, *, settle: float = 60.0, rtol: float = 1e-11,
                     atol: float = 1e-12) -> PeriodicOrbit:
    """The stick-slip orbit at ``params.top_speed``, from a settled simulation.

    The model is simulated from rest for ``settle`` seconds; the last upward crossing of bit speed =
    top speed in slip is the guess, corrected on that section with the period as an unknown.

    Parameters
    ----------
    params : OneDofParams
        With ``top_amplitude = 0`` and ``top_speed > 0`` [rad/s].
    settle : float
        Simulated time [s] (a stick phase forgets the state, so a few periods settle the orbit).
    rtol, atol : float
        Integration tolerances of the shooting.

    Returns
    -------
    PeriodicOrbit
        Starting on the section, in slip (``mode0 = "slip"``).

    Raises
    ------
    ConfigError
        If the settled simulation has no stick phase, or no orbit converges from it.
    """
    _check_autonomous(params)
    system = one_dof(params)
    v = params.top_speed
    sol = solve(system, [0.0, 0.0], (0.0, settle), save_at=np.linspace(0.5 * settle, settle, 20001), rtol=1e-10,
                atol=1e-12)
    stick, slip = system.mode_index("stick"), system.mode_index("slip")
    sticks = sol.event_t[sol.event_mode_after == stick]
    w, mode = sol.x[:, BIT_SPEED], sol.mode
    up = np.flatnonzero((mode[1:] == slip) & (mode[:-1] == slip) & (w[:-1] < v) & (w[1:] >= v))
    if sticks.size < 2 or up.size == 0:
        raise ConfigError("OneDofParams.top_speed", v, "a top speed at which the bit settles onto stick-slip "
                          f"(a simulation of {settle} s from rest has {sticks.size} stick phases)")
    i = up[-1]
    frac = (v - w[i]) / (w[i + 1] - w[i])
    guess = sol.x[i] + frac * (sol.x[i + 1] - sol.x[i])
    orbit = periodic_orbit(system, guess, float(sticks[-1] - sticks[-2]), section=(BIT_SPEED, v), mode0="slip",
                           rtol=rtol, atol=atol)
    if not orbit.converged or orbit.n_events < 2:
        raise ConfigError("OneDofParams.top_speed", v, "a top speed with a stick-slip orbit (Newton from the "
                          "settled simulation " + ("found an orbit without a stick phase)" if orbit.converged
                                                   else "did not converge)"))
    return orbit


def _refined_extreme(system: System, sol, i: int, sign: float) -> float:
    """The extreme (``sign`` +1: maximum, -1: minimum) of the bit speed near sample ``i`` of ``sol``:
    a fine re-solve over the two neighbouring intervals and a parabola through the best three
    samples; the sample itself where an event lies there or ``i`` is an end."""
    t, x, w = sol.t, sol.x, sign * sol.x[:, BIT_SPEED]
    if i == 0 or i == t.size - 1 or np.any((sol.event_t >= t[i - 1]) & (sol.event_t <= t[i + 1])):
        return float(sign * w[i])
    fine = np.linspace(t[i - 1], t[i + 1], 201)
    sub = solve(system, x[i - 1], (t[i - 1], t[i + 1]), save_at=fine, rtol=1e-12, atol=1e-13,
                mode0=system.mode_names[int(sol.mode[i - 1])], event_tol=1e-13)
    d = sign * sub.x[:, BIT_SPEED]
    j = int(np.clip(np.argmax(d), 1, d.size - 2))
    a, b, c = d[j - 1], d[j], d[j + 1]
    curv = a - 2 * b + c
    return float(sign * (b - (a - c) ** 2 / (8 * curv) if curv < 0 else b))


def stick_slip_measures(params: OneDofParams, orbit: PeriodicOrbit, *, n_save: int = 4001) -> dict[str, float]:
    """Period, stick duration and bit-speed range of a periodic orbit of the 1-DOF model.

    Parameters
    ----------
    params : OneDofParams
        The parameters the orbit belongs to.
    orbit : PeriodicOrbit
        From :func:`stick_slip_orbit` or a continuation.
    n_save : int
        Samples of the period (the extremes are refined around the best one).

    Returns
    -------
    dict
        ``period`` [s], ``stick_duration`` [s] (from the events: each stop that sticks the bit to the
        next event), ``bit_speed_min`` and ``bit_speed_max`` [rad/s], ``twist`` [rad] (on the
        section), ``multiplier`` [1] (the nontrivial one, real part), ``n_events`` [1].
    """
    system = one_dof(params)
    t0, T = orbit.t0, orbit.period
    for attempt in range(5):
        # near the vanishing of the stick phase the stop is a short, shallow dip of the bit speed
        # through 0, which a long step can pass over: shorter steps until the orbit's events are seen
        sol = solve(system, orbit.x0, (t0, t0 + T), save_at=np.linspace(t0, t0 + T, n_save), rtol=1e-12,
                    atol=1e-13, mode0=orbit.mode0, event_tol=1e-13, max_step=T / (4000 * 10**attempt))
        if not sol.ok:
            raise RuntimeError(f"orbit at top speed {params.top_speed}: {sol.status.name}")
        if sol.event_t.size == orbit.n_events:
            break
    stick = system.mode_index("stick")
    stuck = 0.0
    since = t0 if system.mode_index(orbit.mode0 or system.mode_names[0]) == stick else None
    for te, after in zip(sol.event_t, sol.event_mode_after):
        if after == stick and since is None:
            since = float(te)
        elif after != stick and since is not None:
            stuck += float(te) - since
            since = None
    if since is not None:
        stuck += t0 + T - since
    w = sol.x[:, BIT_SPEED]
    # the states after the events count too: a stick phase shorter than the sampling holds the bit at 0
    at_events = [float(v) for v in sol.event_x_after[:, BIT_SPEED]]
    mult = orbit.multipliers
    other = np.delete(mult, np.argmin(np.abs(mult - 1.0))) if mult.size > 1 else mult
    return {"period": float(T), "stick_duration": stuck,
            "bit_speed_min": min([_refined_extreme(system, sol, int(np.argmin(w)), -1.0), *at_events]),
            "bit_speed_max": max([_refined_extreme(system, sol, int(np.argmax(w)), 1.0), *at_events]),
            "twist": float(orbit.x0[0]), "multiplier": float(np.real(other[0])) if other.size else math.nan,
            "n_events": int(orbit.n_events)}


def _breakaway_arc(params: OneDofParams, top_speed: float, rtol: float = 1e-13):
    """The slip arc from the break-away state at ``top_speed`` [rad/s], in the slip mode's field alone
    (no stop guard: continued past bit speed 0 in the law's smooth extension). Returns (smallest bit
    speed after the first maximum [rad/s], its time [s], the maximum [rad/s])."""
    p = params.replace(top_speed=float(top_speed))
    system = one_dof(p)
    rhs = system.modes[system.mode_index("slip")].rhs
    arr, u = p.to_array(), np.zeros(0)

    def field_(t, x):
        dx = np.empty(2)
        rhs(t, np.ascontiguousarray(x, dtype=np.float64), u, arr, dx)
        return dx

    def peak(t, x):
        return field_(t, x)[BIT_SPEED]

    peak.terminal, peak.direction = True, -1.0

    def trough(t, x):
        return field_(t, x)[BIT_SPEED]

    trough.terminal, trough.direction = True, 1.0
    theta_b = (breakaway_torque(p.law) - p.string_damping * p.top_speed) / p.string_stiffness
    horizon = 6 * math.pi * math.sqrt(p.bha_inertia / p.string_stiffness)  # three undamped periods
    atol = 1e-14 * max(1.0, abs(theta_b), abs(top_speed))
    a = solve_ivp(field_, (0.0, horizon), np.array([theta_b, 0.0]), method="DOP853", rtol=rtol, atol=atol,
                  events=peak)
    if not a.t_events[0].size:
        raise RuntimeError(f"the slip arc at top speed {top_speed} rad/s has no maximum of the bit speed")
    t_max, x_max = float(a.t_events[0][0]), a.y_events[0][0]
    b = solve_ivp(field_, (t_max, t_max + horizon), x_max, method="DOP853", rtol=rtol, atol=atol, events=trough)
    if not b.t_events[0].size:
        raise RuntimeError(f"the slip arc at top speed {top_speed} rad/s has no minimum of the bit speed")
    return float(b.y_events[0][0][BIT_SPEED]), float(b.t_events[0][0]), float(x_max[BIT_SPEED])


def _vanishing_speed(params: OneDofParams, start: float, stop: float, tol: float) -> float | None:
    """The top speed in [start, stop] [rad/s] nearest above ``start`` where the break-away arc's smallest
    bit speed changes sign from negative (the arc crosses 0: the bit sticks) to positive."""
    def clearance(v):
        return _breakaway_arc(params, v)[0]

    a, ca = start, clearance(start)
    if not ca < 0:
        return None
    delta = 1e-6 * (1.0 + abs(start))
    while a < stop:
        b = min(a + delta, stop)
        cb = clearance(b)
        if cb > 0:
            return float(brentq(clearance, a, b, xtol=tol, rtol=4 * np.finfo(float).eps))
        a, delta = b, 4 * delta
    return None


def stick_slip_branch(params: OneDofParams, bounds: tuple[float, float], *, step: float = 0.05,
                      max_step: float = 1.0, max_points: int = 200, settle: float = 60.0, rtol: float = 1e-11,
                      atol: float = 1e-12, locate_tol: float = 1e-12) -> StickSlipBranch:
    """The stick-slip orbit continued in the mean top speed, down and up from ``params.top_speed``.

    The orbit at the start speed comes from a settled simulation (:func:`stick_slip_orbit`) and is
    continued twice by :func:`rigdyn.analysis.continuation.continue_orbit` (``direction`` -1 and +1)
    on the section bit speed = top speed, which moves with the parameter. Above the last upward point
    the top speed where the stick phase vanishes is located (module docstring): the continuation
    itself cannot pass it, since no orbit with a stick phase exists beyond it.

    Parameters
    ----------
    params : OneDofParams
        The start, with ``top_amplitude = 0`` [rad/s] and ``top_speed`` inside ``bounds``.
    bounds : (float, float)
        Top speeds [rad/s] the continuations stop at (lower > 0); the last point of a leg may lie
        one step beyond its bound.
    step, max_step : float
        Initial and largest arclength step of the continuation (in the scaled unknowns: about the
        change of the top speed [rad/s]).
    max_points : int
        Points per leg at most.
    settle : float
        Simulated time [s] before the first orbit.
    rtol, atol : float
        Integration tolerances of the shooting.
    locate_tol : float
        Tolerance [rad/s] of the top speed where the stick phase vanishes.

    Returns
    -------
    StickSlipBranch
        The points sorted by top speed, where the stick phase vanishes, and why each leg ended.
    """
    _check_autonomous(params)
    lo, hi = map(float, bounds)
    if not 0 < lo <= params.top_speed <= hi:
        raise ConfigError("bounds", bounds, f"0 < lower <= top_speed = {params.top_speed} <= upper [rad/s]")
    system = one_dof(params)
    start = stick_slip_orbit(params, settle=settle, rtol=rtol, atol=atol)
    legs = {}
    for direction in (-1, 1):
        legs[direction] = continue_orbit(
            system, start.x0, "top_speed", period=start.period, bounds=(lo, hi), value=params.top_speed,
            set_parameter=_with_top_speed, section=(BIT_SPEED, _section_value), step=step, max_step=max_step,
            max_points=max_points, direction=direction, unit="rad/s", mode0="slip", rtol=rtol, atol=atol)
    rows = []
    for direction, branch in legs.items():
        for i, (value, orbit) in enumerate(zip(branch.parameter, branch.orbits)):
            if i == 0 and direction == 1:
                continue  # the start orbit, already in the downward leg
            m = stick_slip_measures(params.replace(top_speed=float(value)), orbit)
            rows.append((float(value), 0 if i == 0 else direction, m))
    rows.sort(key=lambda r: r[0])

    up = legs[1]
    reason_up = up.stop_reason
    vanish = period_v = wmax_v = math.nan
    # the last upward point that still sticks (one next to the vanishing may measure a stick of 0)
    sticking = [r for r in rows if r[1] >= 0 and r[2]["stick_duration"] > 0]
    if sticking:
        last_up = sticking[-1]
        found = _vanishing_speed(params, last_up[0], hi, locate_tol)
        if found is not None:
            vanish = found
            _, period_v, wmax_v = _breakaway_arc(params, vanish)
            reason_up += (f"; the stick phase vanishes at top_speed = {vanish:.12g} rad/s "
                          f"({vanish - last_up[0]:.3g} rad/s above the last point): beyond it the slip arc from "
                          "break-away no longer reaches bit speed 0, and no orbit with a stick phase exists")
        else:
            reason_up += f"; the stick phase does not vanish below top_speed = {hi:.12g} rad/s"

    def column(key, dtype=np.float64):
        return np.array([r[2][key] for r in rows], dtype=dtype)

    return StickSlipBranch(
        top_speed=np.array([r[0] for r in rows]), period=column("period"), stick_duration=column("stick_duration"),
        bit_speed_min=column("bit_speed_min"), bit_speed_max=column("bit_speed_max"), twist=column("twist"),
        multiplier=column("multiplier"), n_events=column("n_events", np.int64),
        leg=np.array([r[1] for r in rows], dtype=np.int64), stick_vanishes_at=float(vanish),
        vanishing_period=float(period_v), vanishing_bit_speed_max=float(wmax_v),
        stop_reason_down=legs[-1].stop_reason, stop_reason_up=reason_up, params=params, down=legs[-1], up=up)
