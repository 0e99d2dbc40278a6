"""Lumped torsional drill-string models with stick and slip as modes (thesis sections 4.1, 4.3).

Both models share the bit-rock law of :mod:`rigdyn.drillstring.torque` and its three modes (Eq. 4.5):
the bit never turns backwards, and with T_st the torque the string applies to a stuck bit,

* stick (mode A): w_b = 0 and T_st < T_cf; the rock reacts with T_st, the bit stays at rest;
* break-away (mode B): the guard T_st - T_cf crosses zero upwards; the bit starts to slip;
* slip (mode C): w_b > 0, reaction T_dr(w_b);
* slip -> stick: the guard w_b crosses zero downwards; the reset sticks the bit if T_st < T_cf and
  otherwise lets it slip on (it then accelerates again at once).

Both transitions are located events of the integrators; sticking is a mode whose vector field holds
w_b = 0 exactly, not a small velocity.

1-DOF (Eqs 4.1-4.3, 4.8), top speed prescribed, states (twist theta_t - theta_b [rad], w_b [rad/s])::

    J w_b' = c (w_top(t) - w_b) + k (theta_t - theta_b) - T_b,   w_top = w_t + A_p sin(w_p t + theta_p)

2-DOF (Eqs 4.16-4.18), motor torque T_t as input, states (w_t [rad/s], twist [rad], w_b [rad/s])::

    J_t w_t' = T_t - (c_t + c) w_t + c w_b - k (theta_t - theta_b)
    J   w_b' = c (w_t - w_b) + k (theta_t - theta_b) - T_b
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import ClassVar

import numba
import numpy as np

from rigdyn.core.system import Guard, Mode, Params, System, Variable, stage_kernel
from rigdyn.drillstring.torque import LAW_FIELDS, TorqueLaw, breakaway_kernel, slip_kernel
from rigdyn.errors import ConfigError

STICK, SLIP = 0, 1  # mode indices (stick first: both models start from rest)


@dataclass(frozen=True)
class BitRockFields(Params):
    """The leading fields of every drill-string parameter set: the bit-rock law (Eq. 3.1).

    Defaults: Table 3.3 row 2.19 kN read with the speed in rad/s (chapter 4).
    """

    wob: float = 2190.0  # weight on bit W_b [N], Table 3.3
    lambda_s: float = 0.0059  # mu_s R [m], Table 3.3
    lambda_k: float = 0.0051  # mu_k R [m], Table 3.3
    lambda_d: float = 0.3091  # d_c R [1/(speed unit)], Table 3.3
    lambda_str: float = 1.4890e-05  # mu_str R^2 [m/(speed unit)], Table 3.3
    speed_scale: float = 1.0  # parameter speed units per rad/s (1: rad/s; 30/pi: rpm), spec

    POSITIVE: ClassVar[tuple[str, ...]] = ()  # fields that must be > 0 (the rest: finite, >= 0)
    SIGNED: ClassVar[tuple[str, ...]] = ()  # fields that may take any finite value

    def __post_init__(self) -> None:
        self.law  # validates the law's fields and the speed scale
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in LAW_FIELDS:
                continue
            if not math.isfinite(value) or (f.name in self.POSITIVE and value <= 0) or (
                    f.name not in self.POSITIVE + self.SIGNED and value < 0):
                allowed = "a finite number" + (" > 0" if f.name in self.POSITIVE else
                                               "" if f.name in self.SIGNED else " >= 0")
                raise ConfigError(f"{type(self).__name__}.{f.name}", value, allowed)

    @property
    def law(self) -> TorqueLaw:
        """The bit-rock law these fields hold."""
        return TorqueLaw.from_fields(self)


@dataclass(frozen=True)
class OneDofParams(BitRockFields):
    """1-DOF model with prescribed top speed (Eqs 4.1-4.3); defaults: Fig. 4.3 (spec)."""

    bha_inertia: float = 1.62  # BHA inertia J [kg m^2], inferred from Fig. 4.3 (spec)
    string_damping: float = 0.005  # c [N m s/rad], section 4.1.2
    string_stiffness: float = 19.0  # k [N m/rad], section 4.1.2
    top_speed: float = 3.419  # mean top speed w_t [rad/s], section 4.1.2
    top_amplitude: float = 0.064  # top-speed perturbation A_p [rad/s] (printed "m"), section 4.1.2
    top_frequency: float = 3.415  # perturbation angular frequency w_p [rad/s], section 4.1.2
    top_phase: float = 0.0  # perturbation phase theta_p [rad], section 4.1.2

    POSITIVE = ("bha_inertia", "string_stiffness")
    SIGNED = ("top_speed", "top_phase")


@dataclass(frozen=True)
class TwoDofParams(BitRockFields):
    """2-DOF motor + BHA model (Eqs 4.16-4.18); defaults: Fig. 4.8 (spec): W_b = 1.76 kN with the
    friction of the Table 3.3 row 1.88 kN, rad/s reading."""

    wob: float = 1760.0  # weight on bit of 12 disks W_b [N], section 4.3.2
    lambda_s: float = 0.0063  # [m], Table 3.3 row 1.88 kN
    lambda_k: float = 0.0044  # [m], Table 3.3 row 1.88 kN
    lambda_d: float = 0.1219  # [s/rad], Table 3.3 row 1.88 kN (rad/s reading)
    lambda_str: float = 1.7256e-05  # [m s/rad], Table 3.3 row 1.88 kN (rad/s reading)
    motor_inertia: float = 13.93  # motor and gearing inertia J_t [kg m^2], Table 4.2 mean
    motor_damping: float = 11.38  # motor and gearing damping c_t [N m s/rad], Table 4.2 mean
    bha_inertia: float = 1.13  # BHA inertia J [kg m^2], inferred from Fig. 4.8 (spec)
    string_damping: float = 0.005  # c [N m s/rad], section 4.3.2
    string_stiffness: float = 10.0  # k [N m/rad], section 4.3.2

    POSITIVE = ("motor_inertia", "bha_inertia", "string_stiffness")


# ---- 1-DOF kernels: p = [law(6) | J, c, k, w_t, A_p, w_p, theta_p] ------------------------------
# The vector fields and guards run at every integrator stage: stage kernels (core.system), compiled
# without reference counting and inlined by LLVM into the integrators' loops. They allocate nothing;
# the resets run only at events and keep numba's defaults.

@stage_kernel
def one_dof_top_speed(t, p):
    """Prescribed top speed w_t + A_p sin(w_p t + theta_p) [rad/s] (Eq. 4.3)."""
    return p[9] + p[10] * math.sin(p[11] * t + p[12])


@stage_kernel
def _one_dof_string_torque(t, x, p):
    """T_st = c (w_top - w_b) + k twist [N m] (Eq. 4.8, the sinusoid once)."""
    return p[7] * (one_dof_top_speed(t, p) - x[1]) + p[8] * x[0]


@stage_kernel
def one_dof_slip(t, x, u, p, dx):
    w_top = one_dof_top_speed(t, p)
    dx[0] = w_top - x[1]
    dx[1] = (p[7] * (w_top - x[1]) + p[8] * x[0] - slip_kernel(x[1], p)) / p[6]


@stage_kernel
def one_dof_stick(t, x, u, p, dx):
    dx[0] = one_dof_top_speed(t, p)
    dx[1] = 0.0


@stage_kernel
def one_dof_breakaway(t, x, u, z, p):
    return _one_dof_string_torque(t, x, p) - breakaway_kernel(p)


@numba.njit(cache=True)
def one_dof_stop(t, x, u, z, p):
    """Index into (stick, slip): stick unless the string already holds the break-away torque."""
    x[1] = 0.0
    return 0 if _one_dof_string_torque(t, x, p) < breakaway_kernel(p) else 1


# ---- 2-DOF kernels: p = [law(6) | J_t, c_t, J, c, k] -----------------------------------------------

@stage_kernel
def _two_dof_string_torque(x, p):
    """T_st = c (w_t - w_b) + k twist [N m] (Eq. 4.18 with w_b = 0)."""
    return p[9] * (x[0] - x[2]) + p[10] * x[1]


@stage_kernel
def _two_dof_top(x, u, p, dx):
    dx[0] = (u[0] - (p[7] + p[9]) * x[0] + p[9] * x[2] - p[10] * x[1]) / p[6]
    dx[1] = x[0] - x[2]


@stage_kernel
def two_dof_slip(t, x, u, p, dx):
    _two_dof_top(x, u, p, dx)
    dx[2] = (_two_dof_string_torque(x, p) - slip_kernel(x[2], p)) / p[8]


@stage_kernel
def two_dof_stick(t, x, u, p, dx):
    _two_dof_top(x, u, p, dx)
    dx[2] = 0.0


@stage_kernel
def two_dof_breakaway(t, x, u, z, p):
    return _two_dof_string_torque(x, p) - breakaway_kernel(p)


@numba.njit(cache=True)
def two_dof_stop(t, x, u, z, p):
    """Index into (stick, slip): stick unless the string already holds the break-away torque."""
    x[2] = 0.0
    return 0 if _two_dof_string_torque(x, p) < breakaway_kernel(p) else 1


@stage_kernel
def _bit_speed_1(t, x, u, z, p):
    return x[1]


@stage_kernel
def _bit_speed_2(t, x, u, z, p):
    return x[2]


def _stick_slip_guards(breakaway, stop, bit_speed) -> tuple[Guard, ...]:
    return (
        Guard("break-away", breakaway, +1, None, active_in=("stick",), target="slip"),
        Guard("stop", bit_speed, -1, stop, active_in=("slip",), target=("stick", "slip")),
    )


@functools.cache
def _one_dof_structure() -> System:
    # built once per process: every 1-DOF system shares these kernels, so the compiled integrators
    return System(
        name="drillstring_1dof",
        states=(Variable("twist", "rad", "string twist theta_t - theta_b"),
                Variable("bit_speed", "rad/s", "bit angular velocity w_b")),
        params=OneDofParams(),
        modes=(Mode("stick", one_dof_stick), Mode("slip", one_dof_slip)),
        guards=_stick_slip_guards(one_dof_breakaway, one_dof_stop, _bit_speed_1),
    )


@functools.cache
def _two_dof_structure() -> System:
    return System(
        name="drillstring_2dof",
        states=(Variable("top_speed", "rad/s", "top (motor) angular velocity w_t"),
                Variable("twist", "rad", "string twist theta_t - theta_b"),
                Variable("bit_speed", "rad/s", "bit angular velocity w_b")),
        params=TwoDofParams(),
        modes=(Mode("stick", two_dof_stick), Mode("slip", two_dof_slip)),
        guards=_stick_slip_guards(two_dof_breakaway, two_dof_stop, _bit_speed_2),
        inputs=(Variable("motor_torque", "N m", "torque applied by the motor T_t"),),
    )


def one_dof(params: OneDofParams | None = None) -> System:
    """The 1-DOF model with prescribed top speed as a System (modes stick, slip).

    Parameters
    ----------
    params : OneDofParams, optional
        Default: the Fig. 4.3 setup (SI; bit-rock law in the rad/s reading).

    Returns
    -------
    System
        States (twist [rad], bit_speed [rad/s]); no inputs.
    """
    return _one_dof_structure().with_params(params or OneDofParams())


def two_dof(params: TwoDofParams | None = None) -> System:
    """The 2-DOF motor + BHA model as a System (modes stick, slip) with the motor torque as input.

    Parameters
    ----------
    params : TwoDofParams, optional
        Default: the Fig. 4.8 setup (SI; bit-rock law in the rad/s reading).

    Returns
    -------
    System
        States (top_speed [rad/s], twist [rad], bit_speed [rad/s]); input motor_torque [N m],
        supplied by a controller (:mod:`rigdyn.drillstring.control`).
    """
    return _two_dof_structure().with_params(params or TwoDofParams())


def string_torque_1dof(t, x, params: OneDofParams) -> np.ndarray:
    """T_st = c (w_top(t) - w_b) + k twist [N m] along a 1-DOF trajectory (t [s], x (n, 2))."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    w_top = params.top_speed + params.top_amplitude * np.sin(params.top_frequency * t + params.top_phase)
    return params.string_damping * (w_top - x[..., 1]) + params.string_stiffness * x[..., 0]


