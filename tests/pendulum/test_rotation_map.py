"""The pendulum's rotation map: no rotating initial state below the fold of the period-1 rotation."""

from __future__ import annotations

import numpy as np
import pytest

from rigdyn.errors import ConfigError
from rigdyn.scenarios import registry
from rigdyn.scenarios.pendulum_map import RotationMapConfig, fold_members


def test_the_quick_map_rotates_only_above_the_fold() -> None:
    scenario = registry.get("map.pendulum_rotation")
    ds = scenario.run(scenario.quick_config(), workers=1)
    quantities = scenario.metrics(ds)
    assert quantities["no_rotation_below_fold_rows"].ok and quantities["rotation_above_fold_rows"].ok
    # Fig. 6.3's threshold at w = 2, gamma = 0.01 (the continuation's fold, as in tests/pendulum/test_orbits.py)
    assert float(ds["fold_p"].sel(w=2.0)) == pytest.approx(0.041678, abs=1e-5)


def test_a_frequency_without_a_stable_rotation_has_no_fold() -> None:
    config = RotationMapConfig(w_values=(0.3,), continuation_from_p=(0.05,))
    assert np.isnan(fold_members(config, np.array([0]), 0)["fold_p"][0])


def test_a_record_longer_than_the_run_is_refused() -> None:
    with pytest.raises(ConfigError, match="record"):
        RotationMapConfig.from_dict({"periods": 10, "record": 12})
