"""The 1-DOF drill string's stick-slip orbit continued in the mean top speed: where stick-slip stops.

The plant of Fig. 4.3 with a constant top speed (``top_amplitude = 0``) is autonomous, and for the
thesis parameters it settles onto a stick-slip limit cycle. :func:`rigdyn.drillstring.orbits.stick_slip_branch`
finds that orbit at the start speed (3.419 rad/s, section 4.1.2) from a settled simulation and continues it
down and up in the top speed, on the section bit speed = top speed, with the period, stick duration,
bit-speed range and nontrivial Floquet multiplier along it, and locates the top speed where the stick
phase vanishes (the slip arc from break-away touches bit speed 0 instead of crossing it).

The branch is checked against plain simulations from rest: at each of a few top speeds the branch's orbit
there (its nearest point, corrected by Newton's method on the section at that speed) against the
simulation's settled stop-to-stop period, stick duration and largest bit speed; and at the located speed
minus and plus a small offset, a simulation that still sticks every period below it and never sticks
after its first break-away above it. The only thesis number in reach is the Fig. 4.3 frequency, to which
the BHA inertia J was fitted: its match is calibration, not evidence.
"""

from __future__ import annotations

import math

import matplotlib.figure
import numpy as np
import pydantic
import xarray as xr

from rigdyn.analysis.continuation import periodic_orbit
from rigdyn.config import Config, FieldError
from rigdyn.core.system import Params
from rigdyn.drillstring.models import OneDofParams, one_dof
from rigdyn.drillstring.orbits import BIT_SPEED, StickSlipBranch, stick_slip_branch, stick_slip_measures
from rigdyn.integrate.solve import solve
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.drill_common import OneDofPlant
from rigdyn.scenarios.registry import register

__all__ = ["DrillContinuationConfig", "DrillStickSlipContinuation", "settled_simulation"]

Positive = pydantic.PositiveFloat
THESIS_FREQUENCY_HZ = 0.545  # Fig. 4.3: dominant bit-speed frequency, the target J was inferred from
EVENT_ERROR_STEPS = 1000  # steps of a period over which the integrator's per-step error can add up (bound)
SUPERSTABLE = 1e-6  # [1] the nontrivial multiplier of an orbit with a stick phase is 0 up to the monodromy's error
SIDES = ("below", "above")
# what settled_simulation() and branch_at() give, compared field by field: key, unit, long name
SIMULATED_FIELDS = (
    ("period", "s", "mean stop-to-stop period"),
    ("period_spread", "s", "spread (max - min) of the recorded stop-to-stop periods"),
    ("stick_duration", "s", "duration of the last complete stick phase"),
    ("bit_speed_min", "rad/s", "smallest sampled bit speed over the last period"),
    ("bit_speed_max", "rad/s", "largest sampled bit speed over the last period"),
    ("stops", "1", "stick phases in the record"),
)
BRANCH_FIELDS = (
    ("period", "s", "period"),
    ("stick_duration", "s", "stick duration"),
    ("bit_speed_min", "rad/s", "smallest bit speed"),
    ("bit_speed_max", "rad/s", "largest bit speed"),
)


class ContinuationSettings(Config):
    """Step control and tolerances of the continuation of the stick-slip orbit."""

    step: Positive = 0.05  # first arclength step (top speed [rad/s]; states over their magnitude)
    max_step: Positive = 1.0  # largest arclength step, same units as step
    max_points: int = pydantic.Field(200, ge=2)  # points per direction (down, up) at most
    settle_s: Positive = 60.0  # simulated time from rest before the first orbit is corrected [s]
    rtol: float = pydantic.Field(1e-11, gt=0, lt=1)  # relative tolerance of the shooting and variational flows [1]
    atol: Positive = 1e-12  # absolute tolerance of the shooting, in each state's unit (rad, rad/s)
    locate_tol: Positive = 1e-12  # tolerance of the top speed where the stick phase vanishes [rad/s]


