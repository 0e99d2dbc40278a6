"""The period-1 rotating orbit: against a long direct simulation by scipy, Liouville's formula, the
spec's model velocities; and the fold of the branch (the general continuation) against Newton shooting
on the RK4 stroboscopic map and direct simulations either side of it."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.errors import ConfigError
from rigdyn.pendulum import presets
from rigdyn.pendulum.model import OMEGA, THETA, harmonic_forcing, nondimensional_rhs, to_nondimensional
from rigdyn.pendulum.orbits import find_rotating_orbit, rotation_fold, stroboscopic_map


@pytest.fixture(scope="module")
def orbit_2hz():
    pendulum = presets.rig(0.03)
    return find_rotating_orbit(pendulum, harmonic_forcing(0.2, frequency=2.0, pendulum=pendulum))


def test_orbit_velocities_are_the_models(orbit_2hz):
    # spec: the model's rotation passes theta = 0 at 15.72 rad/s and pi at 9.96 rad/s (printed to 0.01)
    assert orbit_2hz.velocity_at_bottom == pytest.approx(15.72, abs=0.005)
    assert orbit_2hz.velocity_at_top == pytest.approx(9.96, abs=0.005)
    assert orbit_2hz.stable and orbit_2hz.residual < 1e-9


def test_orbit_against_a_long_scipy_simulation(orbit_2hz):
    """Eq. 6.3 integrated by scipy from the section point returns to it after 30 periods, and passes
    theta = 0 and pi at the orbit's velocities (events located by scipy)."""
    pendulum, forcing = orbit_2hz.pendulum, orbit_2hz.forcing
    nd = to_nondimensional(pendulum, forcing)
    w_n = pendulum.natural_frequency
    period = 2 * math.pi / nd.w

    def bottom(tau, y, *args):
        return math.sin(0.5 * y[0])

    def top(tau, y, *args):
        return math.cos(0.5 * y[0])

    sol = solve_ivp(nondimensional_rhs, (0.0, 30 * period), [orbit_2hz.theta0, orbit_2hz.omega0 / w_n],
                    args=(nd.gamma, nd.p, nd.w), rtol=1e-11, atol=1e-12, events=(bottom, top))
    assert sol.y[0, -1] - orbit_2hz.theta0 == pytest.approx(60 * math.pi, abs=1e-6)
    assert sol.y[1, -1] * w_n == pytest.approx(orbit_2hz.omega0, abs=1e-5)
    assert np.allclose(np.abs(sol.y_events[0][:, 1]) * w_n, orbit_2hz.velocity_at_bottom, atol=1e-5)
    assert np.allclose(np.abs(sol.y_events[1][:, 1]) * w_n, orbit_2hz.velocity_at_top, atol=1e-5)


def test_floquet_multipliers_obey_liouville(orbit_2hz):
    # det of the monodromy = exp(-(c/m) T) for a flow with divergence -(c/m)
    det = np.prod(orbit_2hz.floquet_multipliers).real
    assert det == pytest.approx(math.exp(-orbit_2hz.pendulum.damping * orbit_2hz.period), rel=1e-6)


def test_perturbations_decay_at_the_multipliers_rate(orbit_2hz):
    pendulum, forcing = orbit_2hz.pendulum, orbit_2hz.forcing
    start = np.array([[orbit_2hz.theta0 + 1e-4, orbit_2hz.omega0]])
    after = stroboscopic_map(pendulum, [forcing], start, periods=40)
    error = math.hypot(after[0, 0] - orbit_2hz.theta0 - 80 * math.pi, (after[0, 1] - orbit_2hz.omega0) / pendulum.natural_frequency)
    rho = np.max(np.abs(orbit_2hz.floquet_multipliers))
    assert error < 1e-4 * rho ** 40 * 5  # complex multipliers: a constant factor of the eigenbasis


def test_clockwise_orbit_is_the_mirror(orbit_2hz):
    mirror = find_rotating_orbit(orbit_2hz.pendulum, orbit_2hz.forcing, direction=-1)
    assert mirror.theta0 == pytest.approx(-orbit_2hz.theta0, abs=1e-8)
    assert mirror.omega0 == pytest.approx(-orbit_2hz.omega0, abs=1e-7)
    assert mirror.velocity_at_top == pytest.approx(orbit_2hz.velocity_at_top, rel=1e-9)


