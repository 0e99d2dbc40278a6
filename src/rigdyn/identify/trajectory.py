"""Fit named parameters of a registered model to a measured time series (``rigdyn fit trajectory``).

:func:`fit_trajectory` takes a record (speeds against time), a scenario id and dotted paths of fields of
that scenario's config (``plant.bha_inertia_kgm2``), and finds the field values whose simulation
matches the record in the least-squares sense, with standard errors from the Jacobian.

Method, and why
---------------
Stick-slip is non-smooth and phase-sensitive: two runs whose periods differ by 1 % drift apart by a
quarter cycle within 25 cycles, so a least-squares cost over a long record has a minimum per cycle of
phase slip, and a run from rest matched to the record's clock is hopeless (its phase at the record's
start depends on the whole transient). Multiple shooting, with segments started from the measured
state, needs the full state, and the drill-string record gives the speeds but not the twist of the
string. So the fit works on the *settled* limit cycle, phase-aligned, from a good start:

1. **The record's cycles.** The bit speed's downward crossings of its mid level (with hysteresis, so
   that noise counts no crossing twice) mark one instant per cycle; their spacing gives the measured
   period and its standard error (a line through crossing time against cycle number).
2. **Start value** of the first parameter listed: a 1-D scan of the simulated stick-slip frequency
   over factors 0.5-2 of its config value, inverted at the measured frequency
   (:func:`rigdyn.identify.calibration.calibrate`). The period is what a single parameter changes most
   and the cost is locally convex only within about 1 / (4 n) of it over n cycles; the scan puts the
   start there. The other parameters start at their config values.
3. **Simulation of a parameter set:** a run from rest over the scenario's settling time
   (``window_start_s`` of the config, where its own measures start) and a few cycles, then a second run
   from the state at one of its stick onsets (an event: w_b = 0, the bit held), saved at the record's
   times mapped onto the model clock, t_model = t_A + (t - t_ref) + delta: t_ref the record's first
   crossing in the window, t_A a simulated stick onset, and delta [s] a fitted time shift. Anchoring one
   cycle to one cycle removes the phase from the problem; delta and the parameters then fit the shape
   and the period.
4. **Least squares** (trust-region reflective, :func:`scipy.optimize.least_squares`) over growing
   horizons (4 cycles, a third of the window, the whole window), each from the previous estimate, so
   that a start outside the full window's basin still converges; every channel weighted alike. A
   last pass, :func:`rigdyn.identify.fit.fit_least_squares`, weights each channel by its noise
   standard deviation estimated from the residuals of the previous pass and gives the covariance
   s^2 (J^T J)^-1, which then holds for channels of different noise.
5. **Checks:** the data must determine every parameter (the smallest singular value of the
   column-normalised Jacobian at the start and at the estimate), the estimate must reproduce the
   record's period within 5 standard errors (else the fit sits a cycle off: non-convergence), and the
   cost at +-2 standard errors along each parameter's error direction must rise by what the Jacobian
   predicts (within a factor 2; else a warning that the standard error is unreliable, which makes
   ``Identification.ok`` false).

The solver differentiates by forward differences in coordinates scaled to the config values (the
parameters divided by them, the shift by the period), so that its step of 1.5e-8 is a relative one.
The event-accurate runs are smooth in the parameters at that scale: central differences with steps
from 1e-9 to 1e-6 give the same standard errors to 1e-4, while forward steps of 1e-4 miss the
curvature along the J-k valley and halve them.

Supported scenarios: ``fig4.8`` (2-DOF open-loop drill-string, constant motor torque) and ``fig4.3``
(1-DOF drill-string with the prescribed, perturbed top speed; its stick-slip locks to the perturbation,
so the period does not pin J down there and the fit rests on the cycle's shape). A scenario is
supported when a simulator from its config to the record's variables is registered in
``SIMULATORS``; see :class:`TwoDofOpenLoop` for what one provides. The method needs a record whose
cycles repeat (a settled, periodic stick-slip): a drifting or quasi-periodic record ends in the
non-convergence error.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr
from scipy.optimize import least_squares

from rigdyn.config import Config
from rigdyn.errors import ConfigError
from rigdyn.identify.calibration import calibrate
from rigdyn.identify.fit import FitResult, fit_least_squares
from rigdyn.identify.result import Identification, estimate_warnings

__all__ = ["SIMULATORS", "OneDofForced", "TwoDofOpenLoop", "fit_trajectory", "stick_slip_crossings"]

RANK_LIMIT = 1e-6  # smallest / largest singular value of the column-normalised Jacobian below which a fit is refused
PERIOD_SIGMAS = 5.0  # estimate's period off the record's by more standard errors than this: not converged
CURVATURE_RANGE = (0.5, 2.0)  # allowed ratio of the cost rise at +-2 stderr to the Jacobian's prediction
SCAN_FACTORS = tuple(float(f) for f in np.geomspace(0.5, 2.0, 13))  # start-value scan, factors of the config value
MIN_CYCLES = 3  # crossings the window must hold


class TwoDofOpenLoop:
    """Simulator of the 2-DOF drill-string under the constant motor torque of the fig4.8 config.

    For developers: a simulator names its ``scenario``, the record ``variables`` it simulates with their
    units, the config fields it can fit (``fittable``: path -> unit), a ``settle_s(config)`` after which
    a run from rest is on its limit cycle, ``cycle(config, span, save_at)`` (the run from rest: the anchor
    variable at ``save_at``, the stick-onset times and the states after them) and ``restart(config, t0,
    x0, save_at)`` (the run from such a state: every variable at ``save_at``).
    """

    scenario = "fig4.8"
    variables = {"bit_speed": "rad/s", "top_speed": "rad/s"}
    anchor = "bit_speed"
    fittable = {
        "plant.bha_inertia_kgm2": "kg m^2",
        "plant.string_stiffness_nm_per_rad": "N m/rad",
        "plant.string_damping_nms_per_rad": "N m s/rad",
        "plant.motor_inertia_kgm2": "kg m^2",
        "plant.motor_damping_nms_per_rad": "N m s/rad",
        "plant.wob_n": "N",
        "motor_torque_nm": "N m",
    }
    _columns = {"top_speed": 0, "twist": 1, "bit_speed": 2}

    def settle_s(self, config) -> float:
        """Model time [s] after which a run from rest is taken as settled: the config's window start."""
        return float(config.window_start_s)

    def _loop(self, config):
        from rigdyn.drillstring.control import SlidingModeParams, drill_loop

        controller = SlidingModeParams(open_loop_torque=config.motor_torque_nm)  # no window: T_t constant
        return drill_loop(config.plant.params(), controller), controller

    def cycle(self, config, span: float, save_at: np.ndarray):
        """Run from rest over [0, span] [s]; returns (bit speed at ``save_at`` [rad/s], stick-onset times
        [s], the states right after them)."""
        from rigdyn.drillstring.control import loop_initial_discrete, loop_initial_state
        from rigdyn.integrate.solve import solve

        loop, controller = self._loop(config)
        sol = _checked(solve(loop, loop_initial_state(loop), (0.0, span), save_at=save_at, rtol=config.rtol,
                             atol=config.rtol * 1e-2, z0=loop_initial_discrete(controller)), config, self)
        return (sol.x[:, self._columns[self.anchor]], *_stick_onsets(loop, sol))

    def restart(self, config, t0: float, x0: np.ndarray, save_at: np.ndarray) -> dict[str, np.ndarray]:
        """Run from the stick-onset state ``x0`` at model time ``t0`` [s]; each variable at ``save_at``."""
        from rigdyn.drillstring.control import loop_initial_discrete
        from rigdyn.integrate.solve import solve

        loop, controller = self._loop(config)
        sol = _checked(solve(loop, x0, (t0, float(save_at[-1])), save_at=save_at, rtol=config.rtol,
                             atol=config.rtol * 1e-2, mode0="stick", z0=loop_initial_discrete(controller, t0)),
                       config, self, save_at)
        return {name: sol.x[:, self._columns[name]] for name in self.variables}