class SimulationSettings(Config):
    """The simulations from rest that the branch is compared with."""

    top_speeds_rad_s: tuple[Positive, ...] = pydantic.Field((1.0, 3.419, 10.0, 18.0),
                                                            min_length=1)  # top speeds of the settled simulations
    duration_s: Positive = 40.0  # length of each settled simulation from rest [s]
    record_s: Positive = 8.0  # its last part, sampled and measured (at least three periods) [s]
    save_step_s: Positive = 2e-5  # sampling step of the recorded part [s] (sets the error of the sampled peak)
    rtol: float = pydantic.Field(1e-11, gt=0, lt=1)  # relative tolerance of the simulations [1]
    vanishing_offset_rad_s: Positive = 1e-4  # offset below and above the located vanishing speed [rad/s]
    vanishing_duration_s: Positive = 40.0  # length of the simulations either side of the vanishing [s]
    vanishing_max_step_s: Positive = 3e-5  # largest step there [s], below the stick phase just below (1.2e-4 s)

    @pydantic.model_validator(mode="after")
    def _record_inside(self):
        self.require(self.record_s < self.duration_s, {"record_s": f"a time < duration_s = {self.duration_s} [s]",
                                                       "duration_s": f"a time > record_s = {self.record_s} [s]"})
        self.require_order("save_step_s", "record_s", strict=True, unit="s")
        return self


