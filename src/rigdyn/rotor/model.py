"""The asymmetric Jeffcott rotor with a snubber ring: two modes, located impacts and separations.

Thesis Eqs 5.1-5.5. A rigid rotor of mass M on an isotropic elastic support (k_r) with dampings c_rx,
c_ry, its static centre at (eps_x, eps_y), carries an unbalance m rho spinning at omega. The massless
snubber ring sits on an anisotropic visco-elastic support (k_sx, c_sx, k_sy, c_sy), radial clearance
gamma. States (SI):

====  ========  ==============================================================================
x[0]  x_r [m]    rotor centre, horizontal
x[1]  y_r [m]    rotor centre, vertical
x[2]  x_r' [m/s]
x[3]  y_r' [m/s]
x[4]  x_s [m]    ring centre in contact; in free flight the ring position at the last separation
x[5]  y_s [m]    (the ring then relaxes from it in closed form, x_s(t) = x[4] exp(-x[6] k_sx / c_sx))
x[6]  t_free [s] time since the last separation (free flight only; the relaxation's clock)
====  ========  ==============================================================================

Modes: ``free`` (Eq. 5.1) and ``contact`` (Eq. 5.2, ring on the energy-minimising point of
:mod:`rigdyn.rotor.contact`). Guards: ``impact`` (the gap function D = |r - s|^2 - gamma^2 crosses zero
upwards, Eq. 5.4) and ``separation`` (the normal force <F_s, N> crosses zero downwards, Eq. 5.5).

Why the clock: the free ring obeys k_s x_s + c_s x_s' = 0, whose time constant c_s/k_s (25-100 us) would
make the whole flight stiff for an explicit integrator; its exact solution is an exponential, so the
state keeps where the ring started and for how long it has relaxed, and the guards evaluate it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from rigdyn.core.system import Guard, Mode, Params, System, Variable, stage_kernel
from rigdyn.errors import ConfigError
from rigdyn.rotor.contact import contact_kinematics

SEPARATION_RULES = {0.0: "free until the gap closes", 1.0: "contact while separating is inconsistent"}

# The vector fields, guards and resets are stage kernels (core.system), inlined into the integrator by
# LLVM: called as separately compiled functions, each of the ~12 calls per integration step cost more
# than the small computation inside it, and the whole step took ~1.8 times as long. numba's own
# inline="always" did the same but typed each body again at every call site (the rotor's integrator
# compiled in 9.7 s instead of 7.7 s). Inlining changes no result.
EXP_UNDERFLOW = 746.0  # exp(-x) rounds to 0.0 for x above about 745.2
RELAXED_CLOCK = 1.0  # t_free [s] of a ring that has long relaxed (>= 1e4 time constants)


@dataclass(frozen=True)
class RotorParams(Params):
    """Parameters of the rotor rig (SI); defaults are thesis Table 5.2 (see ``presets.table_5_2``)."""

    k_r: float = 9.11e4  # rotor support stiffness, both directions [N/m], Table 5.2
    c_rx: float = 97.09  # horizontal rotor viscous damping [N s/m], Table 5.2
    c_ry: float = 83.47  # vertical rotor viscous damping [N s/m], Table 5.2
    k_sx: float = 2.85e6  # horizontal snubber ring support stiffness [N/m], Table 5.2
    k_sy: float = 3.89e6  # vertical snubber ring support stiffness [N/m], Table 5.2
    c_sx: float = 70.18  # horizontal snubber ring support damping [N s/m], Table 5.2
    c_sy: float = 392.26  # vertical snubber ring support damping [N s/m], Table 5.2
    M: float = 10.24  # rotor mass [kg], Table 5.2
    m: float = 0.038  # imbalance mass [kg], Table 5.2
    rho: float = 0.025  # imbalance radius [m], Table 5.2
    gamma: float = 5e-4  # radial clearance [m], Table 5.2
    eps_x: float = 1.7e-4  # horizontal static offset of the rotor from the ring centre [m], Table 5.2
    eps_y: float = -1.9e-4  # vertical static offset [m], Table 5.2
    omega: float = 80.0  # spin speed = forcing angular frequency [rad/s], Eq. 5.1
    phi0: float = 0.0  # unbalance phase at t = 0 [rad], Eq. 5.1 (not given in the thesis)
    separation_rule: float = 0.0  # 0: free until the gap closes; 1: stay in contact while separating
    #                               would let the relaxing ring move into the rotor (spec, section 5.4.2)

    def __post_init__(self) -> None:
        positive = ("k_r", "k_sx", "k_sy", "M", "gamma", "omega")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"RotorParams.{name}", value, "a finite number > 0")
        for name in ("c_rx", "c_ry", "c_sx", "c_sy", "m", "rho"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"RotorParams.{name}", value, "a finite number >= 0")
        for name in ("eps_x", "eps_y", "phi0"):
            if not math.isfinite(getattr(self, name)):
                raise ConfigError(f"RotorParams.{name}", getattr(self, name), "a finite number")
        if self.separation_rule not in SEPARATION_RULES:
            raise ConfigError("RotorParams.separation_rule", self.separation_rule,
                              "0 (" + SEPARATION_RULES[0.0] + ") or 1 (" + SEPARATION_RULES[1.0] + ")")
        if self.separation_rule == 1.0 and not (self.c_sx > 0 and self.c_sy > 0):
            raise ConfigError("RotorParams.separation_rule", 1.0, "0 unless c_sx > 0 and c_sy > 0 (rule 1 "
                              "compares the contact ring's velocity with the relaxing ring's)")
        if not math.hypot(self.eps_x, self.eps_y) < self.gamma:
            # thesis 5.4: the rotor's static centre lies inside the clearance
            raise ConfigError("RotorParams.eps_x, eps_y", (self.eps_x, self.eps_y),
                              f"an offset of length < gamma = {self.gamma} m")

    @property
    def unbalance(self) -> float:
        """m rho [kg m]."""
        return self.m * self.rho

    @property
    def alpha_k(self) -> float:
        """Ring support stiffness ratio k_sx / k_sy [1]."""
        return self.k_sx / self.k_sy


# indices into p = RotorParams().to_array()
K_R, C_RX, C_RY, K_SX, K_SY, C_SX, C_SY, MASS, M_UNB, RHO, GAMMA, EPS_X, EPS_Y, OMEGA, PHI0, RULE = range(16)


@stage_kernel
def _rotor_acceleration(t, x, p, fx, fy, dx):
    """Rotor part of Eqs 5.1/5.2 with the contact force (fx, fy) [N] on the left-hand side.

    Like every stage kernel here it is inlined into its callers. (rigdyn.core.codegen names the compiled
    integrator after the kernels' code, not their numba options: this docstring changed with the
    inlining so that integrators cached before it are not reused.)
    """
    w = p[OMEGA]
    f = p[M_UNB] * p[RHO] * w * w
    phase = w * t + p[PHI0]
    dx[0] = x[2]
    dx[1] = x[3]
    dx[2] = (f * math.cos(phase) - p[C_RX] * x[2] - p[K_R] * (x[0] - p[EPS_X]) - fx) / p[MASS]
    dx[3] = (f * math.sin(phase) - p[C_RY] * x[3] - p[K_R] * (x[1] - p[EPS_Y]) - fy) / p[MASS]


@stage_kernel
def _relax(s0, clock, k, c):
    """Free ring coordinate after relaxing for ``clock`` seconds from s0 [m]: k s + c s' = 0."""
    if c == 0.0:
        return 0.0
    decay = clock * k / c
    # past EXP_UNDERFLOW exp(-decay) is 0.0: skip libm's underflow path (it sets errno), which took a
    # third of a long free flight's integration
    if decay > EXP_UNDERFLOW:
        return s0 * 0.0
    return s0 * math.exp(-decay)