class OneDofForced(TwoDofOpenLoop):
    """Simulator of the 1-DOF drill-string with the prescribed, perturbed top speed of the fig4.3 config.

    The model is forced (w_top = w_t + A_p sin(w_p t + theta_p), Eq. 4.3), so its stick-slip locks to
    the perturbation over a range of J; the period then does not move with J and the fit rests on the
    shape of the cycle. The top speed is the prescribed one, evaluated on the model clock.
    """

    scenario = "fig4.3"
    fittable = {
        "bha_inertia_kgm2": "kg m^2",
        "string_stiffness_nm_per_rad": "N m/rad",
        "string_damping_nms_per_rad": "N m s/rad",
        "top_amplitude_rad_s": "rad/s",
    }
    _columns = {"twist": 0, "bit_speed": 1}

    def cycle(self, config, span: float, save_at: np.ndarray):
        from rigdyn.drillstring.models import one_dof
        from rigdyn.integrate.solve import solve

        system = one_dof(config.params())
        sol = _checked(solve(system, [0.0, 0.0], (0.0, span), save_at=save_at, rtol=config.rtol,
                             atol=config.rtol * 1e-2), config, self)
        return (sol.x[:, self._columns[self.anchor]], *_stick_onsets(system, sol))

    def restart(self, config, t0: float, x0: np.ndarray, save_at: np.ndarray) -> dict[str, np.ndarray]:
        from rigdyn.drillstring.models import one_dof
        from rigdyn.integrate.solve import solve

        params = config.params()
        sol = _checked(solve(one_dof(params), x0, (t0, float(save_at[-1])), save_at=save_at, rtol=config.rtol,
                             atol=config.rtol * 1e-2, mode0="stick"), config, self, save_at)
        top = params.top_speed + params.top_amplitude * np.sin(params.top_frequency * save_at + params.top_phase)
        return {"bit_speed": sol.x[:, 1], "top_speed": top}