def test_fourier_coefficients_rebuild_the_orbit(orbit_2hz):
    k = (len(orbit_2hz.fourier) - 1) // 2
    a, b = np.array(orbit_2hz.fourier[: k + 1]), np.array(orbit_2hz.fourier[k + 1:])
    phase = 2 * math.pi * orbit_2hz.forcing.frequency * orbit_2hz.t
    n = np.arange(1, k + 1)
    rebuilt = phase + a[0] + np.cos(np.outer(phase, n)) @ a[1:] + np.sin(np.outer(phase, n)) @ b
    assert np.max(np.abs(rebuilt - orbit_2hz.theta)) < 1e-3


def test_no_rotation_below_the_threshold():
    pendulum = presets.rig(0.01)
    with pytest.raises(ConfigError):
        find_rotating_orbit(pendulum, harmonic_forcing(0.02, w=2.0, pendulum=pendulum))


@pytest.fixture(scope="module")
def fold():
    pendulum = presets.rig(0.01)
    return pendulum, rotation_fold(pendulum, 2.0, p_from=0.2)


def test_fold_of_the_rotating_branch(fold):
    _, found = fold
    # issue acceptance: at w = 2, gamma = 0.01 the period-1 rotation folds at p = 0.041678 (spec: about 0.042)
    assert found.located and found.p == pytest.approx(0.041678, abs=1e-5)
    assert found.w == 2.0 and found.start.stable
    assert np.max(found.multipliers.real) == pytest.approx(1.0, abs=1e-6)  # the saddle-node's multiplier +1
    assert abs(found.multipliers[1]) < 1.0
    stable = [o.stable for o in found.branch.orbits]
    assert stable[0] and not stable[-1]  # the branch turns into the unstable rotation
    assert np.min(found.branch.parameter) > found.p  # the fold is the branch's smallest p


def test_newton_on_the_map_converges_just_above_the_fold_and_not_below(fold):
    """Newton shooting on the RK4 stroboscopic map (independent of the continuation), from the fold's
    orbit: a rotation 1e-6 above the fold, none 1e-6 below it (above, Newton takes 4 iterations)."""
    pendulum, found = fold
    x = found.branch.folds[0].orbit.x0
    above = find_rotating_orbit(pendulum, harmonic_forcing(found.p + 1e-6, w=2.0, pendulum=pendulum),
                                guess=(x[THETA], x[OMEGA]), max_iterations=12)
    assert above.residual < 1e-9 and np.max(np.abs(above.floquet_multipliers)) == pytest.approx(1.0, abs=0.05)
    with pytest.raises(ConfigError):
        find_rotating_orbit(pendulum, harmonic_forcing(found.p - 1e-6, w=2.0, pendulum=pendulum),
                            guess=(x[THETA], x[OMEGA]), max_iterations=12)


def test_direct_simulation_either_side_of_the_fold(fold):
    """Just above the fold a start on the orbit keeps rotating; just below, from the same state, the
    rotation is lost (a brute-force check that does not use the shooting)."""
    pendulum, found = fold
    x = found.branch.folds[0].orbit.x0
    start = np.array([[x[THETA], x[OMEGA]]])
    turns = {}
    for dp in (+0.002, -0.002):
        forcing = harmonic_forcing(found.p + dp, w=2.0, pendulum=pendulum)
        end = stroboscopic_map(pendulum, [forcing], start, periods=300, steps_per_period=100)
        turns[dp] = (end[0, 0] - start[0, 0]) / (2 * math.pi)
    assert turns[0.002] == pytest.approx(300, abs=0.25)  # one revolution per period throughout
    assert abs(turns[-0.002]) < 290


def test_no_fold_without_a_stable_rotation():
    found = rotation_fold(presets.rig(0.01), 0.3, p_from=(0.05,))
    assert not found.located and np.isnan(found.p) and found.branch is None and "no stable" in found.stop_reason