def string_torque_2dof(x, params: TwoDofParams) -> np.ndarray:
    """T_st = c (w_t - w_b) + k twist [N m] along a 2-DOF trajectory (x (..., 3))."""
    x = np.asarray(x, dtype=float)
    return params.string_damping * (x[..., 0] - x[..., 2]) + params.string_stiffness * x[..., 1]


# ---- fixed points and their linear stability (Eq. 4.21) ---------------------------------------------

@dataclass(frozen=True)
class FixedPoint:
    """An equilibrium of the 2-DOF model in the states (w_t [rad/s], twist [rad], w_b [rad/s]).

    Attributes
    ----------
    kind : str
        "stick" (w_b = 0, held by the rock) or "slip" (steady drilling, w_b = w_sl > 0).
    state : ndarray (3,)
        The equilibrium state.
    eigenvalues : ndarray (3,) complex or (2,)
        Of the linearised vector field of its mode [1/s] (for stick: the top's (w_t, twist) block,
        the bit being held).
    exists : bool
        For stick: the string torque at the point stays below the break-away torque.
    """

    kind: str
    state: np.ndarray
    eigenvalues: np.ndarray
    exists: bool = True

    @property
    def stable(self) -> bool:
        """All eigenvalues in the open left half plane."""
        return bool(np.all(self.eigenvalues.real < 0))


