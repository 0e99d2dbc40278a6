"""The stick-slip map: the linear stability boundary of steady drilling, and what runs from either start do."""

from __future__ import annotations

import numpy as np
import pytest

from rigdyn.scenarios import registry
from rigdyn.scenarios.drill_stick_slip_map import StickSlipMapConfig, stability_torque, steady_growth

CONFIG = StickSlipMapConfig()


@pytest.mark.parametrize("wob", [1400.0, 2500.0])
def test_the_boundary_is_where_the_largest_eigenvalue_changes_sign(wob: float) -> None:
    plant = CONFIG.rig(wob=wob)
    torque = stability_torque(plant, np.geomspace(20.0, 240.0, 50))
    assert steady_growth(plant, torque - 1e-3)[1] > 0 > steady_growth(plant, torque + 1e-3)[1]
    # more weight on bit, more velocity weakening: a larger torque (faster drilling) is needed for stability
    assert stability_torque(CONFIG.rig(wob=wob + 500.0), np.geomspace(20.0, 240.0, 50)) > torque


def test_no_steady_drilling_point_means_no_start_from_it() -> None:
    state, growth = steady_growth(CONFIG.rig(), 1e-3)
    assert state is None and np.isnan(growth)


def test_the_quick_map_holds_its_claims_and_says_whether_starts_differ() -> None:
    scenario = registry.get("map.drill_stick_slip")
    ds = scenario.run(scenario.quick_config(), workers=1)
    quantities = scenario.metrics(ds)
    assert quantities["unstable_steady_drilling_leaves_it"].ok
    assert quantities["stable_steady_drilling_returns"].ok
    assert quantities["frequency_falls_with_inertia"].ok
    assert quantities["starts_that_differ"].explanation  # either where they differ, or that they never do
    # from rest, the bit sticks somewhere on the grid, at the low torques where steady drilling is unstable
    rest = ds["stick_fraction"].sel(start="rest")
    assert float(rest.max()) > 0 and np.all(rest.values[ds["steady_growth"].values < -0.01] == 0)
