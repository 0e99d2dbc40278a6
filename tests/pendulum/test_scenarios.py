"""The pendulum scenarios: example configs, Datasets with units and provenance, the acceptance
quantities (quick runs by default; the full setups under -m slow), figures drawn from the Dataset."""

import glob
import io
from pathlib import Path

import matplotlib
import pytest

from rigdyn.config import load_toml
from rigdyn.errors import ConfigError
from rigdyn.scenarios import registry
from rigdyn.scenarios.base import check_dataset

matplotlib.use("Agg")

ROOT = Path(__file__).parents[2]
IDS = ["fig6.3", "fig6.4", "fig6.7", "fig6.8", "fig6.9", "fig6.10", "pendulum_initiation"]


def _run(sid, config):
    scenario = registry.get(sid)
    ds = scenario.run(config, workers=2)
    check_dataset(ds)
    quantities = scenario.metrics(ds)
    figure = scenario.plot(ds)
    figure.savefig(io.BytesIO(), format="png", dpi=40)
    return ds, quantities


def test_every_scenario_has_an_example_config_with_its_defaults():
    found = {}
    for path in glob.glob(str(ROOT / "examples" / "configs" / "pendulum_*.toml")):
        data = load_toml(path)
        sid = data.pop("scenario")
        scenario = registry.get(sid)
        assert scenario.Config.from_dict(data) == scenario.Config(), path
        found[sid] = path
    assert sorted(found) == sorted(IDS)


@pytest.mark.parametrize("sid, bad", [("pendulum_initiation", {"trials": 0}),
                                      ("pendulum_initiation", {"window_s": 40.0}),
                                      ("pendulum_initiation", {"save_interval_s": 0.0015}),
                                      ("fig6.4", {"controllers": ["bang"]}),
                                      ("fig6.3", {"record": 500}),
                                      ("fig6.9", {"amplitudes_m": [-0.01]})])
def test_bad_config_values_are_one_line_errors(sid, bad):
    with pytest.raises(ConfigError):
        registry.get(sid).Config.from_dict(bad)


def test_fig6_7_quick_has_the_velocity_check():
    ds, q = _run("fig6.7", registry.get("fig6.7").quick_config())
    for name, thesis in (("velocity_at_bottom_rad_s", 16.12), ("velocity_at_top_rad_s", 10.3)):
        assert q[name].thesis == thesis and q[name].tolerance == pytest.approx(0.05 * thesis)
        assert q[name].ok, q[name]
    assert ds["success"].dims == ("controller", "frequency", "p", "trial")


def test_fig6_9_quick_claims():
    _, q = _run("fig6.9", registry.get("fig6.9").quick_config())
    assert q["kept_rotation_none_A1cm_slow"].ok and q["kept_rotation_tdf_A1cm_slow"].ok
    assert "tdf_mean_abs_u_A1cm_slow" in q


@pytest.mark.slow
@pytest.mark.parametrize("sid", IDS)
def test_quick_scenarios(sid):
    _, q = _run(sid, registry.get(sid).quick_config())
    assert q and all(isinstance(v.ok, bool) == (v.basis not in ("reported", "not comparable")) for v in q.values())
    assert any(v.basis == "claim" for v in q.values())


@pytest.fixture(scope="module")
def full_table():
    return _run("pendulum_initiation", registry.get("pendulum_initiation").Config())[1]


@pytest.mark.slow
def test_initiation_table_acceptance(full_table):
    q = full_table
    for f in (1.6, 2.0, 2.5):
        for p in (0.2, 0.3, 0.5):
            assert q[f"success_none_f{f:.1f}_p{p:g}"].reproduced == 0.0
        for p in (0.2, 0.3):
            for c in ("tdf", "velocity_comparison"):
                assert q[f"success_{c}_f{f:.1f}_p{p:g}"].reproduced >= 0.9, (c, f, p)
            if (f, p) != (1.6, 0.3):
                assert q[f"success_velocity_comparison_halves_f{f:.1f}_p{p:g}"].reproduced >= 0.9, (f, p)
    assert q["success_bang_bang_f2.0_p0.2"].reproduced > q["success_bang_bang_f1.6_p0.2"].reproduced


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="with the spec's halves rule velocity comparison initiates 33 of 40 trials "
                   "at 1.6 Hz, p = 0.3: anticlockwise starts compare a speed one revolution old (the "
                   "default latest-passage rule: 40 of 40)")
def test_velocity_comparison_spec_reading_at_1_6_hz_p_0_3(full_table):
    assert full_table["success_velocity_comparison_halves_f1.6_p0.3"].reproduced >= 0.9


@pytest.mark.slow
def test_maintenance_and_noise_acceptance():
    _, q = _run("fig6.9", registry.get("fig6.9").Config())
    assert q["kept_rotation_none_A1cm_slow"].reproduced == 0.0
    assert q["kept_rotation_tdf_A1cm_slow"].reproduced == 1.0
    _, q = _run("fig6.10", registry.get("fig6.10").Config())
    for where in ("control", "excitation"):
        assert q[f"kept_rotation_tdf_noise_on_{where}"].reproduced >= 0.9


@pytest.mark.slow
def test_basins_acceptance():
    config = registry.get("fig6.3").Config(n_theta=60, n_velocity=60)
    ds, q = _run("fig6.3", config)
    assert q["rotation_threshold_p"].ok
    assert q["rotating_fraction_p0.005"].reproduced == 0 and q["rotating_fraction_p0.02"].reproduced == 0
    assert q["rotating_fraction_p0.2"].ok and q["rotating_asymmetry_p0.2"].ok and q["mirror_agreement_p0.2"].ok