def _checked(sol, config, simulator, save_at: np.ndarray | None = None):
    """``sol`` if the run reached its end (and every time of ``save_at``), else the config's one-line error."""
    if not sol.ok or (save_at is not None and sol.t.size != save_at.size):
        raise ConfigError("config", _describe(config, simulator),
                          f"parameters the model runs with ({sol.status.message})")
    return sol


def _stick_onsets(system, sol) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] at which the bit starts to stick, and the states right after them."""
    from rigdyn.drillstring.models import STICK

    names = [g.name for g in system.guards]
    stick = np.array([names[g] == "stop" and m == STICK for g, m in zip(sol.event_guard, sol.event_mode_after)],
                     dtype=bool)
    return sol.event_t[stick], sol.event_x_after[stick]


SIMULATORS: dict[str, Any] = {"fig4.8": TwoDofOpenLoop(), "fig4.3": OneDofForced()}
"""Scenario id -> simulator from its config to the record's variables."""


def _describe(config, simulator) -> str:
    values = {path: _get(config.model_dump(), path) for path in simulator.fittable}
    return ", ".join(f"{k} = {v:.6g}" for k, v in values.items())


def _get(data: Mapping[str, Any], path: str) -> Any:
    for key in path.split("."):
        data = data[key]
    return data


def _set(data: dict[str, Any], path: str, value: Any) -> None:
    keys = path.split(".")
    for key in keys[:-1]:
        data = data.setdefault(key, {})
    data[keys[-1]] = value


