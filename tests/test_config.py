"""Configs: the base model's rules, TOML loading and one-line errors naming field, value and rule."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import pydantic
import pytest
from pydantic import Field

from rigdyn.config import Config, config_error, load_toml
from rigdyn.errors import ConfigError


class Solver(Config):
    rtol: float = Field(1e-6, gt=0)
    method: Literal["rk4", "dopri5"] = "dopri5"


class SlidingMode(Config):
    kind: Literal["sliding_mode"] = "sliding_mode"
    gain: float = Field(1.0, ge=0, le=10)


class Pid(Config):
    kind: Literal["pid"] = "pid"
    kp: float = 1.0


class Rig(Config):
    mass: float = Field(2.0, gt=0)
    members: int = Field(16, ge=1)
    label: int | str = "a"
    stiffness: list[Annotated[float, Field(gt=0)]] = [1.0, 2.0]
    solver: Solver = Solver()
    controller: Annotated[SlidingMode | Pid, Field(discriminator="kind")] = SlidingMode()
    flag: bool = False


class Required(Config):
    length: float = Field(gt=0)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"solver": {"rtol": -1.0}}, "solver.rtol: got -1.0; allowed: a number > 0"),
        ({"solver": {"rtol": "tight"}}, "solver.rtol: got 'tight'; allowed: a number > 0"),
        ({"members": 0}, "members: got 0; allowed: an integer >= 1"),
        ({"members": 1.5}, "members: got 1.5; allowed: an integer >= 1"),
        ({"mass": float("nan")}, "mass: got nan; allowed: a finite number > 0"),
        ({"stiffness": [1.0, -3.0]}, "stiffness[1]: got -3.0; allowed: a number > 0"),
        ({"solver": {"method": "euler"}}, "solver.method: got 'euler'; allowed: one of 'rk4', 'dopri5'"),
        ({"solver": 5}, "solver: got 5; allowed: a table with the keys rtol, method"),
        ({"label": [1]}, "label: got [1]; allowed: an integer or a string"),
        ({"flag": "maybe"}, "flag: got 'maybe'; allowed: true or false"),
        ({"speed": 3}, "speed: got 3; allowed: one of the keys controller, flag, label, mass, members, "
         "solver, stiffness"),
        ({"solver": {"rtl": 1e-3}}, "solver.rtl: got 0.001; allowed: one of the keys method, rtol"),
        # A union member's fields are named without the tag pydantic puts in the location.
        ({"controller": {"kind": "sliding_mode", "gain": 11.0}},
         "controller.gain: got 11.0; allowed: a number >= 0 and <= 10"),
        ({"controller": {"kind": "lqr"}}, "controller.kind: got 'lqr'; allowed: one of 'sliding_mode', 'pid'"),
        ({"controller": {"gain": 1.0}},
         "controller.kind: got nothing; allowed: one of 'sliding_mode', 'pid' (required)"),
    ],
)
def test_bad_field_gives_one_line_naming_field_value_and_rule(data: dict, message: str) -> None:
    with pytest.raises(ConfigError) as caught:
        Rig.from_dict(data)
    assert str(caught.value) == message


def test_missing_required_field_says_so() -> None:
    with pytest.raises(ConfigError, match=r"^length: got nothing; allowed: a number > 0 \(required\)$"):
        Required.from_dict({})


def test_error_carries_its_parts_and_is_a_value_error() -> None:
    with pytest.raises(ValueError) as caught:
        Rig.from_dict({"members": -2})
    error = caught.value
    assert isinstance(error, ConfigError)
    assert (error.field, error.value, error.allowed) == ("members", -2, "an integer >= 1")


def test_prefix_places_the_config_inside_a_larger_document() -> None:
    with pytest.raises(ConfigError, match=r"^rig\.solver\.rtol: got 0\.0;"):
        Rig.from_dict({"solver": {"rtol": 0.0}}, prefix="rig")


def test_a_validator_message_is_what_is_allowed() -> None:
    class Window(Config):
        start: float = 0.0
        stop: float = 1.0

        @pydantic.model_validator(mode="after")
        def _ordered(self) -> Window:
            if self.stop <= self.start:
                raise ValueError("stop > start")
            return self

    with pytest.raises(ConfigError, match=r"^config: got \{'start': 2\.0\}; allowed: stop > start$"):
        Window.from_dict({"start": 2.0})


def test_message_is_one_line_whatever_the_value() -> None:
    with pytest.raises(ConfigError) as caught:
        Rig.from_dict({"mass": "two\nkilograms"})
    assert "\n" not in str(caught.value)


def test_type_adapter_error_takes_the_prefix_as_field() -> None:
    annotation = Annotated[int, Field(ge=1)]
    with pytest.raises(pydantic.ValidationError) as caught:
        pydantic.TypeAdapter(annotation).validate_python(0)
    assert str(config_error(caught.value, annotation, prefix="--workers")) == (
        "--workers: got 0; allowed: an integer >= 1"
    )


def test_without_model_the_location_and_pydantic_text_are_used() -> None:
    with pytest.raises(pydantic.ValidationError) as caught:
        Rig.model_validate({"solver": {"rtol": -1.0}})
    assert str(config_error(caught.value)) == "solver.rtol: got -1.0; allowed: greater than 0"


def test_config_is_frozen_strict_about_keys_and_validates_defaults() -> None:
    rig = Rig()
    with pytest.raises(pydantic.ValidationError):
        rig.mass = 3.0  # type: ignore[misc]
    with pytest.raises(pydantic.ValidationError):
        Rig(speed=1)  # type: ignore[call-arg]
    assert rig == Rig() and hash(Solver()) == hash(Solver())

    class BadDefault(Config):
        rate: float = Field(-1.0, gt=0)

    with pytest.raises(pydantic.ValidationError):
        BadDefault()


def test_load_toml_reads_nested_tables(tmp_path: Path) -> None:
    path = tmp_path / "rig.toml"
    path.write_text('scenario = "fig4.3"\nmass = 2.5\n[solver]\nrtol = 1e-8\n', encoding="utf-8")
    data = load_toml(path)
    assert data == {"scenario": "fig4.3", "mass": 2.5, "solver": {"rtol": 1e-8}}
    assert Rig.from_dict({k: v for k, v in data.items() if k != "scenario"}).solver.rtol == 1e-8


def test_load_toml_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "absent.toml"
    with pytest.raises(ConfigError, match=r"^config file: got '.*absent\.toml'; allowed: a readable TOML file"):
        load_toml(path)


def test_load_toml_bad_syntax_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("mass = 2.0\nrtol = = 1\n", encoding="utf-8")
    with pytest.raises(ConfigError) as caught:
        load_toml(path)
    message = str(caught.value)
    assert message.startswith(f"{path} line 2: got 'rtol = = 1'; allowed: valid TOML (")
    assert "\n" not in message


def test_load_toml_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin.toml"
    path.write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    with pytest.raises(ConfigError, match="allowed: a TOML file in UTF-8"):
        load_toml(path)
