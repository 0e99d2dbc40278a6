"""Snubber-ring contact geometry against independent answers: brute force, finite differences, Eq. B.1."""

import math

import numpy as np
import pytest

from rigdyn.errors import ConfigError
from rigdyn.rotor import RingStatus, solve_ring_position
from rigdyn.rotor.contact import contact_kinematics, isotropic_ring_position, normal_force, ring_velocity

GAMMA = 5e-4  # Table 5.2 clearance [m]
ALPHA = 2.85e6 / 3.89e6  # Table 5.2 stiffness ratio k_sx / k_sy


def rotor_positions(n=12, seed=5):
    """Rotor centres around the clearance circle, just outside it (as in contact) and farther."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, 2 * np.pi, n)
    radius = GAMMA * (1 + rng.uniform(1e-4, 0.2, n))
    return np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)


def brute_force_minimum(xr, yr, alpha, n=400_001):
    """Least U = (alpha x^2 + y^2)/2 (per k_sy) over points s = r - gamma (cos t, sin t) of the circle."""
    theta = np.linspace(0, 2 * np.pi, n)
    xs, ys = xr - GAMMA * np.cos(theta), yr - GAMMA * np.sin(theta)
    u = 0.5 * (alpha * xs ** 2 + ys ** 2)
    i = int(np.argmin(u))
    return xs[i], ys[i], u[i]


@pytest.mark.parametrize("alpha", [ALPHA, 1.0, 0.3, 3.0])
def test_newton_point_is_on_the_circle_and_minimises_the_energy(alpha):
    for xr, yr in rotor_positions():
        ring = solve_ring_position(xr, yr, alpha, GAMMA)
        assert ring.ok
        assert abs(math.hypot(xr - ring.x, yr - ring.y) - GAMMA) <= 1e-12 * GAMMA
        bx, by, bu = brute_force_minimum(xr, yr, alpha)
        u = 0.5 * (alpha * ring.x ** 2 + ring.y ** 2)
        # the grid minimum can only be above the true one; 2 pi gamma / n apart at most
        assert u <= bu + 1e-15 * GAMMA ** 2
        assert math.hypot(ring.x - bx, ring.y - by) <= 2 * np.pi * GAMMA / 400_000


def test_isotropic_support_gives_eq_b1_exactly():
    for xr, yr in rotor_positions():
        ring = solve_ring_position(xr, yr, 1.0, GAMMA)
        f = 1 - GAMMA / math.hypot(xr, yr)
        assert (ring.x, ring.y) == (xr * f, yr * f)
        assert (ring.x, ring.y) == isotropic_ring_position(xr, yr, GAMMA)


def test_ring_velocity_b3_b4_matches_finite_differences_of_the_newton_point():
    rng = np.random.default_rng(11)
    for (xr, yr), alpha in zip(rotor_positions(8), [ALPHA, 0.5, 2.0, ALPHA, 1.0, 0.2, 5.0, ALPHA]):
        v = rng.normal(size=2) * 0.05  # rotor velocity [m/s]
        h = 1e-6 * GAMMA / np.linalg.norm(v)  # time step [s] of the central difference
        plus = solve_ring_position(xr + h * v[0], yr + h * v[1], alpha, GAMMA)
        minus = solve_ring_position(xr - h * v[0], yr - h * v[1], alpha, GAMMA)
        fd = np.array([plus.x - minus.x, plus.y - minus.y]) / (2 * h)
        ring = solve_ring_position(xr, yr, alpha, GAMMA)
        analytic = np.array(ring_velocity(xr, yr, v[0], v[1], ring.x, ring.y, alpha))
        # truncation O(h^2) and rounding ~1e-16 gamma / h are both far below 1e-6 of |v|
        assert np.linalg.norm(analytic - fd) <= 1e-6 * np.linalg.norm(v)


def test_normal_force_is_the_support_force_along_the_normal():
    xr, yr = rotor_positions(1)[0]
    k, c = (2.85e6, 3.89e6), (70.18, 392.26)
    xs, ys, vxs, vys, fn, nx, ny, status = contact_kinematics(xr, yr, 0.01, -0.02, *k, *c, GAMMA)
    assert status == 0 and math.isclose(math.hypot(nx, ny), 1.0, rel_tol=1e-12)
    support = np.array([k[0] * xs + c[0] * vxs, k[1] * ys + c[1] * vys])
    assert math.isclose(fn, support @ np.array([nx, ny]), rel_tol=1e-12)
    assert normal_force(xr, yr, xs, ys, vxs, vys, *k, *c, GAMMA)[0] == fn
    # a rotor pushed out beyond the clearance loads the support: the force pushes the rotor back
    assert fn > 0


def test_newton_failure_is_a_status_not_a_value():
    at_centre = solve_ring_position(0.0, 0.0, ALPHA, GAMMA)
    assert at_centre.status == RingStatus.UNDEFINED_START and not at_centre.ok
    assert math.isnan(at_centre.x) and math.isnan(at_centre.y)
    # deep inside the clearance Eq. B.1 is a poor start: Newton lands on a stationary point of U that
    # is not its minimum, and says so
    deep = solve_ring_position(-1e-5, 2e-5, ALPHA, GAMMA)
    assert deep.status == RingStatus.NOT_A_MINIMUM and math.isnan(deep.x)
    assert contact_kinematics(0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, GAMMA)[-1] == RingStatus.UNDEFINED_START


@pytest.mark.parametrize("field, args", [("alpha_k", (1e-4, 0.0, -1.0, GAMMA)), ("gamma", (1e-4, 0.0, 1.0, 0.0)),
                                         ("xr", (math.nan, 0.0, 1.0, GAMMA))])
def test_bad_input_raises_config_error(field, args):
    with pytest.raises(ConfigError, match=field):
        solve_ring_position(*args)
