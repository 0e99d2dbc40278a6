"""The drill-string scenarios in their quick form: Datasets carry units and provenance, the issue's
acceptance quantities hold, and the figures draw from the Dataset alone."""

import io
import math

import matplotlib
import pytest
import xarray as xr

from rigdyn.scenarios import registry
from rigdyn.scenarios.base import check_dataset

matplotlib.use("Agg")

ACCEPTANCE = {
    "fig3.18": ["min_torque_nm", "min_torque_speed_rpm", "torque_at_60rpm_nm", "quadrature_max_error_nm",
                "continuity_at_zero_nm"],
    "table4.1": [f"motor_torque_pair{i}_{s}" for i in range(1, 5) for s in ("nm", "envelope_low_nm")],
    "table4.2": ["mean_jt_kgm2", "synthetic_first_order_fit_jt_kgm2", "synthetic_first_order_fit_ct_nms_per_rad"],
    "fig4.3": ["bit_speed_peak_frequency_hz", "bit_speed_max_rad_s", "stick_fraction"],
    "fig4.8": ["bit_speed_peak_frequency_hz", "bit_speed_max_rad_s", "stick_fraction"],
    "fig4.11": ["final_bit_speed_error_rad_s", "final_torque_nm", "settling_time_s"],
    "fig4.12": ["final_bit_speed_error_rad_s", "final_torque_nm", "settling_time_s"],
    "fig4.18": ["stick_fraction_controlled", "limit_cycle_bit_speed_min_rad_s", "limit_cycle_bit_speed_max_rad_s",
                "applied_torque_min_nm", "applied_torque_max_nm",
                "floor_only_final_bit_speed_error_rad_s", "delay_only_bit_speed_peak_to_peak_rad_s"],
    "fig4.19": ["stick_fraction_controlled", "limit_cycle_bit_speed_min_rad_s", "limit_cycle_bit_speed_max_rad_s",
                "applied_torque_min_nm", "applied_torque_max_nm", "floor_only_final_bit_speed_error_rad_s",
                "delay_only_bit_speed_peak_to_peak_rad_s"],
    "fig4.21": ["off_window_1_stick_fraction", "on_window_1_stick_fraction", "on_window_1_bit_speed_peak_to_peak_rad_s",
                "off_window_2_stick_fraction", "on_window_2_stick_fraction"],
    "table4.3": [f"case_{c}_reduces_vibration" for c in "abcdef"],
    "drill_control_comparison": ["sliding_mode_floor_only_vibration_reduction_percent",
                                 "sliding_mode_delay_floor_stick_fraction"],
}

_DATASETS: dict[str, xr.Dataset] = {}


def _dataset(scenario_id: str) -> xr.Dataset:
    if scenario_id not in _DATASETS:
        scenario = registry.get(scenario_id)
        _DATASETS[scenario_id] = scenario.run(scenario.quick_config(), workers=1)
    return _DATASETS[scenario_id]


@pytest.mark.parametrize("scenario_id", list(ACCEPTANCE))
def test_quick_scenario_meets_its_acceptance(scenario_id):
    scenario = registry.get(scenario_id)
    ds = _dataset(scenario_id)
    check_dataset(ds)
    quantities = scenario.metrics(ds)
    failing = {k: (quantities[k].reproduced, quantities[k].claim) for k in ACCEPTANCE[scenario_id]
               if not quantities[k].ok}
    assert not failing
    assert all(math.isfinite(q.reproduced) or q.ok is False for q in quantities.values())


@pytest.mark.parametrize("scenario_id", ["fig3.18", "fig4.8", "fig4.18", "table4.3"])
def test_dataset_round_trips_through_netcdf_and_plots(scenario_id):
    scenario = registry.get(scenario_id)
    ds = _dataset(scenario_id)
    again = xr.load_dataset(io.BytesIO(ds.to_netcdf(engine="h5netcdf")), engine="h5netcdf")
    assert scenario.metrics(again) == scenario.metrics(ds)
    scenario.plot(again).savefig(io.BytesIO(), format="png", dpi=40)


def test_thesis_numbers_that_do_not_reproduce_are_reported_as_such():
    q = registry.get("table4.2").metrics(_dataset("table4.2"))
    assert q["mean_ct_nms_per_rad"].ok is False  # the table's c_t average 11.41, the thesis prints 11.38
    assert q["error_row5_percent"].ok is False and q["error_row6_percent"].ok is False


@pytest.mark.slow
def test_baseline_default_gains_are_the_winners_of_their_grid():
    """The PI and soft-torque defaults are not magic: they are what the documented grid picks."""
    from rigdyn.drillstring.control import PISpeedParams, SoftTorqueParams
    from rigdyn.scenarios.drill_control_comparison import PI_GRID, SOFT_TORQUE_GRID, ComparisonConfig, tune

    config = ComparisonConfig()
    pi, _ = tune(config, "pi_speed", PI_GRID)
    soft, _ = tune(config, "soft_torque", SOFT_TORQUE_GRID)
    assert pi == {k: getattr(PISpeedParams, k) for k in PI_GRID}
    assert soft == {k: getattr(SoftTorqueParams, k) for k in SOFT_TORQUE_GRID}


@pytest.mark.slow
@pytest.mark.parametrize("scenario_id", list(ACCEPTANCE))
def test_full_scenario_meets_its_acceptance(scenario_id):
    scenario = registry.get(scenario_id)
    ds = scenario.run(scenario.Config(), workers=1)
    check_dataset(ds)
    quantities = scenario.metrics(ds)
    assert not [k for k in ACCEPTANCE[scenario_id] if not quantities[k].ok]