class DrillContinuationConfig(OneDofPlant):
    """The Fig. 4.3 plant (1-DOF, SI; :class:`~rigdyn.scenarios.drill_common.OneDofPlant`, as in ``fig4.3``)
    with a constant top speed, its stick-slip orbit continued over a range of top speeds, and the
    simulations it is compared with. The top-speed perturbation of Fig. 4.3 is off (``top_amplitude = 0``):
    the orbit is then autonomous.
    """

    start_top_speed_rad_s: Positive = 3.419  # top speed w_t of the first orbit (section 4.1.2), inside the range
    top_speed_range_rad_s: tuple[Positive, Positive] = (0.5, 25.0)  # lowest and highest top speed of the branch
    continuation: ContinuationSettings = ContinuationSettings()  # step control and tolerances of the branch
    simulations: SimulationSettings = SimulationSettings()  # the simulations the branch is compared with

    @pydantic.model_validator(mode="after")
    def _consistent(self):
        lo, hi = self.top_speed_range_rad_s
        self.require(lo < hi, {"top_speed_range_rad_s": "(lower, upper) with 0 < lower < upper [rad/s]"})
        self.require(lo <= self.start_top_speed_rad_s <= hi, {
            "start_top_speed_rad_s": f"a top speed in top_speed_range_rad_s = ({lo}, {hi}) [rad/s]",
            "top_speed_range_rad_s": f"a range containing start_top_speed_rad_s = {self.start_top_speed_rad_s} "
                                     "[rad/s]"})
        speeds = self.simulations.top_speeds_rad_s
        if not all(lo <= v <= hi for v in speeds):
            # a rule across tables: name the range if the user set it and not the simulations' speeds
            self.require("top_speed_range_rad_s" not in self.model_fields_set or "simulations" in self.model_fields_set,
                         {"top_speed_range_rad_s": "a range containing every simulations.top_speeds_rad_s [rad/s]"})
            raise FieldError(("simulations", "top_speeds_rad_s"), speeds,
                             f"top speeds inside top_speed_range_rad_s = ({lo}, {hi}) [rad/s]")
        return self

    def params(self, top_speed: float | None = None) -> OneDofParams:
        """The plant at ``top_speed`` [rad/s] (default: the start speed), with a constant top speed."""
        return self.plant_params(top_speed=float(self.start_top_speed_rad_s if top_speed is None else top_speed),
                                 top_amplitude=0.0)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter set of the run: the plant at the start speed (the continuation and the simulations
        vary the top speed about it)."""
        return {"plant": self.params()}


def settled_simulation(params: OneDofParams, sim: SimulationSettings) -> dict[str, float]:
    """A simulation from rest (bit stuck, string untwisted) at ``params.top_speed``, measured on its record:
    mean and spread of the stop-to-stop periods [s], the last complete stick phase [s], the bit-speed range
    over the last complete period [rad/s] (sampled every ``save_step_s``), and the stops recorded [1]."""
    system = one_dof(params)
    start = sim.duration_s - sim.record_s
    sol = solve(system, [0.0, 0.0], (0.0, sim.duration_s), save_at=np.arange(start, sim.duration_s, sim.save_step_s),
                rtol=sim.rtol, atol=sim.rtol * 0.1, event_tol=1e-13)
    names = np.array([g.name for g in system.guards])[sol.event_guard] if sol.event_t.size else np.array([])
    stuck = sol.event_mode_after == system.mode_index("stick")
    sticks = sol.event_t[(names == "stop") & stuck]
    sticks = sticks[sticks >= start]
    breaks = sol.event_t[names == "break-away"]
    out = dict.fromkeys(("period", "period_spread", "stick_duration", "bit_speed_min", "bit_speed_max"), math.nan)
    out["stops"] = float(sticks.size)
    if sticks.size >= 3:
        periods = np.diff(sticks)
        later = breaks[breaks > sticks[-2]]
        window = (sol.t >= sticks[-2]) & (sol.t < sticks[-1])
        w = sol.x[window, BIT_SPEED]
        out |= {"period": float(periods.mean()), "period_spread": float(np.ptp(periods)),
                "stick_duration": float(later[0] - sticks[-2]) if later.size else math.nan,
                "bit_speed_min": float(w.min()), "bit_speed_max": float(w.max())}
    return out


def stops_after_breakaway(params: OneDofParams, sim: SimulationSettings) -> tuple[int, int]:
    """A simulation from rest over ``vanishing_duration_s``: (break-aways, stops that stick the bit after
    the first break-away)."""
    system = one_dof(params)
    sol = solve(system, [0.0, 0.0], (0.0, sim.vanishing_duration_s), save_at=[sim.vanishing_duration_s],
                rtol=sim.rtol, atol=sim.rtol * 0.1, event_tol=1e-13, max_step=sim.vanishing_max_step_s)
    names = np.array([g.name for g in system.guards])[sol.event_guard] if sol.event_t.size else np.array([])
    breaks = sol.event_t[names == "break-away"]
    stops = sol.event_t[(names == "stop") & (sol.event_mode_after == system.mode_index("stick"))]
    first = breaks[0] if breaks.size else math.inf
    return int(breaks.size), int(np.count_nonzero(stops > first))


def branch_at(config: DrillContinuationConfig, branch: StickSlipBranch, top_speed: float) -> dict[str, float]:
    """The branch's orbit at ``top_speed`` [rad/s]: the secant between the two branch points around it as the
    guess (twist on the section and period, linear in the top speed), corrected by Newton's method on the
    section bit speed = ``top_speed``, as a continuation step of that length would; and its measures."""
    c = config.continuation
    points = sorted(((float(v), o) for leg in (branch.down, branch.up) if leg is not None
                     for v, o in zip(leg.parameter, leg.orbits)), key=lambda p: p[0])
    speeds = np.array([v for v, _ in points])
    j = int(np.clip(np.searchsorted(speeds, top_speed), 1, speeds.size - 1))
    (va, a), (vb, b) = points[j - 1], points[j]
    f = (top_speed - va) / (vb - va) if vb > va else 0.0
    x0 = (1 - f) * np.asarray(a.x0, dtype=float) + f * np.asarray(b.x0, dtype=float)
    x0[BIT_SPEED] = top_speed
    params = config.params(top_speed)
    orbit = periodic_orbit(one_dof(params), x0, (1 - f) * a.period + f * b.period, section=(BIT_SPEED, top_speed),
                           mode0="slip", rtol=c.rtol, atol=c.atol)
    nearest = va if abs(va - top_speed) <= abs(vb - top_speed) else vb
    if not orbit.converged or orbit.n_events < 2:
        return {"converged": 0.0, "from": nearest} | dict.fromkeys(
            ("period", "stick_duration", "bit_speed_min", "bit_speed_max"), math.nan)
    m = stick_slip_measures(params, orbit)
    return {"converged": 1.0, "from": nearest, "period": m["period"], "stick_duration": m["stick_duration"],
            "bit_speed_min": m["bit_speed_min"], "bit_speed_max": m["bit_speed_max"]}


def _var(dims, values, units: str, long_name: str) -> xr.Variable:
    return xr.Variable(dims, np.asarray(values), {"units": units, "long_name": long_name})


def comparison_dataset(config: DrillContinuationConfig, branch: StickSlipBranch) -> xr.Dataset:
    """The branch at each simulation speed beside the settled simulation there, and the simulations on
    either side of the vanishing speed."""
    sim = config.simulations
    speeds = [float(v) for v in sim.top_speeds_rad_s]
    on_branch = [branch_at(config, branch, v) for v in speeds]
    simulated = [settled_simulation(config.params(v), sim) for v in speeds]
    d = ("simulation",)
    fields = {f"sim_{key}": _var(d, [s[key] for s in simulated], unit, f"simulation: {text}")
              for key, unit, text in SIMULATED_FIELDS}
    fields |= {f"branch_{key}_at_sim": _var(d, [b[key] for b in on_branch], unit, f"branch: {text} at that top speed")
               for key, unit, text in BRANCH_FIELDS}
    fields["branch_at_sim_converged"] = _var(d, [b["converged"] for b in on_branch], "1",
                                             "1: Newton's method from the nearest branch point converged there")
    fields["branch_at_sim_from"] = _var(d, [b["from"] for b in on_branch], "rad/s",
                                        "the nearest branch point of the two the guess interpolates between")
    ds = xr.Dataset(fields, coords={"simulation_top_speed": (
        "simulation", np.array(speeds), {"units": "rad/s", "long_name": "top speed of the settled simulation"})})
    v_g, delta = branch.stick_vanishes_at, sim.vanishing_offset_rad_s
    checks = [stops_after_breakaway(config.params(v), sim) if math.isfinite(v) else (0, 0)
              for v in (v_g - delta, v_g + delta)]
    s = ("side",)
    ds["vanishing_check_top_speed"] = _var(s, [v_g - delta, v_g + delta], "rad/s",
                                           "top speed of the simulation just below / above the vanishing")
    ds["vanishing_check_breakaways"] = _var(s, [c[0] for c in checks], "1", "break-aways in that simulation")
    ds["vanishing_check_stops"] = _var(s, [c[1] for c in checks], "1",
                                       "stick phases after the first break-away in that simulation")
    ds = ds.assign_coords(side=("side", list(SIDES), {"units": "1", "long_name": "side of the vanishing speed"}))
    return ds


def _tolerances(config: DrillContinuationConfig) -> dict[str, float]:
    """The integration error bounds of the comparison with the simulations: event times [s] and the larger
    relative tolerance [1] of the two computations."""
    rtol = max(config.simulations.rtol, config.continuation.rtol)
    return {"time": EVENT_ERROR_STEPS * rtol, "rtol": rtol}


@register
class DrillStickSlipContinuation:
    id = "continuation.drill_stick_slip"
    title = "The 1-DOF drill-string's stick-slip orbit continued in the top speed: where the stick phase vanishes"
    Config = DrillContinuationConfig

    def quick_config(self) -> DrillContinuationConfig:
        return DrillContinuationConfig(
            continuation=ContinuationSettings(step=0.5, max_step=3.0, max_points=12, settle_s=20.0, rtol=1e-9,
                                              atol=1e-10, locate_tol=1e-7),
            simulations=SimulationSettings(duration_s=20.0, record_s=6.0, save_step_s=1e-4, rtol=1e-9,
                                           vanishing_offset_rad_s=1e-3, vanishing_duration_s=20.0))

    def run(self, config: DrillContinuationConfig, *, workers: int) -> xr.Dataset:
        c = config.continuation
        branch = stick_slip_branch(config.params(), tuple(config.top_speed_range_rad_s), step=c.step,
                                   max_step=c.max_step, max_points=c.max_points, settle=c.settle_s, rtol=c.rtol,
                                   atol=c.atol, locate_tol=c.locate_tol)
        ds = branch.to_xarray()
        ds["stable"] = _var(("point",), (np.abs(branch.multiplier) < 1.0).astype(np.int64), "1",
                            "1: the orbit is stable (nontrivial multiplier inside the unit circle)")
        ds.update(comparison_dataset(config, branch))
        ds.attrs = ds.attrs | provenance(config)  # the branch's stop reasons and start parameters, then the run's
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        # imported here, not at the top: importing another scenario module registers its scenarios, and the
        # index test attributes them to the module being imported
        from rigdyn.scenarios.drill_open_loop import FREQUENCY_REASON, FREQUENCY_TOLERANCE_HZ, RAD_S_READING

        config = DrillContinuationConfig.model_validate_json(ds.attrs["config"])
        sim, tol = config.simulations, _tolerances(config)
        q: dict[str, Quantity] = {}
        speeds = ", ".join(f"{v:g}" for v in ds["simulation_top_speed"].values)
        start = int(np.flatnonzero(ds["leg"].values == 0)[0])
        period0, stick0 = float(ds["period"][start]), float(ds["stick_duration"][start])
        v0 = float(ds["top_speed"][start])
        q["frequency_at_start_hz"] = Quantity(
            THESIS_FREQUENCY_HZ, 1.0 / period0, "Hz", FREQUENCY_TOLERANCE_HZ, basis="calibrated",
            tolerance_reason=FREQUENCY_REASON,
            explanation=(f"1 / period of the orbit at {v0:g} rad/s with the perturbation off; J = "
                         f"{config.bha_inertia_kgm2:g} kg m^2 is not printed and was inferred (fig4.3) from the "
                         "Fig. 4.3 frequency of the perturbed run, so this match is J's provenance, not a "
                         f"prediction. {RAD_S_READING}."))
        q["stick_slip_at_start_s"] = Quantity(
            None, stick0, "s", None, ok=bool(stick0 > 0 and int(ds["n_events"][start]) == 2),
            claim=f"at the start speed {v0:g} rad/s (section 4.1.2) the orbit sticks once per period (a stop and a "
                  "break-away, stick duration > 0); value: the stick duration")
        lo = config.top_speed_range_rad_s[0]
        reached = float(ds["top_speed"].min())
        q["branch_reaches_lower_bound_rad_s"] = Quantity(
            None, reached, "rad/s", None, ok=bool(reached <= lo * (1 + 1e-9)),
            claim=f"the downward continuation reaches the lower bound {lo:g} rad/s (no failed step on the way); "
                  "value: the lowest top speed of the branch")
        mu = float(np.max(np.abs(ds["multiplier"].values)))
        q["branch_multiplier_max"] = Quantity(
            None, mu, "1", None, ok=bool(mu <= SUPERSTABLE and np.all(ds["stable"].values == 1)),
            claim=f"every orbit of the branch is stable, its nontrivial Floquet multiplier 0 to {SUPERSTABLE:g} "
                  "(the stick phase forgets the state; the bound is the monodromy's numerical error); value: the "
                  "largest modulus")
        time_tol = tol["time"]
        reason = (f"{EVENT_ERROR_STEPS} rtol x 1 s = {time_tol:.1g} s: both are differences of located event times, "
                  f"each carrying the integrators' error, at most rtol = {tol['rtol']:g} per step relative to the "
                  f"~1 s time scale of the orbit, added over up to {EVENT_ERROR_STEPS} steps of a period")
        d_period = np.abs(ds["branch_period_at_sim"].values - ds["sim_period"].values)
        spread = ds["sim_period_spread"].values
        worst = float(np.max(d_period)) if d_period.size else math.nan
        q["period_vs_simulations_s"] = Quantity(
            None, worst, "s", None, ok=bool(np.all(d_period <= time_tol) and np.all(spread <= time_tol)),
            claim=f"at the top speeds {speeds} rad/s the branch's period equals the mean stop-to-stop period of a "
                  f"simulation from rest, settled over its last {sim.record_s:g} s (spread of its periods within the "
                  f"same bound), within {reason}; value: the largest difference")
        d_stick = np.abs(ds["branch_stick_duration_at_sim"].values - ds["sim_stick_duration"].values)
        q["stick_duration_vs_simulations_s"] = Quantity(
            None, float(np.max(d_stick)), "s", None, ok=bool(np.all(d_stick <= time_tol)),
            claim=f"at the top speeds {speeds} rad/s the branch's stick duration equals the settled simulation's "
                  f"last stick phase (stop to break-away) within {reason}; value: the largest difference")
        k_over_j = config.string_stiffness_nm_per_rad / config.bha_inertia_kgm2
        w_max, w_t = ds["branch_bit_speed_max_at_sim"].values, ds["simulation_top_speed"].values
        # at the peak J w_b'' = k (w_t - w_b): the samples every dt miss it by at most (k/J)(w_max - w_t) dt^2 / 8
        sampling = k_over_j * (w_max - w_t) * sim.save_step_s ** 2 / 8
        peak_tol = sampling + EVENT_ERROR_STEPS * tol["rtol"] * w_max
        d_peak = w_max - ds["sim_bit_speed_max"].values
        q["bit_speed_max_vs_simulations_rad_s"] = Quantity(
            None, float(np.max(np.abs(d_peak))), "rad/s", None,
            ok=bool(np.all(np.abs(d_peak) <= peak_tol) and np.all(ds["sim_bit_speed_min"].values == 0.0)),
            claim=f"at the top speeds {speeds} rad/s the branch's largest bit speed equals the settled simulation's "
                  f"largest sample over its last period within (k/J)(w_max - w_t) dt^2/8 (the sampling every dt = "
                  f"{sim.save_step_s:g} s misses the peak, where J w_b'' = k (w_t - w_b), by at most that; "
                  f"{np.max(sampling):.1g} rad/s at most) + {EVENT_ERROR_STEPS} rtol w_max (integration), and "
                  "both sit at 0 while stuck; value: the largest difference")
        v_g = float(ds["stick_vanishes_at"])
        q["stick_vanishes_at_rad_s"] = Quantity(
            None, v_g, "rad/s", None, basis="reported",
            explanation=(f"the top speed where the stick phase vanishes (the break-away arc's lowest bit speed reaches "
                         f"0), located to {config.continuation.locate_tol:g} rad/s; the thesis gives no such speed "
                         "(NaN: none inside the range)"))
        q["period_at_vanishing_s"] = Quantity(
            None, float(ds["vanishing_period"]), "s", None, basis="reported",
            explanation="period of the orbit where the stick phase vanishes (the thesis gives none)")
        q["bit_speed_max_at_vanishing_rad_s"] = Quantity(
            None, float(ds["vanishing_bit_speed_max"]), "rad/s", None, basis="reported",
            explanation="largest bit speed of the orbit where the stick phase vanishes (the thesis gives none)")
        stops = ds["vanishing_check_stops"].values
        breaks = ds["vanishing_check_breakaways"].values
        periods = int(sim.vanishing_duration_s / float(ds["vanishing_period"])) if math.isfinite(v_g) else 0
        delta = sim.vanishing_offset_rad_s
        below_ok = bool(math.isfinite(v_g) and stops[0] >= periods - 1 and stops[0] <= breaks[0] <= stops[0] + 1)
        above_ok = bool(math.isfinite(v_g) and stops[1] == 0 and breaks[1] == 1)
        outside = bool(delta > 10 * config.continuation.locate_tol)  # the offset exceeds the location's uncertainty
        # near the vanishing the stick phase lasts C sqrt(v_g - v): C from the branch's last upward point
        up = np.flatnonzero(ds["leg"].values == 1)
        last = up[-1] if up.size else start
        gap = v_g - float(ds["top_speed"][last])
        c_sqrt = float(ds["stick_duration"][last]) / math.sqrt(gap) if gap > 0 else math.nan
        expected = c_sqrt * math.sqrt(delta)
        resolved = bool(sim.vanishing_max_step_s <= expected)
        q["stick_vanishing_bracketed"] = Quantity(
            None, float(stops[0] - stops[1]), "1", None, ok=below_ok and above_ok and outside and resolved,
            claim=f"a simulation from rest at the located speed - {delta:g} rad/s sticks once a period after its "
                  f"first break-away (>= {max(periods - 1, 0)} stick phases in {sim.vanishing_duration_s:g} s), and "
                  f"one at + {delta:g} rad/s never sticks after it; the offset is > 10 x the location's tolerance "
                  f"({config.continuation.locate_tol:g} rad/s), and the largest step {sim.vanishing_max_step_s:g} s "
                  f"is no longer than the stick phase just below, about C sqrt({delta:g} rad/s) = {expected:.2g} s "
                  "(C = stick duration / sqrt(distance to the located speed) at the branch's last point), so the "
                  "integrator cannot step over it; value: stick phases below minus above")
        return q

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        setup = setup_of(self, ds)
        fig = matplotlib.figure.Figure(figsize=(9, 9), layout="constrained")
        axes = fig.subplots(3, 1, sharex=True)
        v, v_sim = ds["top_speed"].values, ds["simulation_top_speed"].values
        v_g = float(ds["stick_vanishes_at"])
        stable = ds["stable"].values == 1
        panels = [
            (axes[0], [("period", "branch")], [("sim_period", "settled simulations")], "period [s]",
             float(ds["vanishing_period"])),
            (axes[1], [("stick_duration", "branch")], [("sim_stick_duration", "settled simulations")],
             "stick duration [s]", 0.0),
            (axes[2], [("bit_speed_max", "branch: largest bit speed"), ("bit_speed_min", "branch: smallest bit speed")],
             [("sim_bit_speed_max", "simulations: largest sample"), ("sim_bit_speed_min", "simulations: smallest")],
             "bit speed [rad/s]", float(ds["vanishing_bit_speed_max"])),
        ]
        for ax, lines, markers, label, at_vanishing in panels:
            for name, text in lines:
                y = ds[name].values
                drawn = ax.plot(v, np.where(stable, y, np.nan), "-", lw=1.2, label=f"{text} (stable)")
                if not stable.all():
                    ax.plot(v, np.where(stable, np.nan, y), "--", lw=1.2, color=drawn[0].get_color(),
                            label=f"{text} (unstable)")
            for name, text in markers:
                ax.plot(v_sim, ds[name].values, "o", mfc="none", ms=7, label=text)
            if math.isfinite(v_g):
                ax.axvline(v_g, color="k", ls=":", lw=1)
                ax.plot([v_g], [at_vanishing], "k*", ms=10, label=f"stick phase vanishes, {v_g:.5f} rad/s")
            ax.set_ylabel(label)
            ax.set_xlabel(r"mean top speed $w_t$ [rad/s]")
            ax.legend(fontsize=7, loc="best")
            ax.grid(alpha=0.3)
        fig.suptitle(setup.title("Fig. 4.3", "1-DOF stick-slip orbit continued in the top speed (A_p = 0)"),
                     fontsize=10)
        return fig
