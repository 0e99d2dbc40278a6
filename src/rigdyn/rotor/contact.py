"""Snubber-ring contact geometry: ring position, ring velocity and normal force (thesis 5.4.1, App. B).

The snubber ring is massless. While the rotor touches it (|r - s| = gamma) the ring sits where the
elastic energy of its support, U = (k_sx x_s^2 + k_sy y_s^2) / 2 [J], is least on the circle of radius
gamma about the rotor centre. With alpha_k = k_sx / k_sy the Lagrange conditions are (Eq. 5.3)

    L1 = alpha_k x_s (y_s - y_r) - y_s (x_s - x_r) = 0,
    L2 = (x_s - x_r)^2 + (y_s - y_r)^2 - gamma^2 = 0,

solved by Newton's method from the isotropic solution s0 = r (1 - gamma / |r|) (Eq. B.1, exact for
alpha_k = 1). The ring velocity follows from differentiating L1 = L2 = 0 in time (Eqs B.3-B.4), and
the force on the rotor is the normal component of the support force (section 5.4.1).

Every function here is a ``numba.njit`` kernel on scalars in SI units (m, m/s, N), called from the
rotor's vector fields and guards; :func:`solve_ring_position` is the Python entry point with a status.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numba

from rigdyn.errors import ConfigError

NEWTON_MAX_ITERATIONS = 30
# Converged when the Newton step is below this fraction of gamma: a few ulp of a position of order
# gamma, so the point lies on the circle to ~1e-15 gamma (the tests ask for 1e-12).
NEWTON_STEP_TOL = 1e-14
# A converged point must also satisfy L1 and L2 to this relative level; anything worse is a failure.
NEWTON_RESIDUAL_TOL = 1e-11


class RingStatus(enum.IntEnum):
    """Outcome of the Newton solve for the ring position."""

    CONVERGED = 0
    NOT_CONVERGED = 1  # no convergence within NEWTON_MAX_ITERATIONS, or residuals too large
    NOT_A_MINIMUM = 2  # converged to a stationary point of U on the circle that is not a minimum
    UNDEFINED_START = 3  # the rotor centre is at the origin, where Eq. B.1 has no direction
    SINGULAR = 4  # the Newton Jacobian (or the B.3-B.4 denominator) vanished


@numba.njit(cache=True)
def isotropic_ring_position(xr, yr, gamma):
    """Eq. B.1: the energy-minimising ring position for alpha_k = 1 [m].

    The point of the circle of radius gamma about r = (xr, yr) closest to the origin; NaN when r = 0.
    """
    rn = math.hypot(xr, yr)
    if rn == 0.0:
        return math.nan, math.nan
    f = 1.0 - gamma / rn
    return xr * f, yr * f


@numba.njit(cache=True)
def lagrange_residual(xs, ys, xr, yr, alpha_k, gamma):
    """The two Lagrange conditions of Eq. 5.3, (L1 [m^2], L2 [m^2])."""
    return (alpha_k * xs * (ys - yr) - ys * (xs - xr),
            (xs - xr) ** 2 + (ys - yr) ** 2 - gamma * gamma)


@numba.njit(cache=True)
def ring_position(xr, yr, alpha_k, gamma):
    """Energy-minimising ring position for a rotor at (xr, yr) [m], by Newton from Eq. B.1.

    Returns
    -------
    xs, ys : float
        Ring centre [m] (NaN unless the status is CONVERGED).
    status : int
        A :class:`RingStatus` value.
    iterations : int
        Newton iterations taken.
    """
    xs, ys = isotropic_ring_position(xr, yr, gamma)
    if math.isnan(xs):
        return math.nan, math.nan, 3, 0
    scale = gamma  # positions are of order gamma
    for it in range(1, NEWTON_MAX_ITERATIONS + 1):
        l1, l2 = lagrange_residual(xs, ys, xr, yr, alpha_k, gamma)
        a11 = alpha_k * (ys - yr) - ys
        a12 = alpha_k * xs - (xs - xr)
        a21 = 2.0 * (xs - xr)
        a22 = 2.0 * (ys - yr)
        det = a11 * a22 - a12 * a21
        if det == 0.0 or not math.isfinite(det):
            return math.nan, math.nan, 4, it
        dxs = (l1 * a22 - l2 * a12) / det
        dys = (a11 * l2 - a21 * l1) / det
        # a step below the solution's precision is not taken: the iterate is the answer (so the
        # isotropic case returns Eq. B.1 exactly, its residual being rounding only)
        if abs(dxs) + abs(dys) > NEWTON_STEP_TOL * scale:
            xs -= dxs
            ys -= dys
            continue
        ok1 = abs(l1) <= NEWTON_RESIDUAL_TOL * gamma * (gamma + abs(xs) + abs(ys))
        ok2 = abs(l2) <= NEWTON_RESIDUAL_TOL * gamma * gamma
        if not (ok1 and ok2):
            return math.nan, math.nan, 1, it
        # second-order condition: U restricted to the circle s = r - gamma n(theta) must curve up;
        # d2U/dtheta2 / (k_sy gamma) with n = (r - s) / gamma
        nx, ny = (xr - xs) / gamma, (yr - ys) / gamma
        curvature = alpha_k * (gamma * ny * ny + xs * nx) + gamma * nx * nx + ys * ny
        if not curvature > 0.0:
            return math.nan, math.nan, 2, it
        return xs, ys, 0, it
    return math.nan, math.nan, 1, NEWTON_MAX_ITERATIONS


@numba.njit(cache=True)
def ring_velocity(xr, yr, vxr, vyr, xs, ys, alpha_k):
    """Eqs B.3-B.4: ring velocity [m/s] on the contact manifold for a rotor velocity (vxr, vyr) [m/s].

    NaN when the denominator D vanishes (the Newton Jacobian is singular there too).
    """
    dx = xr - xs
    dy = yr - ys
    bx = (alpha_k - 1.0) * xs + xr
    by = alpha_k * yr - (alpha_k - 1.0) * ys
    den = dy * by + dx * bx
    if den == 0.0:
        return math.nan, math.nan
    vxs = (dy * (vyr * dx + vxr * ys) + vxr * dx * bx) / den
    vys = (alpha_k * dx * (vxr * dy + vyr * xs) + vyr * dy * by) / den
    return vxs, vys


@numba.njit(cache=True)
def normal_force(xr, yr, xs, ys, vxs, vys, k_sx, k_sy, c_sx, c_sy, gamma):
    """Normal contact force: <F_s, N> [N] and the unit normal N = (r - s) / gamma.

    F_s = (k_sx x_s + c_sx x_s', k_sy y_s + c_sy y_s') is the ring support's force; the force on the
    rotor is <F_s, N> N, on the left-hand side of the rotor equations (Eq. 5.2). Positive while the
    rotor pushes the ring.
    """
    nx = (xr - xs) / gamma
    ny = (yr - ys) / gamma
    fn = (k_sx * xs + c_sx * vxs) * nx + (k_sy * ys + c_sy * vys) * ny
    return fn, nx, ny


@numba.njit(cache=True)
def contact_kinematics(xr, yr, vxr, vyr, k_sx, k_sy, c_sx, c_sy, gamma):
    """Ring position [m], ring velocity [m/s], normal force [N] and normal for a rotor in contact.

    Returns ``(xs, ys, vxs, vys, fn, nx, ny, status)``; everything is NaN unless ``status`` is 0.
    """
    alpha_k = k_sx / k_sy
    xs, ys, status, _ = ring_position(xr, yr, alpha_k, gamma)
    if status != 0:
        nan = math.nan
        return nan, nan, nan, nan, nan, nan, nan, status
    vxs, vys = ring_velocity(xr, yr, vxr, vyr, xs, ys, alpha_k)
    if math.isnan(vxs):
        nan = math.nan
        return nan, nan, nan, nan, nan, nan, nan, 4
    fn, nx, ny = normal_force(xr, yr, xs, ys, vxs, vys, k_sx, k_sy, c_sx, c_sy, gamma)
    return xs, ys, vxs, vys, fn, nx, ny, 0


@dataclass(frozen=True)
class RingPosition:
    """The ring position for one rotor position.

    Attributes
    ----------
    x, y : float
        Ring centre [m]; NaN unless ``status`` is ``CONVERGED``.
    status : RingStatus
        How the Newton solve ended.
    iterations : int
        Newton iterations taken.
    """

    x: float
    y: float
    status: RingStatus
    iterations: int

    @property
    def ok(self) -> bool:
        return self.status == RingStatus.CONVERGED


def solve_ring_position(xr: float, yr: float, alpha_k: float, gamma: float) -> RingPosition:
    """Energy-minimising snubber-ring position for a rotor centre at (xr, yr).

    Parameters
    ----------
    xr, yr : float
        Rotor centre [m].
    alpha_k : float
        Stiffness ratio k_sx / k_sy of the ring support [1], > 0.
    gamma : float
        Radial clearance [m], > 0.

    Returns
    -------
    RingPosition
        The point and a status; a failed solve has NaN coordinates and says why, never a silent value.
    """
    for name, value in (("alpha_k", alpha_k), ("gamma", gamma)):
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(name, value, "a finite number > 0")
    for name, value in (("xr", xr), ("yr", yr)):
        if not math.isfinite(value):
            raise ConfigError(name, value, "a finite position [m]")
    xs, ys, status, iterations = _ring_position_py(float(xr), float(yr), float(alpha_k), float(gamma))
    return RingPosition(float(xs), float(ys), RingStatus(int(status)), int(iterations))


@numba.njit(cache=True)
def _ring_position_py(xr, yr, alpha_k, gamma):
    return ring_position(xr, yr, alpha_k, gamma)