def stick_slip_crossings(t: np.ndarray, bit_speed: np.ndarray, level: float, rearm: float) -> np.ndarray:
    """Times [s] at which the bit speed [rad/s] falls through ``level`` [rad/s], one per cycle.

    A crossing counts only after the signal has been above ``rearm`` > ``level`` since the previous
    one (hysteresis: measurement noise around the level gives no second crossing); its time is
    interpolated linearly between the two samples around it.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(bit_speed, dtype=float)
    out = []
    armed = False
    for i in range(1, y.size):
        if y[i - 1] > rearm:
            armed = True
        if armed and y[i - 1] >= level > y[i]:
            out.append(t[i - 1] + (y[i - 1] - level) / (y[i - 1] - y[i]) * (t[i] - t[i - 1]))
            armed = False
    return np.asarray(out)


def _period(crossings: np.ndarray) -> tuple[float, float]:
    """Period [s] and its standard error from crossing times: a line through time against cycle number."""
    gaps = np.diff(crossings)
    rough = float(np.median(gaps))
    n = np.round((crossings - crossings[0]) / rough)
    if crossings.size < 3:
        return rough, math.inf
    a = np.vstack([n, np.ones_like(n)]).T
    coef, res, *_ = np.linalg.lstsq(a, crossings, rcond=None)
    resid = crossings - a @ coef
    s2 = float(resid @ resid) / (crossings.size - 2)
    var = s2 / float(np.sum((n - n.mean()) ** 2))
    return float(coef[0]), math.sqrt(var)


class _Record:
    """The measured series in the window, stacked channel after channel."""

    def __init__(self, record: xr.Dataset, simulator, window_s):
        if not isinstance(record, xr.Dataset) or "time" not in record.coords or record["time"].ndim != 1:
            raise ConfigError("record", type(record).__name__, "an xarray Dataset with a 1-D time coordinate [s]")
        t = np.asarray(record["time"].values, dtype=float)
        if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ConfigError("record.time", f"{t.size} values", "finite, strictly increasing times [s]")
        units = record["time"].attrs.get("units", "s")
        if units != "s":
            raise ConfigError("record.time.units", units, "s")
        present = [name for name in simulator.variables if name in record.data_vars]
        if simulator.anchor not in present:
            raise ConfigError("record", sorted(map(str, record.data_vars)),
                              f"a record with {simulator.anchor} [{simulator.variables[simulator.anchor]}] (and "
                              f"optionally {', '.join(n for n in simulator.variables if n != simulator.anchor)}) "
                              f"for scenario {simulator.scenario}")
        for name in present:
            unit = record[name].attrs.get("units")
            if unit != simulator.variables[name]:
                raise ConfigError(f"record.{name}.units", unit, simulator.variables[name])
        if window_s is None:
            window = (float(t[0]), float(t[-1]))
        else:
            try:
                window = tuple(float(v) for v in window_s)
            except (TypeError, ValueError):
                window = ()
            if len(window) != 2 or not all(map(math.isfinite, window)) or not (
                    t[0] <= window[0] < window[1] <= t[-1]):
                raise ConfigError("window_s", window_s,
                                  f"a window (start, end) [s] with start < end inside the record's "
                                  f"{t[0]:g}-{t[-1]:g} s")
        inside = (t >= window[0]) & (t <= window[1])
        self.window = window
        self.t = t[inside]
        self.names = present
        self.values = {name: np.asarray(record[name].values, dtype=float)[inside] for name in present}
        self.finite = {name: np.isfinite(v) for name, v in self.values.items()}
        wb = self.values[simulator.anchor][self.finite[simulator.anchor]]
        tb = self.t[self.finite[simulator.anchor]]
        if wb.size < 10:
            raise ConfigError("window_s", window_s, f"a window holding samples of {simulator.anchor}")
        low, high = np.quantile(wb, [0.05, 0.95])
        self.level = 0.5 * (low + high)
        self.rearm = low + 0.75 * (high - low)
        self.crossings = stick_slip_crossings(tb, wb, self.level, self.rearm)
        if self.crossings.size < MIN_CYCLES:
            raise ConfigError("window_s", window_s if window_s is not None else window,
                              f"a window holding at least {MIN_CYCLES} stick-slip cycles of {simulator.anchor} "
                              f"(found {self.crossings.size} downward crossings of its mid level {self.level:.3g} "
                              f"{simulator.variables[simulator.anchor]})")
        self.period, self.period_stderr = _period(self.crossings)
        self.t_ref = float(self.crossings[0])

    def stacked(self, end: float) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        """Measured values up to record time ``end`` [s], their channel index, and each channel's mask."""
        masks = [self.finite[name] & (self.t <= end) for name in self.names]
        y = np.concatenate([self.values[name][m] for name, m in zip(self.names, masks)])
        channel = np.concatenate([np.full(int(m.sum()), i) for i, m in enumerate(masks)])
        return y, channel, masks


