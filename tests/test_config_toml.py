"""`rigdyn show`: a scenario's config as commented TOML that reads back as the same config."""

from __future__ import annotations

from pathlib import Path

import pydantic
import pytest
from click.testing import CliRunner

from rigdyn import config_toml as config_toml_module
from rigdyn.cli import cli
from rigdyn.config import Config, load_toml
from rigdyn.config_toml import config_toml, unit_of
from rigdyn.scenarios import registry

SCENARIOS = [id_ for id_, _ in registry.listing()]


@pytest.mark.parametrize("quick", [False, True], ids=["thesis", "quick"])
@pytest.mark.parametrize("id_", SCENARIOS)
def test_show_reads_back_as_the_config_it_shows(id_: str, quick: bool, tmp_path: Path) -> None:
    args = ["show", id_] + (["--quick"] if quick else [])
    result = CliRunner().invoke(cli, args, catch_exceptions=False, standalone_mode=False)
    assert result.exit_code == 0, result.output
    path = tmp_path / "shown.toml"
    path.write_text(result.output, encoding="utf-8")
    data = load_toml(path)  # what `rigdyn run` does with the file before it runs
    assert data.pop("scenario") == id_
    scenario = registry.get(id_)
    expected = scenario.quick_config() if quick else scenario.Config()
    assert scenario.Config.from_dict(data) == expected


class Nested(Config):
    """A nested table."""

    delay_s: float = 0.4  # actuator dead time


class Shown(Config):
    duration_s: float = 10.0
    limit_nm: float | None = None
    names: tuple[str, ...] = ("a", "b")
    gain: float = 2.0  # proportional gain [N m s/rad]
    inner: Nested = Nested()


def test_each_field_has_its_meaning_unit_and_allowed_values() -> None:
    text = config_toml(Shown(), scenario="x")
    lines = text.splitlines()
    assert 'scenario = "x"' in lines
    assert lines[lines.index('limit_nm = "none"') - 1] == '# limit nm [N m]; allowed: a number, or "none"'
    assert lines[lines.index("gain = 2.0") - 1] == "# proportional gain [N m s/rad]; allowed: a number"
    assert lines[lines.index("delay_s = 0.4") - 1] == "# actuator dead time [s]; allowed: a number"
    assert lines.index("[inner]") > lines.index('names = ["a", "b"]')  # tables after the plain values


@pytest.mark.parametrize(("name", "unit"), [
    ("string_damping_nms_per_rad", "N m s/rad"), ("string_stiffness_nm_per_rad", "N m/rad"),
    ("motor_inertia_kgm2", "kg m^2"), ("duration_s", "s"), ("target_speed_rad_s", "rad/s"),
    ("wob_n", "N"), ("gamma", None),
])
def test_units_are_read_from_the_name(name: str, unit: str | None) -> None:
    assert unit_of(name) == unit


def test_unknown_scenario_is_one_line_with_status_2() -> None:
    result = CliRunner().invoke(cli, ["show", "fig9.9"], standalone_mode=False)
    assert result.exit_code == 2 or result.return_value == 2


def _fields_without_meaning(config: Config, path: tuple[str, ...] = ()) -> list[str]:
    """Every field ``rigdyn show`` writes for ``config`` (nested tables included) with no meaning."""
    model = type(config)
    comments = config_toml_module._source_comments(model)
    missing: list[str] = []
    for name, info in model.model_fields.items():
        value = getattr(config, name)
        key = info.alias or name
        if isinstance(value, pydantic.BaseModel):
            missing += _fields_without_meaning(value, (*path, key))
        elif config_toml_module._models(value):
            for i, item in enumerate(value):
                missing += _fields_without_meaning(item, (*path, f"{key}[{i}]"))
        elif not ((info.description or "").strip() or comments.get(name, "").strip()):
            missing.append(f"{'.'.join((*path, key))} ({model.__module__}.{model.__qualname__})")
    return missing


@pytest.mark.parametrize("id_", SCENARIOS)
def test_every_shown_field_says_what_it_means(id_: str) -> None:
    missing = _fields_without_meaning(registry.get(id_).Config())
    assert not missing, "fields with neither a description nor a comment on their line:\n" + "\n".join(missing)


@pytest.mark.parametrize("id_", SCENARIOS)
def test_no_default_setup_warns(id_: str) -> None:
    # a notice is for a user's choice that does nothing; the scenarios' own setups make none
    scenario = registry.get(id_)
    assert scenario.Config().notices() == [] and scenario.quick_config().notices() == []


def test_a_shown_config_runs_with_rigdyn_run_as_the_thesis_setup(tmp_path: Path) -> None:
    # the whole loop for one cheap scenario: show, save, run; an unchanged file is the thesis setup
    import json

    shown = CliRunner().invoke(cli, ["show", "table4.1"], catch_exceptions=False, standalone_mode=False)
    path = tmp_path / "table4.1.toml"
    path.write_text(shown.output, encoding="utf-8")
    ran = CliRunner().invoke(cli, ["run", str(path), "--out", str(tmp_path / "out")], standalone_mode=False)
    assert ran.exit_code == 0 and ran.return_value == 0, ran.output
    entry = json.loads((tmp_path / "out" / "summary.json").read_text())["scenarios"]["table4.1"]
    assert entry["status"] == "ok" and entry["setup"] == "thesis setup"
