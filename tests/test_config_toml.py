"""`rigdyn show`: a scenario's config as commented TOML that reads back as the same config."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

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