@stage_kernel
def free_ring_position(x, p):
    """The relaxing ring's centre [m] in free flight."""
    return _relax(x[4], x[6], p[K_SX], p[C_SX]), _relax(x[5], x[6], p[K_SY], p[C_SY])


@stage_kernel
def free_rhs(t, x, u, p, dx):
    """Eq. 5.1: rotor free; ring states hold the separation point, the clock runs."""
    _rotor_acceleration(t, x, p, 0.0, 0.0, dx)
    dx[4] = 0.0
    dx[5] = 0.0
    dx[6] = 1.0


@stage_kernel
def contact_rhs(t, x, u, p, dx):
    """Eq. 5.2: rotor pushed by the normal force; ring on the energy-minimising point (NaN on failure)."""
    xs, ys, vxs, vys, fn, nx, ny, status = contact_kinematics(
        x[0], x[1], x[2], x[3], p[K_SX], p[K_SY], p[C_SX], p[C_SY], p[GAMMA])
    if status != 0:  # Newton failed: a non-finite derivative ends the run with status NON_FINITE
        for i in range(dx.shape[0]):
            dx[i] = math.nan
        return
    _rotor_acceleration(t, x, p, fn * nx, fn * ny, dx)
    dx[4] = vxs
    dx[5] = vys
    dx[6] = 0.0


