"""Shared pieces of the drill-string scenarios: runs as Datasets and the measures they report.

Not a scenario itself (it registers nothing). A run is one event-accurate trajectory of the 1-DOF
model or of the 2-DOF model with a top-drive controller, sampled every ``save_step`` seconds, with
the applied motor torque and the reaction torque on the bit recomputed on the samples. Several runs
of a scenario are stacked along a ``run`` dimension.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import ClassVar, Literal

import numpy as np
import pydantic
import xarray as xr

from rigdyn.config import Config
from rigdyn.core.closed_loop import Actuator
from rigdyn.core.system import Params
from rigdyn.drillstring import measures
from rigdyn.drillstring.control import (SOFT_TORQUE, SlidingModeParams, TopDriveParams, drill_loop,
                                        loop_initial_discrete, loop_initial_state, switching_times, top_drive_command,
                                        window_fields)
from rigdyn.drillstring.models import (STICK, OneDofParams, TwoDofParams, one_dof, string_torque_1dof,
                                       string_torque_2dof)
from rigdyn.drillstring.presets import (ACTUATOR_DELAY, ACTUATOR_FLOOR, INFERRED_J_12_DISKS, INFERRED_J_16_DISKS,
                                        OPEN_LOOP_TORQUE, TABLE_3_3, WOB_12_DISKS, load_table, table_3_3_law)
from rigdyn.errors import ConfigError
from rigdyn.drillstring.torque import TorqueLaw, slip_torque
from rigdyn.integrate.solve import solve

Positive = pydantic.PositiveFloat
SAVE_STEP_S = 0.01  # sampling of the stored histories [s]: 50 samples per stick-slip period

_VARIABLES = {
    "top_speed": ("rad/s", "top (motor) angular velocity w_t"),
    "twist": ("rad", "string twist theta_t - theta_b"),
    "bit_speed": ("rad/s", "bit angular velocity w_b"),
    "stuck": ("1", "1 while the bit sticks (mode A), 0 while it slips"),
    "motor_torque": ("N m", "torque applied by the motor T_t (after delay, floor and ceiling)"),
    "bit_torque": ("N m", "reaction torque of the rock on the bit T_b (Eq. 4.5)"),
}


def _grid(duration: float, save_step: float) -> np.ndarray:
    n = int(round(duration / save_step))
    return np.round(np.arange(n + 1) * save_step, 12)


def _dataset(t, columns: dict[str, np.ndarray], events, status: str, parameters: dict) -> xr.Dataset:
    data = {name: ("time", np.asarray(values, dtype=float), {"units": _VARIABLES[name][0],
                                                              "long_name": _VARIABLES[name][1]})
            for name, values in columns.items()}
    ds = xr.Dataset(data, coords={"time": ("time", t, {"units": "s", "long_name": "time"})})
    times, kinds = events
    ds["event_time"] = ("event", np.asarray(times, dtype=float),
                        {"units": "s", "long_name": "time of a stick or slip event"})
    ds["event_kind"] = ("event", np.asarray(kinds, dtype=float),
                        {"units": "1", "long_name": "event: 1 break-away (stick -> slip), 0 slip -> stick, "
                                                    "2 controller switching"})
    ds.attrs["status"] = status
    ds.attrs["parameters"] = json.dumps(parameters, default=_json_number)
    return ds


def _json_number(value):
    return float(value)


def _events(sol, stick_mode: int = STICK) -> tuple[np.ndarray, np.ndarray]:
    names = [g.name for g in sol.system.guards]
    kinds = []
    for k, mode_after in zip(sol.event_guard, sol.event_mode_after):
        name = names[k]
        kinds.append(1.0 if name == "break-away" else (0.0 if name == "stop" and mode_after == stick_mode
                                                       else (2.0 if name == "switch" else 3.0)))
    return sol.event_t, np.array(kinds)


def simulate_one_dof(params: OneDofParams, duration: float, *, save_step: float = SAVE_STEP_S,
                     rtol: float = 1e-10) -> xr.Dataset:
    """One 1-DOF run from rest (stuck, no twist) over [0, duration] [s] as a Dataset."""
    t = _grid(duration, save_step)
    sol = solve(one_dof(params), [0.0, 0.0], (0.0, float(t[-1])), save_at=t, rtol=rtol, atol=rtol * 1e-2)
    x = sol.x
    stuck = sol.mode == STICK
    top = params.top_speed + params.top_amplitude * np.sin(params.top_frequency * sol.t + params.top_phase)
    reaction = np.where(stuck, string_torque_1dof(sol.t, x, params), slip_torque(np.maximum(x[:, 1], 0.0), params.law))
    columns = {"top_speed": top, "twist": x[:, 0], "bit_speed": x[:, 1], "stuck": stuck,
               "bit_torque": reaction}
    return _dataset(sol.t, columns, _events(sol), sol.status.name, {"plant": params.as_dict()})


def applied_torque(t, x, controller: TopDriveParams, delay: float, x0) -> np.ndarray:
    """The motor torque [N m] on the samples: the command at t - delay on the states at t - delay.

    ``x`` (n, 10) are the loop's states at the times ``t`` [s]; before 0 the history is ``x0``.
    Delayed states are interpolated linearly (exact when the delay is a multiple of the step). At a
    switch-on instant the controller states take their restart values, as the reset does.
    """
    t = np.asarray(t, dtype=float)
    tc = t - delay
    xs = np.empty((t.size, x.shape[1]))
    for j in range(x.shape[1]):
        xs[:, j] = np.where(tc <= t[0], x0[j], np.interp(tc, t, x[:, j]))
    on_times = [w[0] for w in controller.windows()]
    pc = controller.to_array()
    out = np.empty(1)
    torque = np.empty(t.size)
    empty = np.empty(0)
    zc = np.zeros(1)
    for i in range(t.size):
        y, xc = xs[i, :3], xs[i, 3:].copy()
        if any(abs(tc[i] - on) < 1e-9 for on in on_times):
            xc[:] = 0.0
            if controller.LAW == SOFT_TORQUE:
                xc[1] = controller.k_hat * y[1] + controller.c_hat * (y[0] - y[2])
        top_drive_command(tc[i], y, empty, xc, zc, pc, out)
        torque[i] = out[0]
    return torque


def simulate_loop(plant: TwoDofParams, controller: TopDriveParams, duration: float, *, delay: float = 0.0,
                  save_step: float = SAVE_STEP_S, rtol: float = 1e-10) -> xr.Dataset:
    """One run of the 2-DOF model with a top-drive controller, from rest, over [0, duration] [s]."""
    loop = drill_loop(plant, controller, delay=delay)
    t = _grid(duration, save_step)
    x0 = loop_initial_state(loop)
    stops = switching_times(controller, delay) if delay > 0 else ()  # the torque jumps there
    sol = solve(loop, x0, (0.0, float(t[-1])), save_at=t, rtol=rtol, atol=rtol * 1e-2,
                z0=loop_initial_discrete(controller), tstops=[s for s in stops if 0 < s < t[-1]])
    x = sol.x
    stuck = sol.mode == STICK
    reaction = np.where(stuck, string_torque_2dof(x[:, :3], plant), slip_torque(np.maximum(x[:, 2], 0.0), plant.law))
    columns = {"top_speed": x[:, 0], "twist": x[:, 1], "bit_speed": x[:, 2], "stuck": stuck,
               "motor_torque": applied_torque(sol.t, x, controller, delay, x0), "bit_torque": reaction}
    parameters = {"plant": plant.as_dict(), "controller": dataclasses.asdict(controller),
                  "controller_type": type(controller).__name__, "delay_s": delay}
    return _dataset(sol.t, columns, _events(sol), sol.status.name, parameters)


def stack_runs(runs: dict[str, xr.Dataset]) -> xr.Dataset:
    """Runs stacked along a ``run`` dimension (labels as its coordinate); per-run attributes become
    ``status`` and ``parameters`` variables."""
    names = list(runs)
    statuses = [runs[n].attrs.pop("status") for n in names]
    parameters = [runs[n].attrs.pop("parameters") for n in names]
    n_events = max(runs[n].sizes.get("event", 0) for n in names)
    padded = []
    for n in names:  # event logs differ in length: pad with NaN to a common one
        ds = runs[n]
        extra = n_events - ds.sizes.get("event", 0)
        if extra:
            ds = ds.pad(event=(0, extra), constant_values=np.nan)
        padded.append(ds)
    ds = xr.concat(padded, dim="run", data_vars="all", coords="minimal", compat="override", join="exact",
                   combine_attrs="drop")
    ds = ds.assign_coords(run=("run", names, {"units": "1", "long_name": "run label"}))
    ds["status"] = ("run", statuses, {"units": "1", "long_name": "integrator status"})
    ds["parameters"] = ("run", parameters, {"units": "1", "long_name": "run parameters (JSON, SI)"})
    for name, var in ds.variables.items():
        if not var.attrs and name in padded[0].variables:
            var.attrs.update(padded[0][name].attrs)
    return ds


def window_quantities(ds: xr.Dataset, start: float, end: float = math.inf) -> dict[str, float]:
    """The stick-slip measures of one run over [start, end] [s] (SI; frequency in Hz)."""
    t = ds["time"].values
    wb = ds["bit_speed"].values
    stick = measures.stick_stats(t, ds["stuck"].values > 0.5, start, end)
    wb_min, wb_max = measures.signal_range(t, wb, start, end)
    top_min, top_max = measures.signal_range(t, ds["top_speed"].values, start, end)
    tw_min, tw_max = measures.signal_range(t, ds["twist"].values, start, end)
    out = {"bit_speed_min": wb_min, "bit_speed_max": wb_max, "stick_fraction": stick.fraction,
           "stick_duration": stick.mean_duration, "top_speed_min": top_min, "top_speed_max": top_max,
           "twist_min": tw_min, "twist_max": tw_max, "severity": measures.severity_index(t, wb, start, end)}
    try:
        out["frequency"] = measures.bit_speed_frequency(t, wb, start, end)
    except ValueError:  # a signal without oscillation (converged)
        out["frequency"] = float("nan")
    if "motor_torque" in ds and np.all(np.isfinite(ds["motor_torque"].values)):
        out["torque_min"], out["torque_max"] = measures.signal_range(t, ds["motor_torque"].values, start, end)
    return out


# ---- configuration pieces shared by the control scenarios -----------------------------------------


class LawConfig(Config):
    """An explicit bit-rock torque law (Eq. 3.1, :class:`~rigdyn.drillstring.torque.TorqueLaw`): a user's fit.

    The weight on bit W_b is the plant's own field (``wob_n``); this table holds the friction parameters.

    Attributes
    ----------
    lambda_s_m : float
        mu_s R, static friction coefficient times bit radius [m] (>= 0).
    lambda_k_m : float
        mu_k R, kinetic friction coefficient times bit radius [m] (>= 0).
    lambda_d_per_speed_unit : float
        d_c R, decay rate times bit radius [1/(speed unit)]: [s/rad] or [1/rpm] (>= 0).
    lambda_str_m_per_speed_unit : float
        mu_str R^2, Stribeck coefficient [m/(speed unit)]: [m s/rad] or [m/rpm] (>= 0).
    speed_unit : {"rad/s", "rpm"}
        The bit-speed unit lambda_d and lambda_str were fitted in.
    """

    lambda_s_m: pydantic.NonNegativeFloat  # mu_s R, static friction coefficient times bit radius
    lambda_k_m: pydantic.NonNegativeFloat  # mu_k R, kinetic friction coefficient times bit radius
    lambda_d_per_speed_unit: pydantic.NonNegativeFloat  # d_c R, decay rate times bit radius [1/(speed unit)]
    lambda_str_m_per_speed_unit: pydantic.NonNegativeFloat  # mu_str R^2, Stribeck coefficient [m/(speed unit)]
    speed_unit: Literal["rad/s", "rpm"] = "rad/s"  # bit-speed unit lambda_d and lambda_str were fitted in

    @classmethod
    def example(cls) -> "LawConfig":
        """A valid law table: the friction of the Table 3.3 row 1.88 kN read in rad/s (what the 2-DOF rig uses)."""
        law = table_3_3_law(1.88, "rad/s")
        return cls(lambda_s_m=law.lambda_s, lambda_k_m=law.lambda_k, lambda_d_per_speed_unit=law.lambda_d,
                   lambda_str_m_per_speed_unit=law.lambda_str, speed_unit=law.speed_unit)

    def torque_law(self, wob_n: float) -> TorqueLaw:
        """The law at weight on bit ``wob_n`` [N]."""
        return TorqueLaw(float(wob_n), self.lambda_s_m, self.lambda_k_m, self.lambda_d_per_speed_unit,
                         self.lambda_str_m_per_speed_unit, self.speed_unit)


class FrictionChoice(Config):
    """The bit-rock law as a Table 3.3 row (``friction_row_kn``, read in ``speed_unit``) or as ``law``: one of them.

    A subclass names the row field and its default; :meth:`_one_law` checks that a config gives either
    the row or an explicit ``[law]`` table, never both (the row's default stands when neither is given).
    """

    speed_unit: Literal["rad/s", "rpm"] = "rad/s"  # bit-speed unit the Table 3.3 row's lambda_d, lambda_str are in
    law: LawConfig | None = None  # an explicit bit-rock law instead of the Table 3.3 row ("none": the row)

    ROW_FIELD: ClassVar[str] = "friction_row_kn"  # the name of the subclass's row field

    @pydantic.model_validator(mode="after")
    def _one_law(self):
        row_name, row = self.ROW_FIELD, getattr(self, self.ROW_FIELD)
        if self.law is not None:
            given = self.model_fields_set
            self.require(row_name not in given or row is None, {
                row_name: f'"none" (or no {row_name}) when a law table is given: the law is either a Table 3.3 '
                          "row or explicit, not both"})
            self.require("speed_unit" not in given, {
                "speed_unit": "no plant-level speed_unit with an explicit law (it reads Table 3.3 rows): "
                              "give law.speed_unit"})
        else:
            rows = ", ".join(f"{w:g}" for w in load_table(TABLE_3_3)["wob_kn"])
            self.require(row is not None, {row_name: f"a Table 3.3 row {rows} [kN], or a law table with "
                                                     "lambda_s_m, lambda_k_m, lambda_d_per_speed_unit, "
                                                     "lambda_str_m_per_speed_unit"})
        return self

    def torque_law(self, wob_n: float | None = None) -> TorqueLaw:
        """The law this config gives, at ``wob_n`` [N] (None: the Table 3.3 row's own WOB)."""
        if self.law is not None:
            if wob_n is None:
                raise ConfigError("wob_n", None, "a weight on bit > 0 [N] with an explicit law")
            return self.law.torque_law(wob_n)
        law = table_3_3_law(getattr(self, self.ROW_FIELD), self.speed_unit)
        return law if wob_n is None else law.with_wob(wob_n)


def table_row(value: float | None) -> float | None:
    if value is not None:
        table_3_3_law(value)  # a row that is not in Table 3.3 fails here, listing the rows, not at run time
    return value


class OneDofPlant(FrictionChoice):
    """The 1-DOF plant of Fig. 4.3 but its top speed (SI): the bit-rock law, J, c and k.

    The law is the Table 3.3 row ``wob_row_kn`` [kN] (its friction and its weight on bit) read in
    ``speed_unit`` (default), or an explicit ``[law]`` table with the weight on bit ``wob_n`` [N] (then
    ``wob_row_kn`` and ``speed_unit`` are not given). ``wob_n`` with a row puts the row's friction at that weight.
    """

    ROW_FIELD: ClassVar[str] = "wob_row_kn"
    wob_row_kn: Positive | None = 2.19  # Table 3.3 row whose friction and weight on bit the law takes
    wob_n: Positive | None = None  # weight on bit W_b [N]; None: the row's (required with an explicit law)
    bha_inertia_kgm2: Positive = INFERRED_J_16_DISKS  # BHA inertia J (16 disks), inferred from Fig. 4.3
    string_damping_nms_per_rad: float = pydantic.Field(0.005, ge=0.0)  # string damping c, section 4.1.2
    string_stiffness_nm_per_rad: Positive = 19.0  # string torsional stiffness k, section 4.1.2

    _a_table_row = pydantic.field_validator("wob_row_kn")(table_row)

    @pydantic.model_validator(mode="after")
    def _wob_with_law(self):
        self.require(self.law is None or self.wob_n is not None, {
            "wob_n": "a weight on bit > 0 [N] (required with an explicit law)"})
        return self

    def plant_params(self, **top: float) -> OneDofParams:
        """The OneDofParams of this plant with the top-speed fields ``top`` (top_speed, top_amplitude, ...)."""
        return OneDofParams(**self.torque_law(self.wob_n).fields(), bha_inertia=self.bha_inertia_kgm2,
                            string_damping=self.string_damping_nms_per_rad,
                            string_stiffness=self.string_stiffness_nm_per_rad, **top)


class PlantConfig(FrictionChoice):
    """The 2-DOF rig of Fig. 4.8 and of the control results (SI).

    The friction of the bit-rock law is the Table 3.3 row ``friction_row_kn`` [kN] read in ``speed_unit``
    (default), or an explicit ``[plant.law]`` table (then ``friction_row_kn`` and ``speed_unit`` are not given);
    either way the law acts at the weight on bit ``wob_n`` [N].
    """

    friction_row_kn: Positive | None = 1.88  # Table 3.3 row (its weight on bit) whose friction the bit-rock law takes
    wob_n: Positive = WOB_12_DISKS  # weight on bit W_b the law acts at (12 disks), section 4.3.2
    motor_inertia_kgm2: Positive = 13.93  # motor and gearing inertia J_t, Table 4.2 mean
    motor_damping_nms_per_rad: Positive = 11.38  # motor and gearing damping c_t, Table 4.2 mean
    bha_inertia_kgm2: Positive = INFERRED_J_12_DISKS  # BHA inertia J (12 disks), inferred from Fig. 4.8
    string_damping_nms_per_rad: float = pydantic.Field(0.005, ge=0.0)  # string damping c, section 4.3.2
    string_stiffness_nm_per_rad: Positive = 10.0  # string torsional stiffness k, section 4.3.2

    _a_table_row = pydantic.field_validator("friction_row_kn")(table_row)

    def params(self) -> TwoDofParams:
        law = self.torque_law(self.wob_n)
        return TwoDofParams(**law.fields(), motor_inertia=self.motor_inertia_kgm2,
                            motor_damping=self.motor_damping_nms_per_rad, bha_inertia=self.bha_inertia_kgm2,
                            string_damping=self.string_damping_nms_per_rad,
                            string_stiffness=self.string_stiffness_nm_per_rad)


class ActuatorConfig(Config):
    """The motor as an actuator (section 4.6): delay [s], torque floor and ceiling [N m] (None: none)."""

    delay_s: float = pydantic.Field(ACTUATOR_DELAY, ge=0.0)  # motor dead time, section 4.6
    floor_nm: float | None = ACTUATOR_FLOOR  # smallest torque the motor applies (T_c = 0 %), section 4.6
    ceiling_nm: float | None = None  # largest torque the motor applies (none given in the thesis)

    def params(self) -> Actuator:
        """The loop's actuator (its delay; the floor and the ceiling act in the controller's command)."""
        return Actuator(delay=float(self.delay_s))

    @pydantic.model_validator(mode="after")
    def _floor_below_ceiling(self):
        if self.floor_nm is not None and self.ceiling_nm is not None:
            self.require(self.floor_nm < self.ceiling_nm, {
                "ceiling_nm": f'a torque > floor_nm = {self.floor_nm} [N m], or "none"',
                "floor_nm": f'a torque < ceiling_nm = {self.ceiling_nm} [N m], or "none"'})
        return self


class SlidingModeConfig(Config):
    """Sliding-mode settings (section 4.4.2; case 1 by default)."""

    target_speed_rad_s: Positive = 3.1  # desired top and bit speed w_d
    surface_gain_per_s: Positive = 0.8  # sliding-surface gain lambda
    c_hat_nms_per_rad: float = 0.0051  # estimated string damping c^
    ct_hat_nms_per_rad: float = 10.47  # estimated motor damping c_t^
    k_hat_nm_per_rad: float = 10.0  # estimated string stiffness k^
    jt_hat_kgm2: float = 13.92  # estimated motor inertia J_t^
    m_c: float = pydantic.Field(0.00255, ge=0.0)  # bound M_c on |c^ - c| [N m s/rad]
    m_ct: float = pydantic.Field(3.0, ge=0.0)  # bound M_ct on |c_t^ - c_t| [N m s/rad]
    m_k: float = pydantic.Field(5.0, ge=0.0)  # bound M_k on |k^ - k| [N m/rad]
    m_jt: float = pydantic.Field(2.0, ge=0.0)  # bound M_Jt on |J_t^ - J_t| [kg m^2]
    delta1_rad_s: Positive = 0.01  # boundary-layer width delta1
    delta2: float = pydantic.Field(1e-5, ge=0.0)  # boundary-layer decay rate delta2 [1/(unit of int q_i)]
    kappa_nms_per_rad: float = pydantic.Field(1.0, ge=0.0)  # proportional reaching gain kappa
    open_loop_torque_nm: Positive = OPEN_LOOP_TORQUE  # motor torque T_0 while the controller is off, section 4.3.2

    def params(self, windows, actuator: ActuatorConfig) -> SlidingModeParams:
        return SlidingModeParams(
            **window_fields([(on, math.inf if off is None else off) for on, off in windows]),
            open_loop_torque=self.open_loop_torque_nm,
            floor=-math.inf if actuator.floor_nm is None else actuator.floor_nm,
            ceiling=math.inf if actuator.ceiling_nm is None else actuator.ceiling_nm,
            target_speed=self.target_speed_rad_s, surface_gain=self.surface_gain_per_s, c_hat=self.c_hat_nms_per_rad,
            ct_hat=self.ct_hat_nms_per_rad, k_hat=self.k_hat_nm_per_rad, jt_hat=self.jt_hat_kgm2, m_c=self.m_c,
            m_ct=self.m_ct, m_k=self.m_k, m_jt=self.m_jt, delta1=self.delta1_rad_s, delta2=self.delta2,
            kappa=self.kappa_nms_per_rad)


CASE_2 = {"target_speed_rad_s": 5.0, "surface_gain_per_s": 1.0}  # section 4.4.2, case 2