class _Problem:
    """Parameter values -> simulated record, for one scenario, config, record and parameter list."""

    def __init__(self, scenario_id: str, simulator, base: dict[str, Any], paths: tuple[str, ...], rec: _Record,
                 config_type):
        self.scenario_id, self.simulator, self.base, self.paths, self.rec = scenario_id, simulator, base, paths, rec
        self.Config = config_type
        self.evaluations = 0

    def config(self, theta: Sequence[float]):
        data = copy.deepcopy(self.base)
        for path, value in zip(self.paths, theta):
            _set(data, path, float(value))
        return self.Config.from_dict(data)

    def cycle(self, theta, n_cycles: float = 8.0):
        """Run from rest: (config, settled stick-onset times [s], states after them, period [s])."""
        config = self.config(theta)
        settle = self.simulator.settle_s(config)
        span = settle + n_cycles * self.rec.period + (self.rec.t_ref - self.rec.window[0])
        _, onsets, states = self.simulator.cycle(config, span, np.array([0.0, span]))
        keep = onsets >= settle
        onsets, states = onsets[keep], states[keep]
        period = float(np.mean(np.diff(onsets))) if onsets.size >= 3 else math.nan
        return config, onsets, states, period

    def lead(self, theta) -> float:
        """The time shift [s] that puts a simulated crossing of the record's level on the record's first
        crossing, when anchored on the next stick onset."""
        config, onsets, _, period = self.cycle(theta)
        if not math.isfinite(period):
            raise self._no_stick_slip(theta)
        grid = np.arange(onsets[0], onsets[2], 1e-3)
        wb, _, _ = self.simulator.cycle(config, float(grid[-1]), grid)
        crossings = stick_slip_crossings(grid, wb, self.rec.level, self.rec.rearm)
        after = onsets[onsets > crossings[0]]
        return float(crossings[0] - after[0])

    def _no_stick_slip(self, theta) -> ConfigError:
        values = ", ".join(f"{p} = {v:.6g}" for p, v in zip(self.paths, theta))
        return ConfigError("parameters", values, "values at which the model stick-slips as the record does (the run "
                                                 "from rest settles without stick phases): give start values closer "
                                                 "to the record in config")

    def simulate(self, theta, shift: float, times: np.ndarray) -> tuple[dict[str, np.ndarray], float]:
        """The simulated variables at record times ``times`` [s] and the simulated period [s]."""
        self.evaluations += 1
        config, onsets, states, period = self.cycle(theta)
        if not math.isfinite(period):
            raise self._no_stick_slip(theta)
        # restart from a stick onset early enough that the mapped window start lies after it
        start = 1
        lead = self.rec.t_ref - self.rec.window[0] + 0.5 * self.rec.period - shift
        later = np.flatnonzero(onsets - onsets[start] >= lead)
        if later.size == 0:
            raise self._no_stick_slip(theta)
        anchor = onsets[later[0]]
        model_t = anchor + (times - self.rec.t_ref) + shift
        return self.simulator.restart(config, float(onsets[start]), states[start], model_t), period


