"""Basins of attraction: a bistable system with a known answer, the grid layout, continuation of
unsettled points, the mirror check, and the pendulum's classifier on hand-picked initial states."""

from dataclasses import dataclass

import numba
import numpy as np
import pytest

from rigdyn.analysis.basins import UNCLASSIFIED, basins_of_attraction, mirror_agreement, state_grid
from rigdyn.analysis.rotation import MOTION_NAMES, Motion, classify_motion, motion_features
from rigdyn.core.system import Mode, Params, System, Variable
from rigdyn.errors import ConfigError
from rigdyn.pendulum import presets
from rigdyn.pendulum.model import OMEGA, THETA, PendulumRigParams, harmonic_forcing, initial_state, pendulum_system
from rigdyn.pendulum.orbits import find_rotating_orbit


@dataclass(frozen=True)
class RelaxParams(Params):
    rate: float = 1.0  # relaxation rate [1/s]


@numba.njit(cache=True)
def bistable_rhs(t, x, u, p, dx):
    dx[0] = p[0] * (x[0] - x[0] ** 3)  # attractors at +-1, repeller at 0
    dx[1] = -p[0] * x[1]


def bistable(rate=1.0) -> System:
    return System("bistable", (Variable("x", "1"), Variable("y", "1")), RelaxParams(rate), (Mode("flow", bistable_rhs),))


def _features(t, x):
    return x[-1, :, :1]


def _group(f):
    x = f[:, 0]
    return np.where(np.abs(x - 1) < 1e-3, 1, np.where(np.abs(x + 1) < 1e-3, 0, UNCLASSIFIED))


def test_state_grid_layout():
    states, shape = state_grid([9.0, 8.0, 7.0], {2: [1.0, 2.0], 0: [3.0, 4.0, 5.0]})
    assert shape == (2, 3)
    assert states.shape == (6, 3)
    assert np.all(states[:, 1] == 8.0)
    assert list(states[:3, 2]) == [1.0, 1.0, 1.0] and list(states[:3, 0]) == [3.0, 4.0, 5.0]
    with pytest.raises(ConfigError):
        state_grid([0.0], {3: [1.0]})


def test_bistable_basins_are_the_half_lines():
    xs = np.linspace(-2, 2, 9)  # includes the repeller 0, which stays put: unclassified
    b = basins_of_attraction(bistable(), [0.0, 0.5], {0: xs, 1: [-1.0, 1.0]}, (0.0, 20.0), 0.01,
                             featurize=_features, group=_group, names=("left", "right"), save_every=100)
    assert b.labels.shape == (9, 2)
    assert list(b.labels[:, 0]) == [0, 0, 0, 0, UNCLASSIFIED, 1, 1, 1, 1]
    assert np.array_equal(b.labels[:, 0], b.labels[:, 1])
    assert b.fraction(1).proportion == pytest.approx(8 / 18)
    assert mirror_agreement(b, {0: 1, 1: 0}) == 1.0


def test_unsettled_points_continue_in_extra_rounds():
    """Slow relaxation: after one span the points near the repeller are still on their way."""
    xs = np.array([-0.01, 0.5, 0.01])
    common = dict(featurize=_features, group=_group, names=("left", "right"), save_every=50)
    short = basins_of_attraction(bistable(), [0.0, 0.0], {0: xs}, (0.0, 5.0), 0.01, **common)
    longer = basins_of_attraction(bistable(), [0.0, 0.0], {0: xs}, (0.0, 5.0), 0.01, extend=3, **common)
    assert list(short.labels) == [UNCLASSIFIED, 1, UNCLASSIFIED]
    assert list(longer.labels) == [0, 1, 1]


def test_small_memory_limit_gives_the_same_labels():
    xs = np.linspace(-2, 2, 11)
    common = dict(featurize=_features, group=_group, names=("left", "right"), save_every=100)
    one = basins_of_attraction(bistable(), [0.0, 0.0], {0: xs}, (0.0, 10.0), 0.01, **common)
    blocks = basins_of_attraction(bistable(), [0.0, 0.0], {0: xs}, (0.0, 10.0), 0.01, memory_limit=2000, **common)
    assert np.array_equal(one.labels, blocks.labels)


def test_pendulum_classifier_on_hand_picked_states():
    """p = 0.2, w = 2, gamma = 0.01: the rotating orbit's section point and its mirror, the hanging
    position (exactly at rest it stays there), and a point that settles on the period-2 oscillation."""
    pendulum = presets.rig(0.01)
    forcing = harmonic_forcing(0.2, w=2.0, pendulum=pendulum)
    orbit = find_rotating_orbit(pendulum, forcing)
    w_n = pendulum.natural_frequency
    picks = [(orbit.theta0, orbit.omega0, Motion.ANTICLOCKWISE), (-orbit.theta0, -orbit.omega0, Motion.CLOCKWISE),
             (0.0, 0.0, Motion.REST), (0.0, 0.5 * w_n, Motion.PERIOD_2_OSCILLATION)]
    period = 1.0 / forcing.frequency
    system = pendulum_system(pendulum, forcing)
    for theta, omega, expected in picks:
        b = basins_of_attraction(
            system, initial_state(theta, omega, forcing), {THETA: [theta]}, (0.0, 300 * period), period / 100,
            featurize=lambda t, x: motion_features(x[..., THETA], x[..., OMEGA], w_n), group=classify_motion,
            names=MOTION_NAMES, save_every=100, record=17, params=PendulumRigParams(pendulum, forcing).to_array())
        assert b.labels[0] == expected, (theta, omega, expected.name)
