"""Scenario continuation.drill_stick_slip at its quick size: the Dataset, the verdicts, the located speed
where the stick phase vanishes, and claims that fail when the data disagree."""

import math

import numpy as np
import pytest

from rigdyn.errors import ConfigError
from rigdyn.scenarios import registry
from rigdyn.scenarios.base import check_dataset

# [rad/s] drillstring.orbits at rtol 1e-11 and locate_tol 1e-12 (tests/drillstring/test_stick_slip_orbits.py)
VANISHING = 19.0352950
SCENARIO = registry.get("continuation.drill_stick_slip")


@pytest.fixture(scope="module")
def quick():
    config = SCENARIO.quick_config()
    return config, SCENARIO.run(config, workers=1)


def test_the_dataset_carries_units_and_provenance(quick):
    _, ds = quick
    check_dataset(ds)
    units = {"top_speed": "rad/s", "period": "s", "stick_duration": "s", "bit_speed_max": "rad/s",
             "multiplier": "1", "stick_vanishes_at": "rad/s", "sim_period": "s", "branch_bit_speed_max_at_sim": "rad/s",
             "vanishing_check_stops": "1"}
    assert {name: ds[name].attrs["units"] for name in units} == units
    assert np.all(np.diff(ds["top_speed"].values) > 0)
    assert np.all(ds["branch_at_sim_converged"].values == 1)


def test_every_verdict_holds_at_quick_size(quick):
    _, ds = quick
    q = SCENARIO.metrics(ds)
    failed = {name: (v.reproduced, v.claim) for name, v in q.items() if v.ok is False}
    assert not failed, failed
    assert q["frequency_at_start_hz"].basis == "calibrated"  # J was fitted to the Fig. 4.3 frequency
    assert q["stick_vanishes_at_rad_s"].basis == "reported" and q["stick_vanishes_at_rad_s"].ok is None


def test_the_vanishing_speed_agrees_with_the_tight_location(quick):
    config, ds = quick
    # the quick settings locate it to locate_tol; the reference is given to 5e-8 rad/s
    assert abs(float(ds["stick_vanishes_at"]) - VANISHING) <= config.continuation.locate_tol + 5e-8
    stops = ds["vanishing_check_stops"].values
    assert stops[0] >= 8 and stops[1] == 0  # 20 s: ~10 periods below, none above
    # the upward leg ends below it, its stick durations falling towards 0
    up = ds["leg"].values == 1
    assert ds["top_speed"].values[up].max() < float(ds["stick_vanishes_at"])
    assert np.all(np.diff(ds["stick_duration"].values) < 0)


def test_the_comparison_claims_fail_on_disagreeing_data(quick):
    _, ds = quick
    bad = ds.copy(deep=True)
    bad["sim_period"].values[1] += 1e-4  # a period 0.1 ms off: far beyond the integration error
    bad["sim_bit_speed_max"].values[2] -= 1e-3
    bad["vanishing_check_stops"].values[1] = 1  # a stick phase above the located speed
    q = SCENARIO.metrics(bad)
    assert q["period_vs_simulations_s"].ok is False
    assert q["bit_speed_max_vs_simulations_rad_s"].ok is False
    assert q["stick_vanishing_bracketed"].ok is False
    assert q["stick_duration_vs_simulations_s"].ok is True


def test_the_figure_marks_the_vanishing_and_names_units(quick):
    _, ds = quick
    fig = SCENARIO.plot(ds)
    assert len(fig.axes) == 3
    assert all("[" in ax.get_ylabel() and "]" in ax.get_ylabel() for ax in fig.axes)
    assert "[rad/s]" in fig.axes[-1].get_xlabel()
    starred = [line for ax in fig.axes for line in ax.lines if line.get_marker() == "*"]
    assert len(starred) == 3 and all(math.isclose(line.get_xdata()[0], float(ds["stick_vanishes_at"]))
                                     for line in starred)


@pytest.mark.parametrize(("data", "field"), [
    ({"start_top_speed_rad_s": 30.0}, "start_top_speed_rad_s"),
    ({"simulations": {"top_speeds_rad_s": [0.2, 3.0]}}, "simulations.top_speeds_rad_s"),
    ({"top_speed_range_rad_s": [1.0, 15.0]}, "top_speed_range_rad_s"),  # the 18 rad/s simulation lies outside
    ({"top_speed_range_rad_s": [5.0, 2.0], "start_top_speed_rad_s": 3.0}, "top_speed_range_rad_s"),
])
def test_the_config_refuses_inconsistent_ranges(data, field):
    with pytest.raises(ConfigError) as error:
        SCENARIO.Config.from_dict(data)
    assert error.value.field == field