def fit_trajectory(
    record: xr.Dataset,
    *,
    scenario: str = "fig4.8",
    parameters: Sequence[str] = ("plant.bha_inertia_kgm2",),
    config: Mapping[str, Any] | None = None,
    window_s: tuple[float, float] | None = None,
) -> Identification:
    """Fit config fields of a scenario's model to a measured time series by least squares.

    Parameters
    ----------
    record : xarray.Dataset
        Coordinate ``time`` [s] and the measured variables with ``units`` attributes in SI; for
        fig4.8 ``bit_speed`` [rad/s] (needed) and ``top_speed`` [rad/s] (used when present). NaN
        samples are left out. The record's clock is arbitrary (only differences of time matter).
    scenario : str
        Registered scenario id whose model is fitted (supported: the keys of ``SIMULATORS``).
    parameters : sequence of str
        Dotted paths of the config fields to fit (``plant.bha_inertia_kgm2`` [kg m^2],
        ``plant.string_stiffness_nm_per_rad`` [N m/rad], ``plant.string_damping_nms_per_rad``
        [N m s/rad], ...); the first is started from a frequency scan (see the module docstring).
    config : mapping, optional
        The other config fields as TOML tables give them (nested tables as dicts), validated through
        the scenario's Config; the fitted fields' values there are the start values.
    window_s : (float, float), optional
        Record times [s] fitted (default: the whole record).

    Returns
    -------
    Identification
        ``kind`` "trajectory"; ``names`` the dotted paths, values and standard errors in SI;
        ``config`` the TOML snippet for ``rigdyn run`` with the estimates in place; ``overlay``
        the measured and simulated series on the record's time; ``settings`` the window [s], start
        values, scan, time shift [s], noise estimates [rad/s], periods [s] and method.

    Raises
    ------
    ConfigError
        One line each: an unsupported scenario or parameter path, a bad config, a record without the
        needed variables or units, a window outside the record or with fewer than 3 stick-slip cycles,
        parameters the data cannot identify (rank-deficient), a model that does not stick-slip at the
        start values, or a fit that does not converge (with what to try).
    """
    started = time.perf_counter()
    from rigdyn.scenarios import registry

    if scenario not in SIMULATORS:
        registry.get(scenario)  # an unknown id fails here, listing the registered ones
        raise ConfigError("scenario", scenario, f"a scenario with a simulator for trajectory fits: "
                                                f"{', '.join(SIMULATORS)}")
    simulator = SIMULATORS[scenario]
    config_type = registry.get(scenario).Config
    paths = _parameter_paths(parameters, simulator)
    base = copy.deepcopy(dict(config or {}))
    if "scenario" in base:
        given = base.pop("scenario")
        if given != scenario:
            raise ConfigError("config.scenario", given, f"{scenario!r}, the scenario fitted (or no key)")
    start_config: Config = config_type.from_dict(base)
    rec = _Record(record, simulator, window_s)
    problem = _Problem(scenario, simulator, base, paths, rec, config_type)
    dumped = start_config.model_dump()
    config_values = np.array([float(_get(dumped, p)) for p in paths])
    scales = np.where(config_values != 0, np.abs(config_values), 1.0)

    # the start value of the first parameter from the frequency scan
    scan = _scan(problem, config_values)
    theta0 = config_values.copy()
    if math.isfinite(scan["start"]):
        theta0[0] = scan["start"]
    shift0 = problem.lead(theta0)
    bounds_theta = [_bounds(config_type, p) for p in paths]
    shift_bound = 0.45 * rec.period

    def to_u(theta, shift):  # solver coordinates: parameters / config values, shift / period
        return np.concatenate([np.asarray(theta) / scales, [shift / rec.period]])

    def from_u(u):
        u = np.asarray(u)
        return u[:-1] * scales, float(u[-1] * rec.period)

    lower = to_u([b[0] for b in bounds_theta], -shift_bound)
    upper = to_u([b[1] for b in bounds_theta], shift_bound)

    def residual_model(end: float):
        y, channel, masks = rec.stacked(end)
        times = rec.t[rec.t <= end]

        def model(_x, *u):
            theta, shift = from_u(u)
            try:
                series, _ = problem.simulate(theta, shift, times)
            except ConfigError:
                return np.full(y.size, 1e6)  # a trial point without stick-slip: a large residual, not a crash
            return np.concatenate([series[name][m[rec.t <= end]] for name, m in zip(rec.names, masks)])
        return model, y, channel

    u = np.clip(to_u(theta0, shift0), lower, upper)
    names_u = (*paths, "time_shift_s")
    units_u = (*(simulator.fittable[p] for p in paths), "s")
    horizons = sorted({min(rec.window[1], rec.t_ref + 4 * rec.period),
                       min(rec.window[1], rec.window[0] + (rec.window[1] - rec.window[0]) / 3), rec.window[1]})
    counts: dict[str, int] = {}  # simulations of the record by stage

    def tick(stage: str) -> None:
        counts[stage] = counts.get(stage, 0) + problem.evaluations - sum(counts.values())

    _check_rank(problem, residual_model(rec.window[1]), u, names_u, "the start values")
    tick("rank check")
    for end in horizons:  # growing horizons, channels weighted alike
        model, y, channel = residual_model(end)
        u = least_squares(lambda v: model(None, *v) - y, u, method="trf", x_scale="jac", bounds=(lower, upper),
                          xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=100 * u.size).x
    residual = model(None, *u) - y
    dof = max(y.size - u.size, 1)
    sigma_channel = np.array([math.sqrt(np.sum(residual[channel == i] ** 2)
                                        / max(np.sum(channel == i) * dof / y.size, 1))
                              for i in range(len(rec.names))])
    sigma_channel = np.where(sigma_channel > 0, sigma_channel, 1.0)
    tick("horizons")
    # the last pass: each channel weighted by its noise, covariance from the Jacobian
    fit = fit_least_squares(model, np.arange(y.size, dtype=float), y, u, names=names_u, units=units_u,
                            sigma=sigma_channel[channel], bounds=(lower, upper))
    u = fit.values
    tick("weighted fit")
    theta, shift = from_u(u)
    _check_rank(problem, (model, y, channel), u, names_u, "the estimate", sigma_channel[channel])
    series, period = problem.simulate(theta, shift, rec.t)
    converged = fit.success and abs(period - rec.period) <= PERIOD_SIGMAS * rec.period_stderr + 1e-9 * rec.period
    if not converged:
        raise ConfigError("parameters", ", ".join(f"{p} = {v:.6g}" for p, v in zip(paths, theta)),
                          f"values of a converged fit: the fit stopped with a simulated period of {period:.5g} s "
                          f"against the record's {rec.period:.5g} +- {rec.period_stderr:.2g} s ({fit.message}); try a "
                          "shorter window_s, start values closer to the record in config, or fewer parameters")

    # back to SI from the solver's coordinates
    factor = np.concatenate([scales, [rec.period]])
    cov_full = fit.covariance * np.outer(factor, factor)
    values_full = u * factor
    fit_si = FitResult(names=fit.names, values=values_full, stderr=np.sqrt(np.diag(cov_full)), covariance=cov_full,
                       residuals=fit.residuals, units=fit.units, rss=fit.rss, dof=fit.dof, success=fit.success,
                       message=fit.message)
    p = len(paths)
    values, cov = values_full[:p], cov_full[:p, :p]
    stderr = np.sqrt(np.diag(cov))
    tick("rank check")
    curvature = _curvature_check(model, y, sigma_channel[channel], u, fit)
    tick("curvature check")
    warnings = list(estimate_warnings(paths, values, stderr,
                                      (np.array([b[0] for b in bounds_theta]), np.array([b[1] for b in bounds_theta]))))
    for name, ratios in zip(paths, curvature):
        if not all(CURVATURE_RANGE[0] <= r <= CURVATURE_RANGE[1] for r in ratios):
            warnings.append(f"{name}: the cost at +-2 standard errors rises by {ratios[0]:.2g} and {ratios[1]:.2g} "
                            "times what the Jacobian predicts, so its standard error is unreliable (non-smooth or "
                            "nonlinear response there)")
    snippet: dict[str, Any] = {"scenario": scenario, **copy.deepcopy(base)}
    for path, value in zip(paths, values):
        _set(snippet, path, float(value))
    overlay = _overlay(rec, series, simulator)
    settings = {
        "method": "single shooting on the settled limit cycle, anchored on a stick onset, with a fitted time shift; "
                  "start of the first parameter from a frequency scan; trust-region least squares over growing "
                  "horizons, last pass weighted by the channel noise",
        "window_s": rec.window,
        "variables": tuple(rec.names),
        "start_values": dict(zip(paths, map(float, theta0))),
        "config_values": dict(zip(paths, map(float, config_values))),
        "scan": scan,
        "horizons_s": tuple(float(h) for h in horizons),
        "time_shift_s": float(values_full[-1]),
        "time_shift_stderr_s": float(fit_si.stderr[-1]),
        "noise_sigma": dict(zip(rec.names, map(float, sigma_channel))),
        "measured_period_s": rec.period,
        "measured_period_stderr_s": rec.period_stderr,
        "simulated_period_s": period,
        "settle_s": simulator.settle_s(start_config),
        "rtol": float(start_config.rtol),
        "curvature_ratios": dict(zip(paths, curvature)),
        "simulations": counts,
        "elapsed_s": time.perf_counter() - started,
    }
    return Identification(kind="trajectory", names=paths, values=values, stderr=stderr, covariance=cov,
                          units=tuple(simulator.fittable[p] for p in paths), fit=fit_si, settings=settings,
                          overlay=overlay, config=snippet, warnings=tuple(warnings), fits=(fit_si,))