def steady_drilling_speeds(params: TwoDofParams, motor_torque: float, *, w_max: float = 100.0) -> np.ndarray:
    """Roots w_sl > 0 of T_t = c_t w + T_dr(w) (Eq. 4.21 with c_t for the thesis' c) [rad/s].

    Brackets are found on a fine grid of (0, w_max] [rad/s], then refined by Brent's method.
    """
    from scipy.optimize import brentq

    from rigdyn.drillstring.torque import slip_torque

    law = params.law
    w = np.linspace(1e-9, w_max, 20001)
    residual = params.motor_damping * w + slip_torque(w, law) - motor_torque
    roots = []
    for i in np.flatnonzero(np.sign(residual[:-1]) * np.sign(residual[1:]) < 0):
        roots.append(brentq(lambda v: params.motor_damping * v + float(slip_torque(v, law)) - motor_torque,
                            w[i], w[i + 1], xtol=1e-14, rtol=1e-14))
    return np.array(roots)


def fixed_points_2dof(params: TwoDofParams, motor_torque: float) -> list[FixedPoint]:
    """The stick point (0, T_t/k, 0) and every steady-drilling point (w_sl, (T_t - c_t w_sl)/k, w_sl).

    Parameters
    ----------
    params : TwoDofParams
        The model (SI).
    motor_torque : float
        Constant motor torque T_t [N m].

    Returns
    -------
    list of FixedPoint
        Stick first (``exists`` False when k T_t/k = T_t reaches the break-away torque), then the slip
        points with the eigenvalues of the slip-mode Jacobian.
    """
    from rigdyn.drillstring.torque import breakaway_torque, slip_torque_slope

    Jt, ct, J, c, k = (params.motor_inertia, params.motor_damping, params.bha_inertia, params.string_damping,
                       params.string_stiffness)
    stick_block = np.array([[-(ct + c) / Jt, -k / Jt], [1.0, 0.0]])
    stick = FixedPoint("stick", np.array([0.0, motor_torque / k, 0.0]), np.linalg.eigvals(stick_block),
                       exists=bool(motor_torque < breakaway_torque(params.law)))
    points = [stick]
    for w_sl in steady_drilling_speeds(params, motor_torque):
        slope = float(slip_torque_slope(w_sl, params.law))
        jac = np.array([[-(ct + c) / Jt, -k / Jt, c / Jt],
                        [1.0, 0.0, -1.0],
                        [c / J, k / J, -(c + slope) / J]])
        state = np.array([w_sl, (motor_torque - ct * w_sl) / k, w_sl])
        points.append(FixedPoint("slip", state, np.linalg.eigvals(jac)))
    return points
