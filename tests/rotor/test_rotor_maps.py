"""Rotor response maps: onset of impacts against the closed-form grazing speed, row by row."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rigdyn.analysis.bifurcation import ResponseKind
from rigdyn.errors import ConfigError
from rigdyn.scenarios import registry
from rigdyn.scenarios.rotor_fig5_14 import SweepSettings
from rigdyn.scenarios.rotor_maps import CLASSES, RotorMapConfig, _onset_agrees, response_class

OMEGA = np.arange(70.0, 80.5, 1.0)


@pytest.mark.parametrize(("first", "grazing", "agrees"), [
    (76.0, 75.3, True), (75.0, 75.3, True), (77.0, 75.3, False), (74.0, 75.3, False),
    (math.nan, 75.3, False), (math.nan, math.nan, True), (72.0, math.nan, False),
    (math.nan, 85.0, True), (70.0, 60.0, True), (71.0, 60.0, False),
])
def test_onset_agrees_within_one_step_of_grazing(first: float, grazing: float, agrees: bool) -> None:
    assert _onset_agrees(first, grazing, OMEGA, 1.0) is agrees


def test_response_classes() -> None:
    assert CLASSES[response_class(ResponseKind.NO_IMPACT, 1)] == "no impact"
    assert CLASSES[response_class(ResponseKind.IMPACTING, 3)] == "period-3 impacting"
    assert CLASSES[response_class(ResponseKind.IMPACTING, 7)] == "period >= 4 impacting"
    assert CLASSES[response_class(ResponseKind.CHAOTIC, -1)] == "not periodic"


def test_a_small_map_starts_impacting_at_the_grazing_speed() -> None:
    scenario = registry.get("map.rotor")
    config = RotorMapConfig(omega_rad_s=(74.0, 88.0, 1.0), unbalances_kg_m=(7e-4, 1.2e-3), clearances_m=(4.5e-4,),
                            sweep=SweepSettings(transient_periods=60, sampling_periods=12, max_period=6,
                                                lyapunov_periods=0, points_per_period=16))
    ds = scenario.run(config, workers=1)
    for name in ("unbalance", "clearance"):
        grazing, first = ds[f"grazing_{name}"].values, ds[f"first_impact_{name}"].values
        assert np.all(np.abs(first - grazing) <= 1.0), (name, first, grazing)
    # more unbalance, earlier contact; more clearance, later contact (closed form and simulation alike)
    assert ds["grazing_unbalance"].values[1] < ds["grazing_unbalance"].values[0]
    assert scenario.metrics(ds)["onset_at_grazing_unbalance_rows"].ok


def test_a_clearance_that_holds_no_offset_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"clearances_m\[1\]"):
        RotorMapConfig.from_dict({"clearances_m": [4e-4, 1e-4]})