def _parameter_paths(parameters: Sequence[str], simulator) -> tuple[str, ...]:
    if isinstance(parameters, str):
        parameters = (parameters,)
    paths = tuple(parameters)
    allowed = f"dotted config fields of {simulator.scenario}: {', '.join(simulator.fittable)}"
    if not paths:
        raise ConfigError("parameters", paths, f"at least one of the {allowed}")
    for path in paths:
        if path not in simulator.fittable:
            raise ConfigError("parameters", path, allowed)
    if len(set(paths)) != len(paths):
        raise ConfigError("parameters", paths, "each field once")
    return paths


def _bounds(config_type, path: str) -> tuple[float, float]:
    """Bounds of a field from its pydantic constraints (gt/ge 0 -> 0; none -> -inf)."""
    import annotated_types as at

    model = config_type
    keys = path.split(".")
    for key in keys[:-1]:
        model = model.model_fields[key].annotation
    info = model.model_fields[keys[-1]]
    low = -math.inf
    for meta in info.metadata:
        if isinstance(meta, (at.Gt, at.Ge)):
            low = float(getattr(meta, "gt", getattr(meta, "ge", -math.inf)))
    return low, math.inf


def _scan(problem: _Problem, values: np.ndarray) -> dict[str, Any]:
    """Simulated stick-slip frequency [Hz] over factors of the first parameter's config value, inverted
    at the record's frequency."""
    target = 1.0 / problem.rec.period
    half_width = problem.rec.period_stderr / problem.rec.period ** 2
    out = {"parameter": problem.paths[0], "values": (), "frequency_hz": (), "measured_frequency_hz": float(target),
           "start": math.nan}
    if not values[0] > 0:
        return out
    *_, period = problem.cycle(values)
    if math.isfinite(period) and abs(1.0 / period - target) <= 2 * half_width:
        return out  # the config value already gives the record's frequency
    grid = values[0] * np.asarray(SCAN_FACTORS)
    freq = []
    for v in grid:
        theta = values.copy()
        theta[0] = v
        try:
            *_, period = problem.cycle(theta)
        except ConfigError:
            period = math.nan
        freq.append(1.0 / period if math.isfinite(period) else math.nan)
    freq = np.asarray(freq)
    cal = calibrate(grid, freq, target, half_width)
    return out | {"values": tuple(map(float, grid)), "frequency_hz": tuple(map(float, freq)), "start": float(cal.value)}