@stage_kernel
def gap_function(t, x, u, z, p):
    """Eq. 5.4's D = |r - s|^2 - gamma^2 [m^2] in free flight, exactly 0 at a separation instant.

    Zero at the separation instant (clock exactly 0) tells the integrator the guard starts on its
    surface: it waits until D has left zero before watching for the next upward crossing, so the
    relaxing ring moving back into the rotor does not re-fire at the switching point (no chatter).
    """
    if x[6] == 0.0:
        return 0.0
    xs, ys = free_ring_position(x, p)
    return (x[0] - xs) ** 2 + (x[1] - ys) ** 2 - p[GAMMA] * p[GAMMA]


@stage_kernel
def impact(t, x, u, z, p):
    """Contact starts: the ring jumps to the energy-minimising point (rotor state continuous).

    Returns the index into the guard's targets (free, contact): contact when the normal force after
    the jump is positive; a non-transversal touch whose force would pull stays free.
    """
    xs, ys, vxs, vys, fn, nx, ny, status = contact_kinematics(
        x[0], x[1], x[2], x[3], p[K_SX], p[K_SY], p[C_SX], p[C_SY], p[GAMMA])
    if status != 0:
        for i in range(x.shape[0]):
            x[i] = math.nan
        return 1
    if not fn > 0.0:
        return 0
    x[4] = xs
    x[5] = ys
    x[6] = 0.0
    return 1


@stage_kernel
def free_gap_rate_force(x, p, xs, ys, vxs, vys, nx, ny):
    """c_min <N, s'_contact - s'_free> [N]: positive when a separated ring would move into the rotor."""
    vfx = -xs * p[K_SX] / p[C_SX] if p[C_SX] > 0.0 else -math.inf * xs
    vfy = -ys * p[K_SY] / p[C_SY] if p[C_SY] > 0.0 else -math.inf * ys
    return min(p[C_SX], p[C_SY]) * ((vxs - vfx) * nx + (vys - vfy) * ny)


@stage_kernel
def separation_condition(t, x, u, z, p):
    """Eq. 5.5's normal force <F_s, N> [N] (rule 0), or max(force, gap-rate force) (rule 1)."""
    xs, ys, vxs, vys, fn, nx, ny, status = contact_kinematics(
        x[0], x[1], x[2], x[3], p[K_SX], p[K_SY], p[C_SX], p[C_SY], p[GAMMA])
    if status != 0:
        return math.nan
    if p[RULE] == 1.0:
        return max(fn, free_gap_rate_force(x, p, xs, ys, vxs, vys, nx, ny))
    return fn


