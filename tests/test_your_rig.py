"""A rig of one's own from a config file: the example configs, and rotor runs with another rig from ``rigdyn run``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from rigdyn.cli import cli
from rigdyn.config import load_toml
from rigdyn.errors import ConfigError
from rigdyn.scenarios import registry
from rigdyn.scenarios.drill_open_loop import OneDofConfig, TwoDofConfig
from rigdyn.scenarios.rotor_common import EXPERIMENTS, RotorConfig
from rigdyn.scenarios.rotor_fig5_14 import Table53Config

ROOT = Path(__file__).parents[1]
EXAMPLES = sorted((ROOT / "examples" / "configs").glob("*.toml"))
TINY_SWEEP = ("[sweep]\ntransient_periods = 150\nsampling_periods = 24\nmax_period = 12\nlyapunov_periods = 0\n"
              "points_per_period = 16\n")


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_every_example_config_is_valid_for_its_scenario(path: Path):
    data = load_toml(path)
    scenario = registry.get(data.pop("scenario"))
    config = scenario.Config.from_dict(data)
    if hasattr(config, "model_parameters"):
        assert config.model_parameters()


def test_the_table_5_1_conditions_each_have_a_config():
    named = {load_toml(p).get("experiment") for p in EXAMPLES if p.name.startswith("rotor_table5_1_")}
    assert named == set(EXPERIMENTS)


def test_an_explicit_law_with_a_rows_values_is_that_row():
    data = load_toml(ROOT / "examples" / "configs" / "drill_fig4_8_explicit_law.toml")
    data.pop("scenario")
    assert TwoDofConfig.from_dict(data).plant.params() == TwoDofConfig().plant.params()
    # and one value changed changes the law
    data["plant"]["law"]["lambda_k_m"] = 0.0045
    assert TwoDofConfig.from_dict(data).plant.params().lambda_k == 0.0045


@pytest.mark.parametrize(("data", "field"), [
    ({"law": {"lambda_s_m": 0.006, "lambda_k_m": 0.004, "lambda_d_per_speed_unit": 0.1,
              "lambda_str_m_per_speed_unit": 1e-5}, "wob_row_kn": 2.19, "wob_n": 2000.0}, "wob_row_kn"),
    ({"law": {"lambda_s_m": 0.006, "lambda_k_m": 0.004, "lambda_d_per_speed_unit": 0.1,
              "lambda_str_m_per_speed_unit": 1e-5}}, "wob_n"),
    ({"wob_row_kn": "none"}, "wob_row_kn"),
    ({"wob_row_kn": 2.0}, "wob_row_kn"),
])
def test_the_law_is_a_row_or_explicit_never_both(data, field):
    with pytest.raises(ConfigError) as error:
        OneDofConfig.from_dict(data)
    assert error.value.field == field


@pytest.mark.parametrize(("data", "field"), [
    ({"rotor": {"offset_x_m": 4.8e-4}}, "rotor.offset_x_m"),
    ({"rotor": {"clearance_m": 2e-4}}, "rotor.clearance_m"),
    ({"separation_rule": "contact", "rotor": {"ring_damping_y_ns_per_m": 0.0}}, "rotor.ring_damping_y_ns_per_m"),
    ({"rotor": {"ring_damping_x_ns_per_m": 0.0}, "separation_rule": "contact"}, "rotor.ring_damping_x_ns_per_m"),
    ({"experiment": "5.8a", "rotor": {"imbalance_mass_kg": 0.02}}, "rotor.imbalance_mass_kg"),
    ({"rotor": {"rotor_mass_kg": -1.0}}, "rotor.rotor_mass_kg"),
])
def test_a_bad_rotor_is_refused_naming_the_field(data, field):
    with pytest.raises(ConfigError) as error:
        Table53Config.from_dict(data)
    assert error.value.field == field and "\n" not in str(error.value)


def test_the_rotor_defaults_are_table_5_2():
    from rigdyn.rotor import table_5_2

    assert RotorConfig().params() == table_5_2()
    assert Table53Config(experiment="5.8a").rotor_params().unbalance == pytest.approx(477.5e-6, rel=1e-12)


def _run(tmp_path: Path, text: str) -> tuple[xr.Dataset, dict]:
    config = tmp_path / "rig.toml"
    config.write_text(text)
    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["run", str(config), "--out", str(out), "--workers", "1"])
    assert result.exit_code == 0, result.output
    scenario = load_toml(config)["scenario"]
    with xr.open_dataset(out / f"{scenario}.nc", engine="h5netcdf") as ds:
        return ds.load(), json.loads((out / "summary.json").read_text())["scenarios"][scenario]


def _default(scenario_id: str, text: str) -> xr.Dataset:
    data = json.loads(json.dumps(_toml(text)))
    data.pop("scenario")
    data.pop("rotor")
    scenario = registry.get(scenario_id)
    return scenario.run(scenario.Config.from_dict(data), workers=1)


def _toml(text: str) -> dict:
    import tomllib

    return tomllib.loads(text)


def test_table5_3_runs_for_another_unbalance_from_rigdyn_run(tmp_path: Path):
    text = ('scenario = "table5.3"\nsegments = [[80.9, 81.9, 0.25]]\n' + TINY_SWEEP +
            "[rotor]\nimbalance_mass_kg = 0.045\n")
    ds, entry = _run(tmp_path, text)
    default = _default("table5.3", text)
    samples, reference = ds["x_r_sample"].values, default["x_r_sample"].values
    assert samples.shape == reference.shape and np.all(np.isfinite(samples))
    # a larger unbalance: impacts from lower speeds and a different orbit
    assert ds["n_impacts"].sum() > default["n_impacts"].sum()
    assert not np.allclose(samples, reference)
    assert float(ds["grazing_frequency"]) < float(default["grazing_frequency"]) - 1.0
    assert "rotor.imbalance_mass_kg" in entry["changed"] and entry["setup"] == "your configuration"


def test_fig5_14_runs_for_another_clearance_from_rigdyn_run(tmp_path: Path):
    text = ('scenario = "fig5.14"\nomega_min = 82.0\nomega_max = 83.0\nomega_step = 0.25\npanel_omegas = [82.5]\n'
            "panel_periods = 2\nn_ranges = 1\n" + TINY_SWEEP + "[rotor]\nclearance_m = 4.5e-4\n")
    ds, entry = _run(tmp_path, text)
    default = _default("fig5.14", text)
    assert float(ds["gamma"]) == 4.5e-4 and float(default["gamma"]) == 5e-4
    assert np.all(np.isfinite(ds["panel_x_r"].values)) and np.all(np.isfinite(ds["x_r_sample"].values))
    assert not np.allclose(ds["panel_x_r"].values, default["panel_x_r"].values)
    assert "rotor.clearance_m" in entry["changed"]


def test_table5_3_at_an_experiments_imbalance_compares_with_the_experimental_column():
    scenario = registry.get("table5.3")
    config = Table53Config.from_dict({"experiment": "5.8a", "segments": [[86.0, 89.0, 0.5]], "sweep": {
        "transient_periods": 150, "sampling_periods": 24, "max_period": 12, "lyapunov_periods": 0,
        "points_per_period": 16}})
    ds = scenario.run(config, workers=1)
    q = scenario.metrics(ds)
    end = q["experiment_no_impact_to_rad_s"]
    assert end.basis == "predicted" and end.thesis == 77.82
    # the model at 477.5e-6 kg m grazes near 87.8 rad/s, about 10 rad/s above the rig: known not to match
    assert math.isclose(float(ds["grazing_frequency"]), 87.77, abs_tol=0.01)
    assert end.ok is False and "model limit" in end.explanation
    assert "experiment_response_sequence" in q
    # another condition of Table 5.1 stands beside the column, not compared
    other = scenario.metrics(ds.assign_attrs(config=config.model_copy(update={"experiment": "5.3a"})
                                             .model_dump_json()))
    assert other["experiment_no_impact_to_rad_s"].basis == "not comparable"
    # the default setup has none of these quantities
    assert not any(k.startswith("experiment_") for k in scenario.metrics(ds.assign_attrs(
        config=Table53Config().model_dump_json())))


def test_the_controllers_hold_reaches_the_compiled_loop():
    from rigdyn.pendulum import presets
    from rigdyn.pendulum.control import controlled_pendulum
    from rigdyn.pendulum.model import HarmonicForcing
    from rigdyn.pendulum.trials import run_trials
    from rigdyn.scenarios._pendulum_trials import InitiationConfig

    assert controlled_pendulum(presets.rig(0.03), HarmonicForcing(), hold=0.002).sample_period == 0.002
    assert controlled_pendulum(presets.rig(0.03), HarmonicForcing()).sample_period == 0.001
    with pytest.raises(ConfigError, match="hold"):
        run_trials(presets.rig(0.03), [HarmonicForcing()], [presets.controller("none")], np.zeros((1, 2)), 0.1,
                   seed=0, hold=0.0015)
    with pytest.raises(ConfigError, match="hold_s"):
        InitiationConfig.from_dict({"hold_s": 0.0015})
