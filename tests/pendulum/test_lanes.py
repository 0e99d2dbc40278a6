"""The vector-lane engine: the same numbers as the generic engine and as before the lane engine.

Reference values: regression_values.json (its provenance says how and at which commit they were made).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rigdyn.errors import ConfigError
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.pendulum import presets
from rigdyn.pendulum.basins import cell_centres, pendulum_basins
from rigdyn.pendulum.lanes import LANES, strobe_lanes
from rigdyn.pendulum.model import OMEGA, THETA, PendulumRigParams, harmonic_forcing, initial_state, pendulum_system

from regression_values import BASINS, wave_values

REFERENCE = json.loads(Path(__file__).with_name("regression_values.json").read_text())


def test_wave_runs_reproduce_the_reference():
    """R of both variants as before the lane module existed. Members whose R differs at all are chaotic
    ones where one rounding step grows over 20 s; the CPU's vector width may decide those."""
    now = np.array(wave_values()["rotation"])
    before = np.array(REFERENCE["wave"]["rotation"])
    close = np.abs(now - before) <= 1e-9
    assert close.mean() >= 0.9, np.abs(now - before).max()
    assert np.median(np.abs(now - before)) <= 1e-12


def test_basin_labels_reproduce_the_generic_engine():
    """Lane basins against the generic engine's labels on the same grid (rounding decides only points on
    basin boundaries: at most 1 % may differ)."""
    pendulum = presets.rig(BASINS["gamma"])
    theta, velocity = cell_centres(BASINS["n"], BASINS["n"], BASINS["velocity_max"])
    for p in BASINS["p_values"]:
        basins = pendulum_basins(pendulum, harmonic_forcing(p, w=BASINS["w"], pendulum=pendulum), theta,
                                 velocity * pendulum.natural_frequency, periods=BASINS["periods"],
                                 steps_per_period=BASINS["steps_per_period"], record=BASINS["record"],
                                 rest_amplitude=BASINS["rest_amplitude"], extend=BASINS["extend"])
        before = np.array(REFERENCE["basins"][str(p)])
        assert basins.labels.shape == before.shape
        assert np.mean(basins.labels == before) >= 0.99, p
        assert len(np.unique(before)) >= 2  # a reference with one label would test nothing


def test_strobe_lanes_follow_the_si_model_on_the_generic_engine():
    """RK4 is invariant under the change of time scale: the same iterates up to rounding (short run,
    before rounding can grow)."""
    pendulum = presets.rig(0.01)
    forcing = harmonic_forcing(0.2, w=2.0, pendulum=pendulum)
    w_n, period = pendulum.natural_frequency, 1.0 / forcing.frequency
    rng = np.random.default_rng(3)
    x0 = np.column_stack([rng.uniform(-math.pi, math.pi, 21), rng.uniform(-2, 2, 21)])  # not a multiple of LANES
    tail = strobe_lanes(x0, [0.2], [2.0], np.zeros((21, 1)), gamma=0.01, step=2 * math.pi / 2.0 / 50,
                        n_steps=500, every=50, samples=4)
    states = np.array([initial_state(t, v * w_n, forcing) for t, v in x0])
    ens = simulate_ensemble(pendulum_system(pendulum, forcing), states, (0.0, 10 * period), period / 50,
                            params=PendulumRigParams(pendulum, forcing).to_array(), save_every=50)
    assert np.allclose(tail[:, :, 0], ens.x[-4:, :, THETA].T, atol=1e-9, rtol=0)
    assert np.allclose(tail[:, :, 1], ens.x[-4:, :, OMEGA].T / w_n, atol=1e-9, rtol=0)


def test_strobe_lanes_do_not_depend_on_threads_or_neighbours():
    rng = np.random.default_rng(5)
    n = 3 * LANES + 5
    x0 = np.column_stack([rng.uniform(-math.pi, math.pi, n), rng.uniform(-2, 2, n)])
    phases = rng.uniform(0, 2 * math.pi, (n, 3))
    kwargs = dict(gamma=0.05, step=0.01, n_steps=3000, every=100, samples=5)
    one = strobe_lanes(x0, [0.1, 0.05, 0.02], [1.8, 2.0, 2.3], phases, workers=1, **kwargs)
    two = strobe_lanes(x0, [0.1, 0.05, 0.02], [1.8, 2.0, 2.3], phases, workers=2, **kwargs)
    alone = strobe_lanes(x0[7:8], [0.1, 0.05, 0.02], [1.8, 2.0, 2.3], phases[7:8], **kwargs)
    assert np.array_equal(one, two)
    assert np.array_equal(one[7], alone[0])


@pytest.mark.parametrize("field, kwargs", [
    ("phases", {"phases": np.zeros((2, 2))}),
    ("samples", {"samples": 100}),
    ("step", {"step": -1.0}),
    ("every", {"every": 0}),
])
def test_strobe_lanes_name_the_bad_argument(field, kwargs):
    args = dict(initial=np.zeros((2, 2)), amplitude=[0.1], frequency=[2.0], phases=np.zeros((2, 1)), gamma=0.0,
                step=0.1, n_steps=10, every=5, samples=2)
    args.update(kwargs)
    with pytest.raises(ConfigError, match=field):
        strobe_lanes(**args)


def test_ramped_forcing_is_refused():
    pendulum = presets.rig(0.01)
    forcing = harmonic_forcing(0.2, w=2.0, pendulum=pendulum, ramp_down=5.0, low_frequency=1.0)
    with pytest.raises(ConfigError, match="forcing"):
        pendulum_basins(pendulum, forcing, [0.0], [0.0], periods=10, steps_per_period=10, record=4)


def test_one_forcing_for_all_lanes_gives_the_per_lane_numbers():
    """Members sharing their phases run on one set of phasors per block; the arithmetic is the same."""
    rng = np.random.default_rng(8)
    n = LANES + 3
    x0 = np.column_stack([rng.uniform(-math.pi, math.pi, n), rng.uniform(-2, 2, n)])
    phases = np.full((n, 2), 0.4)
    kwargs = dict(gamma=0.01, step=0.02, n_steps=2000, every=100, samples=3)
    shared = strobe_lanes(x0, [0.2, 0.05], [2.0, 2.7], phases, **kwargs)
    phases[-1] = 1.0  # one member with its own wave: every block runs per-lane phasors
    per_lane = strobe_lanes(x0, [0.2, 0.05], [2.0, 2.7], phases, **kwargs)
    assert np.array_equal(shared[:-1], per_lane[:-1])
    assert not np.array_equal(shared[-1], per_lane[-1])
