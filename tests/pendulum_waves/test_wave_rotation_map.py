"""The wave-excited pendulum's rotation map: the same members as Fig. 6.23's study, per grid point."""

from __future__ import annotations

import numpy as np

from rigdyn.pendulum.study import wave_case_chunk
from rigdyn.scenarios import registry
from rigdyn.scenarios.wave_pendulum_map import WaveRotationMapConfig, map_members


def test_a_grid_point_runs_the_members_of_its_wave_case() -> None:
    # the map's member function gives, at a point, exactly what the study's chunk gives for that case
    config = WaveRotationMapConfig(p_values=(0.1774,), cutoffs_rad_s=(60.0,), realisations=4, duration_s=10.0)
    members = np.arange(4)
    got = map_members(config, {"p": np.full(4, 0.1774), "cutoff": np.full(4, 60.0)}, members, 7)
    want = wave_case_chunk(config.case(0.1774, 60.0), members, 7)
    assert np.array_equal(got["rotation_controlled"], want["rotation_controlled"])
    assert np.array_equal(got["rotation_uncontrolled"], want["rotation_uncontrolled"])


def test_the_quick_map_holds_its_claim() -> None:
    scenario = registry.get("map.wave_pendulum_rotation")
    ds = scenario.run(scenario.quick_config(), workers=1)
    assert scenario.metrics(ds)["control_never_lowers_rotation"].ok
    share = ds["rotating_controlled_proportion"].values
    assert np.all((share >= 0) & (share <= 1))