def _jacobian(model, u: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of the weighted residuals in solver coordinates (step 1e-6 relative)."""
    cols = []
    for i in range(u.size):
        h = 1e-6 * max(abs(u[i]), 1e-3)
        up, down = u.copy(), u.copy()
        up[i] += h
        down[i] -= h
        cols.append((np.asarray(model(None, *up)) - np.asarray(model(None, *down))) / (2 * h) / weights)
    return np.column_stack(cols)


def _check_rank(problem: _Problem, model_y_channel, u, names, where: str, weights=None) -> None:
    """Refuse a fit whose Jacobian (columns normalised) is numerically rank-deficient, naming the
    parameters that move together without changing the simulated record."""
    model, y, _ = model_y_channel
    jac = _jacobian(model, np.asarray(u, dtype=float), 1.0 if weights is None else weights)
    norms = np.linalg.norm(jac, axis=0)
    dead = [names[i] for i in range(len(names)) if norms[i] == 0 or not np.isfinite(norms[i])]
    if dead:
        raise ConfigError("parameters", ", ".join(dead),
                          f"parameters the record determines: at {where} the simulated record does not change "
                          "with them; fix them in config")
    _, s, vt = np.linalg.svd(jac / norms, full_matrices=False)
    if s[-1] < RANK_LIMIT * s[0]:
        change = vt[-1] / norms  # the null direction in solver coordinates: relative changes of the parameters
        involved = [names[i] for i in np.flatnonzero(np.abs(change) >= 0.2 * np.abs(change).max())]
        raise ConfigError("parameters", ", ".join(involved),
                          f"parameters the record determines: at {where} a joint change of these leaves the "
                          f"simulated record unchanged (singular-value ratio {s[-1] / s[0]:.1e}); fix all but one "
                          "in config")


def _curvature_check(model, y, sigma, u, fit: FitResult) -> list[tuple[float, float]]:
    """For each parameter: the rise of the weighted cost at -2 and +2 standard errors along its error
    direction (the columns of the covariance), divided by the rise of 4 s^2 that the Jacobian predicts."""
    s2 = fit.rss / fit.dof
    out = []
    for i in range(u.size - 1):
        direction = fit.covariance[:, i] / math.sqrt(fit.covariance[i, i]) if np.isfinite(fit.covariance[i, i]) \
            and fit.covariance[i, i] > 0 else None
        if direction is None:
            out.append((math.nan, math.nan))
            continue
        ratios = []
        for sign in (-1.0, 1.0):
            r = (np.asarray(model(None, *(u + 2 * sign * direction))) - y) / sigma
            ratios.append(float((r @ r - fit.rss) / (4 * s2)))
        out.append(tuple(ratios))
    return out


def _overlay(rec: _Record, series: dict[str, np.ndarray], simulator) -> xr.Dataset:
    data = {}
    for name in rec.names:
        unit = simulator.variables[name]
        data[f"{name}_measured"] = ("time", rec.values[name], {"units": unit, "long_name": f"measured {name}"})
        data[f"{name}_model"] = ("time", series[name],
                                 {"units": unit, "long_name": f"simulated {name} at the estimate"})
        data[f"{name}_residual"] = ("time", rec.values[name] - series[name],
                                    {"units": unit, "long_name": f"measured minus simulated {name}"})
    return xr.Dataset(data, coords={"time": ("time", rec.t, {"units": "s", "long_name": "record time"})})