@stage_kernel
def separation(t, x, u, z, p):
    """Contact ends: the ring starts relaxing from where it is (the energy-minimising point)."""
    xs, ys, vxs, vys, fn, nx, ny, status = contact_kinematics(
        x[0], x[1], x[2], x[3], p[K_SX], p[K_SY], p[C_SX], p[C_SY], p[GAMMA])
    if status != 0:  # as in the vector field: a failed Newton solve ends the run (NON_FINITE)
        for i in range(x.shape[0]):
            x[i] = math.nan
        return
    x[4] = xs
    x[5] = ys
    x[6] = 0.0


STATES = (
    Variable("x_r", "m", "rotor centre, horizontal"),
    Variable("y_r", "m", "rotor centre, vertical"),
    Variable("vx_r", "m/s", "rotor velocity, horizontal"),
    Variable("vy_r", "m/s", "rotor velocity, vertical"),
    Variable("x_s", "m", "snubber ring centre, horizontal (in free flight: at the last separation)"),
    Variable("y_s", "m", "snubber ring centre, vertical (in free flight: at the last separation)"),
    Variable("t_free", "s", "time since the last separation (clock of the free ring's relaxation)"),
)


def jeffcott_rotor(params: RotorParams | None = None) -> System:
    """The rotor rig as a two-mode System (no inputs; the unbalance forcing is in the vector fields).

    Parameters
    ----------
    params : RotorParams, optional
        Default: thesis Table 5.2 at omega = 80 rad/s.

    Returns
    -------
    System
        Modes ``free`` and ``contact``; guards ``impact`` (free -> contact, or a touch that stays free)
        and ``separation`` (contact -> free).
    """
    params = params or RotorParams()
    if not isinstance(params, RotorParams):
        raise ConfigError("params", type(params).__name__, "a RotorParams")
    return System(
        name="jeffcott_rotor_snubber_ring",
        states=STATES,
        params=params,
        modes=(Mode("free", free_rhs), Mode("contact", contact_rhs)),
        guards=(
            Guard("impact", gap_function, +1, impact, active_in=("free",), target=("free", "contact")),
            Guard("separation", separation_condition, -1, separation, active_in=("contact",), target="free"),
        ),
    )


@numba.njit(cache=True)
def _observe(x, mode, p, out):
    for i in range(x.shape[0]):
        xi = x[i]
        if mode[i] == 1:
            xs, ys, vxs, vys, fn, nx, ny, status = contact_kinematics(
                xi[0], xi[1], xi[2], xi[3], p[K_SX], p[K_SY], p[C_SX], p[C_SY], p[GAMMA])
            out[i, 0], out[i, 1], out[i, 2] = xs, ys, fn
        else:
            xs, ys = free_ring_position(xi, p)
            out[i, 0], out[i, 1], out[i, 2] = xs, ys, 0.0


def ring_and_force(x: np.ndarray, mode: np.ndarray, params: RotorParams) -> np.ndarray:
    """Ring centre [m] and normal contact force [N] along a stored trajectory.

    Parameters
    ----------
    x : array (n, 7)
        Rotor states.
    mode : array (n,)
        Mode index (0 free, 1 contact).
    params : RotorParams

    Returns
    -------
    array (n, 3)
        Columns x_s [m], y_s [m] (the relaxing ring in free flight), and <F_s, N> [N] (0 when free).
    """
    x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1, len(STATES))
    out = np.empty((x.shape[0], 3))
    _observe(x, np.asarray(mode, dtype=np.int64).ravel(), params.to_array(), out)
    return out


def contact_observables(t: np.ndarray, x: np.ndarray, mode: np.ndarray, params: RotorParams) -> dict:
    """Contact statistics for :func:`rigdyn.analysis.bifurcation.sweep`: force [N] and support
    deflection [m] (the ring's displacement from its rest position, i.e. the support's penetration)."""
    ring = ring_and_force(x, mode, params)
    return {"contact_force": ring[:, 2], "support_deflection": np.hypot(ring[:, 0], ring[:, 1])}
