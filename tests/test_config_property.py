"""Every registered scenario's config, field by field, through the path ``rigdyn run`` takes.

For each field of each scenario's ``Config`` (nested configs included, as dotted names) Hypothesis
draws

* invalid values: the wrong TOML type, out of range, NaN or infinity, a table where a value is wanted
  and a value where a table is wanted, a list of the wrong length or with one bad item, and an
  unknown key at the top and in every nested table. Each must give exactly one
  :class:`~rigdyn.errors.ConfigError` whose field is the dotted name the user wrote and whose one-line
  message names field, value and what is allowed;
* valid values, written into a TOML file next to ``scenario = "<id>"``, read back with
  :func:`~rigdyn.config.load_toml` and validated with ``Config.from_dict``, as ``rigdyn run`` does:
  the value arrives unchanged, every other field keeps the scenario's default (a partial nested
  table included) and the whole config writes and reads back equal (None written as "none"). A valid
  value that breaks a rule between fields (a window's start after its end) must be refused naming
  that field.

Rules between fields are drawn violated on purpose, each once with only one of its fields set, so
that the error must name that one. Examples are derandomised and no database is kept: the same
examples run on every machine.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pydantic
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic.fields import FieldInfo

from rigdyn.config import NONE, Config, load_toml
from rigdyn.errors import ConfigError
from rigdyn.scenarios import registry

ROOT = Path(__file__).parents[1]
PROPERTY = settings(max_examples=8, deadline=None, derandomize=True, database=None, print_blob=False,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
TOML_INT = 2**63 - 1  # TOML integers are signed 64-bit
NOT_GIVEN = object()  # check_error without a value to compare


# --- a TOML writer (the venv has no tomli_w; this covers what configs hold) --------------------

def toml_value(value: Any) -> str:
    """One TOML value: None as "none", tables inline."""
    if value is None:
        return f'"{NONE}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"no TOML for {value!r}")


def toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:  # control characters must be escaped in TOML
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else toml_string(key)


def toml_document(data: dict[str, Any], header: str = "") -> str:
    """A document: values first, then each nested table under its own ``[header]``."""
    lines = [f"{toml_key(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for key, table in ((k, v) for k, v in data.items() if isinstance(v, dict)):
        name = f"{header}.{toml_key(key)}" if header else toml_key(key)
        lines.append(f"\n[{name}]\n" + toml_document(table, name))
    return "\n".join(lines)


@pytest.fixture(scope="module")
def toml_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("configs") / "case.toml"
    path.touch()
    return path


def write(path: Path, text: str) -> None:
    # Rewritten in place: on some file systems opening with truncation costs milliseconds.
    with path.open("r+b") as file:
        file.write(text.encode("utf-8"))
        file.truncate()


def run_config(scenario_id: str, data: dict[str, Any], path: Path) -> Config:
    """What ``rigdyn run`` does with a file holding ``data``: load it, look up the scenario, validate."""
    write(path, toml_document({"scenario": scenario_id, **data}))
    loaded = load_toml(path)
    scenario = registry.get(loaded.pop("scenario"))
    return scenario.Config.from_dict(loaded)


# --- the fields of every scenario's config ------------------------------------------------------

def unwrap(annotation: Any, metadata: list[Any]) -> tuple[Any, list[Any]]:
    """Strip ``Annotated`` (keeping its constraints) from an annotation."""
    metadata = list(metadata)
    while typing.get_origin(annotation) is typing.Annotated:
        annotation, *extra = typing.get_args(annotation)
        metadata.extend(extra)
    flat = []
    for item in metadata:
        flat.extend(item.metadata if isinstance(item, FieldInfo) else [item])
    return annotation, flat


def is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, pydantic.BaseModel)


def members(annotation: Any) -> list[Any]:
    """The members of a union other than None (the annotation itself when it is no union)."""
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return [a for a in typing.get_args(annotation) if a is not type(None)]
    return [annotation]


def allows_none(annotation: Any) -> bool:
    return typing.get_origin(annotation) in (typing.Union, types.UnionType) and type(None) in typing.get_args(
        annotation)


def item_type(annotation: Any, index: int) -> Any:
    args = typing.get_args(annotation)
    if args and args[-1] is Ellipsis:
        return args[0]
    return args[index]


def model_items(annotation: Any) -> Any:
    """The model of ``tuple[Model, ...]``, else None."""
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) in (tuple, list) and args and is_model(unwrap(args[0], [])[0]):
        return unwrap(args[0], [])[0]
    return None


@dataclasses.dataclass(frozen=True)
class Field:
    """One field of a scenario's config, where it sits (``("plant", "wob_n")``) and its default."""

    scenario: str
    path: tuple[str | int, ...]
    annotation: Any
    metadata: tuple[Any, ...]
    default: Any  # the default's dumped (TOML-like) form

    @property
    def name(self) -> str:
        return dotted(self.path)


@dataclasses.dataclass(frozen=True)
class Table:
    """One table of a scenario's config (the top level is ``()``) and the keys it accepts."""

    scenario: str
    path: tuple[str | int, ...]
    keys: frozenset[str]


def dotted(path: tuple[str | int, ...]) -> str:
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else part)
    return text


def walk(scenario: str, model: pydantic.BaseModel, path: tuple[str | int, ...] = ()) -> Iterator[Field | Table]:
    """Every leaf field and every table of ``model``, nested configs and the first item of a
    tuple of configs included."""
    cls = type(model)
    yield Table(scenario, path, frozenset(info.alias or name for name, info in cls.model_fields.items()))
    for name, info in cls.model_fields.items():
        value = getattr(model, name)
        annotation, metadata = unwrap(info.annotation, info.metadata)
        inner = [m for m in members(annotation) if is_model(unwrap(m, [])[0])]
        if inner and isinstance(value, pydantic.BaseModel):
            yield Field(scenario, path + (name,), annotation, tuple(metadata), value.model_dump())
            yield from walk(scenario, value, path + (name,))
        elif model_items(annotation) is not None:
            yield Field(scenario, path + (name,), annotation, tuple(metadata), [v.model_dump() for v in value])
            if value:
                yield from walk(scenario, value[0], path + (name, 0))
        else:
            dumped = model.model_dump(include={name})[name]
            yield Field(scenario, path + (name,), annotation, tuple(metadata), dumped)


SCENARIOS = {s.id: s for s in registry.all_scenarios()}
PARTS = [part for sid, s in SCENARIOS.items() for part in walk(sid, s.Config())]
FIELDS = [p for p in PARTS if isinstance(p, Field)]
LEAVES = [f for f in FIELDS if not is_model(unwrap(members(f.annotation)[0], [])[0])
          and model_items(f.annotation) is None]
TABLES = [p for p in PARTS if isinstance(p, Table)]


def default_data(scenario: str) -> dict[str, Any]:
    return SCENARIOS[scenario].Config().model_dump()


def with_value(scenario: str, path: tuple[str | int, ...], value: Any) -> dict[str, Any]:
    """The smallest document setting ``path`` to ``value``: only the enclosing tables, except that a
    list of tables is written out whole (from the defaults)."""
    data: dict[str, Any] = {}
    node: Any = data
    defaults: Any = default_data(scenario)
    for i, part in enumerate(path[:-1]):
        defaults = defaults[part]
        if isinstance(path[i + 1], int):
            node[part] = [dict(d) for d in defaults] if isinstance(node, dict) else node[part]
        elif isinstance(node, list):
            pass  # node[part] is a table copied from the defaults
        else:
            node.setdefault(part, {})
        node = node[part]
    node[path[-1]] = value
    return data


def at_path(data: Any, path: tuple[str | int, ...]) -> Any:
    for part in path:
        data = data[part]
    return data


# --- strategies ---------------------------------------------------------------------------------

def bounds(metadata: list[Any]) -> dict[str, Any]:
    found: dict[str, Any] = {}
    for item in metadata:
        for name in ("gt", "ge", "lt", "le"):
            if getattr(item, name, None) is not None:
                found[name] = getattr(item, name)
        for name in ("min_length", "max_length"):
            if getattr(item, name, None) is not None:
                found[name] = getattr(item, name)
    return found


def valid(annotation: Any, metadata: list[Any]) -> st.SearchStrategy[Any]:
    """Values a field of this type accepts on its own (rules between fields aside)."""
    annotation, metadata = unwrap(annotation, metadata)
    if allows_none(annotation):
        (member,) = members(annotation)
        return st.one_of(st.none(), valid(member, metadata))
    origin, b = typing.get_origin(annotation), bounds(metadata)
    if annotation is bool:
        return st.booleans()
    if annotation is int:
        low = b.get("ge", b["gt"] + 1 if "gt" in b else -TOML_INT)
        high = b.get("le", b["lt"] - 1 if "lt" in b else TOML_INT)
        return st.integers(low, high)
    if annotation is float:
        low = b.get("ge", b.get("gt"))
        high = b.get("le", b.get("lt"))
        floats = st.floats(low, high, exclude_min="gt" in b, exclude_max="lt" in b, allow_nan=False,
                           allow_infinity=False)
        whole = st.integers(-10**6, 10**6).filter(lambda v: (low is None or v > low or (v == low and "ge" in b))
                                                  and (high is None or v < high or (v == high and "le" in b)))
        return st.one_of(floats, whole)
    if annotation is str:
        return st.text(min_size=b.get("min_length", 0), max_size=b.get("max_length", 12))
    if origin is typing.Literal:
        return st.sampled_from(typing.get_args(annotation))
    if origin in (tuple, list):
        args = typing.get_args(annotation)
        if args and args[-1] is Ellipsis:
            return st.lists(valid(args[0], []), min_size=b.get("min_length", 0), max_size=b.get("max_length", 4))
        return st.tuples(*(valid(a, []) for a in args)).map(list)
    raise AssertionError(f"no strategy for {annotation!r}")


def strings() -> st.SearchStrategy[str]:
    """Text, numbers written as text among it; never "none" (which TOML files use for None)."""
    return st.one_of(st.text(max_size=8), st.sampled_from(["1", "2.5", "-3", "true", "yes", "nan"])).filter(
        lambda s: s != NONE)


TABLE_VALUES = st.dictionaries(st.from_regex(r"[a-z]{1,6}", fullmatch=True), st.integers(-5, 5), min_size=1,
                               max_size=2)
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])

Bad = tuple[Any, tuple[int, ...]]  # an invalid value and, below the field, where the fault lies


def invalid(annotation: Any, metadata: list[Any], default: Any) -> st.SearchStrategy[Bad]:
    """Values a field of this type refuses, with the index path of the bad item (``()``: the value)."""
    annotation, metadata = unwrap(annotation, metadata)
    optional = allows_none(annotation)
    if optional:
        (annotation,) = members(annotation)
        annotation, metadata = unwrap(annotation, metadata)
    origin, b = typing.get_origin(annotation), bounds(metadata)
    whole: list[st.SearchStrategy[Any]] = [TABLE_VALUES]  # a table where a value is wanted
    if annotation is bool:
        whole += [st.integers(-3, 3), st.floats(allow_nan=False), strings(), st.lists(st.booleans(), max_size=2)]
    elif annotation in (int, float):
        whole += [st.booleans(), strings(), NON_FINITE, st.lists(st.integers(0, 3), max_size=2)]
        if annotation is int:
            whole.append(st.floats(-1e6, 1e6).filter(lambda v: v != int(v)))
        if "gt" in b:
            whole.append(st.floats(max_value=b["gt"], allow_nan=False, allow_infinity=False))
        if "ge" in b:
            whole.append(st.floats(max_value=b["ge"], exclude_max=True, allow_nan=False, allow_infinity=False))
        if "lt" in b:
            whole.append(st.floats(min_value=b["lt"], allow_nan=False, allow_infinity=False))
        if "le" in b:
            whole.append(st.floats(min_value=b["le"], exclude_min=True, allow_nan=False, allow_infinity=False))
        if annotation is int:  # out of range as integers too
            if "ge" in b:
                whole.append(st.integers(max_value=b["ge"] - 1, min_value=-TOML_INT))
            if "le" in b:
                whole.append(st.integers(min_value=b["le"] + 1, max_value=TOML_INT))
    elif annotation is str:
        whole += [st.integers(), st.floats(allow_nan=False), st.booleans(), st.lists(st.text(max_size=3), max_size=2)]
    elif origin is typing.Literal:
        options = typing.get_args(annotation)
        whole += [strings().filter(lambda s: s not in options), st.integers(), st.booleans(),
                  st.lists(st.sampled_from(options), max_size=2)]
    elif origin in (tuple, list):
        args = typing.get_args(annotation)
        variadic = bool(args) and args[-1] is Ellipsis
        whole += [st.integers(), st.floats(allow_nan=False), st.booleans(), strings()]
        if not variadic:  # the wrong number of items
            whole.append(st.integers(0, len(args) + 2).filter(lambda n: n != len(args)).flatmap(
                lambda n: st.tuples(*(valid(args[i % len(args)], []) for i in range(n))).map(list)))
        elif "min_length" in b and b["min_length"] > 0:
            whole.append(st.lists(valid(args[0], []), max_size=b["min_length"] - 1))
        faulty = bad_item(annotation, default)
        return st.one_of(st.one_of(whole).map(lambda v: (v, ())), faulty)
    else:
        raise AssertionError(f"no strategy for {annotation!r}")
    return st.one_of(whole).map(lambda v: (v, ()))


def bad_item(annotation: Any, default: Any) -> st.SearchStrategy[Bad]:
    """A list (the default's items, or one valid item) with one item replaced by an invalid one."""
    base = list(default) if isinstance(default, (list, tuple)) and default else None
    start = st.just(base) if base is not None else st.tuples(valid(item_type(annotation, 0), [])).map(list)

    def replace(items: list[Any]) -> st.SearchStrategy[Bad]:
        def put(i: int) -> st.SearchStrategy[Bad]:
            inner = invalid(item_type(annotation, i), [], items[i])
            return inner.map(lambda bad: (items[:i] + [bad[0]] + items[i + 1:], (i,) + bad[1]))
        return st.integers(0, len(items) - 1).flatmap(put)

    return start.flatmap(replace)


def not_a_table(annotation: Any) -> st.SearchStrategy[Any]:
    """What a nested config (or a list of them) refuses: a value, or a list where a table is wanted."""
    values = [st.integers(), st.floats(allow_nan=False), st.booleans(), strings()]
    if model_items(annotation) is not None:
        return st.one_of(*values, TABLE_VALUES)
    return st.one_of(*values, st.lists(st.integers(), max_size=2))


def same(a: Any, b: Any) -> bool:
    """Equal as config values: lists as tuples, NaN equal to NaN, 2 equal to 2.0."""
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    return type(a) is type(b) and a == b or (isinstance(a, (int, float)) and isinstance(b, (int, float))
                                             and a == b)


def as_written(value: Any) -> Any:
    """``value`` as the TOML file holds it (None as "none")."""
    if value is None:
        return NONE
    if isinstance(value, (list, tuple)):
        return [as_written(v) for v in value]
    if isinstance(value, dict):
        return {k: as_written(v) for k, v in value.items()}
    return value


def check_error(error: ConfigError, field: str, value: Any = NOT_GIVEN) -> None:
    """One line naming ``field``, the value (``value`` when given) and a non-empty rule."""
    message = str(error)
    assert "\n" not in message, message
    assert error.field == field, f"named {error.field!r}, expected {field!r}: {message}"
    assert isinstance(error.allowed, str) and error.allowed.strip(), message
    assert message == f"{error.field}: got {error.value!r}; allowed: {error.allowed}", message
    if value is not NOT_GIVEN:
        # (None and "none" alike: an item may be reported before or after "none" is read as None)
        assert same(as_written(error.value), as_written(value)), (
            f"reported value {error.value!r}, given {value!r}: {message}")


def check_round_trip(config: Config, scenario: str, path: Path) -> None:
    again = run_config(scenario, config.model_dump(), path)
    assert again == config


# --- the properties -----------------------------------------------------------------------------

def distinct(parts: list[Any], key: Callable[[Any], Any]) -> list[Any]:
    """One of each kind: scenarios that share a config class share most of their fields."""
    seen: dict[Any, Any] = {}
    for part in parts:
        seen.setdefault(key(part), part)
    return list(seen.values())


# A field is tested once per path, type and default (the five sliding-mode figures share a plant).
DISTINCT_LEAVES = distinct(LEAVES, lambda f: (f.path, repr(f.annotation), f.metadata, repr(f.default)))
DISTINCT_TABLES = distinct(TABLES, lambda t: (t.path, t.keys))


def field_id(field: Field) -> str:
    return f"{field.scenario}:{field.name}"


def expected_after(scenario: str, path: tuple[str | int, ...], value: Any) -> dict[str, Any]:
    """The scenario's defaults with one value changed: what a one-field document must give."""
    data = default_data(scenario)
    node = data
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    return data


@pytest.mark.parametrize("field", DISTINCT_LEAVES, ids=field_id)
@PROPERTY
@given(data=st.data())
def test_each_field_refuses_bad_values_and_round_trips_good_ones(field: Field, data: st.DataObject,
                                                                toml_file: Path) -> None:
    # invalid on its own: exactly one error, at the dotted field (or the item) the user wrote
    value, below = data.draw(invalid(field.annotation, list(field.metadata), field.default), label="bad")
    with pytest.raises(ConfigError) as caught:
        run_config(field.scenario, with_value(field.scenario, field.path, value), toml_file)
    check_error(caught.value, dotted(field.path + below), at_path(value, below))

    # valid on its own: it arrives unchanged, every other field keeps the scenario's default, and the
    # whole config writes and reads back equal; or a rule between fields refuses it, naming this field
    value = data.draw(valid(field.annotation, list(field.metadata)), label="good")
    try:
        config = run_config(field.scenario, with_value(field.scenario, field.path, value), toml_file)
    except ConfigError as error:
        # the field set or an item of it; inside a list of tables, what the user wrote out is the list
        lists = [dotted(field.path[:k]) for k in range(1, len(field.path)) if isinstance(field.path[k], int)]
        written = lists[0] if lists else field.name
        assert error.field == written or error.field.startswith((written + "[", written + ".")), (
            f"named {error.field!r}, not the field set ({field.name}): {error}")
        check_error(error, error.field)
        return
    assert same(config.model_dump(), expected_after(field.scenario, field.path, value))
    check_round_trip(config, field.scenario, toml_file)


TABLE_FIELDS = [f for f in FIELDS if f not in LEAVES]


@pytest.mark.parametrize("field", TABLE_FIELDS, ids=field_id)
@PROPERTY
@given(data=st.data())
def test_a_value_where_a_table_is_wanted_names_the_table(field: Field, data: st.DataObject,
                                                         toml_file: Path) -> None:
    value = data.draw(not_a_table(field.annotation), label="value")
    with pytest.raises(ConfigError) as caught:
        run_config(field.scenario, with_value(field.scenario, field.path, value), toml_file)
    check_error(caught.value, field.name, value)


KEYS = st.from_regex(r"[a-z][a-z0-9_]{0,10}", fullmatch=True)


@pytest.mark.parametrize("table", DISTINCT_TABLES, ids=lambda t: f"{t.scenario}:{dotted(t.path) or '<top>'}")
@PROPERTY
@given(data=st.data())
def test_an_unknown_key_is_named_with_the_keys_allowed(table: Table, data: st.DataObject, toml_file: Path) -> None:
    key = data.draw(KEYS.filter(lambda k: k not in table.keys and k != "scenario"), label="key")
    value = data.draw(st.one_of(st.integers(-9, 9), st.text(max_size=4), st.booleans()), label="value")
    document = with_value(table.scenario, table.path + (key,), value) if table.path else {key: value}
    with pytest.raises(ConfigError) as caught:
        run_config(table.scenario, document, toml_file)
    check_error(caught.value, dotted(table.path + (key,)), value)
    assert all(k in caught.value.allowed for k in table.keys), caught.value.allowed


# --- rules between fields ------------------------------------------------------------------------

def floats(low: float, high: float, **bounds: bool) -> st.SearchStrategy[float]:
    return st.floats(low, high, allow_nan=False, allow_infinity=False, **bounds)


def ordered(low: float, high: float) -> st.SearchStrategy[list[float]]:
    """[a, b] with low <= a < b <= high."""
    return st.tuples(floats(low, high), floats(low, high)).filter(lambda ab: ab[0] != ab[1]).map(sorted)


def with_repeat(options: list[Any]) -> st.SearchStrategy[tuple[list[Any], int]]:
    """A list of distinct options with one of them repeated, and the index of the repeat."""
    def build(pair: tuple[list[Any], int]) -> tuple[list[Any], int]:
        items, j = pair
        return items + [items[j % len(items)]], len(items)
    return st.tuples(st.lists(st.sampled_from(options), min_size=1, max_size=3, unique=True), st.integers(0, 5)).map(
        build)


def _rows_3_3() -> list[float]:
    from rigdyn.drillstring.presets import TABLE_3_3, load_table
    return [float(w) for w in load_table(TABLE_3_3)["wob_kn"]]


NOT_A_ROW = floats(0.01, 20.0).filter(lambda v: all(abs(v - r) > 1e-6 for r in _rows_3_3()))
NOT_WHOLE_MS = floats(0.0011, 2.0).filter(lambda v: abs(round(v / 1e-3) * 1e-3 - v) > 1e-8)


def at(field: str) -> Callable[[Any], tuple[Any, str]]:
    return lambda value: (value, field)


# (scenario, where the user writes, values that break a rule with the other fields at their defaults
# mapped to (value, the field the error must name)). Each sets one field only: that field is named.
RULES: list[tuple[str, tuple[str | int, ...], st.SearchStrategy[tuple[Any, str]]]] = [
    # SweepSettings read max_period in a field validator of sampling_periods, declared before it
    ("table5.3", ("sweep", "sampling_periods"), st.integers(2, 47).map(at("sweep.sampling_periods"))),
    ("table5.3", ("sweep", "max_period"), st.integers(51, 10**6).map(at("sweep.max_period"))),
    ("rotor.linear", ("sweep", "sampling_periods"), st.integers(2, 47).map(at("sweep.sampling_periods"))),
    ("fig5.14", ("omega_min",), floats(86.0, 1e4).map(at("omega_min"))),
    ("fig5.14", ("omega_max",), floats(0.0, 79.0, exclude_min=True).map(at("omega_max"))),
    ("fig5.14", ("omega_step",), floats(7.0, 1e3, exclude_min=True).map(at("omega_step"))),
    ("rotor.linear", ("grazing_window",), ordered(-50.0, 50.0).map(lambda w: (w[::-1], "grazing_window"))),
    ("rotor.linear", ("grazing_window",), ordered(-1e4, -81.1).map(at("grazing_window"))),
    # a Table 3.3 row that does not exist failed at run time (table_3_3_law)
    ("fig4.3", ("wob_row_kn",), NOT_A_ROW.map(at("wob_row_kn"))),
    ("fig4.8", ("plant", "friction_row_kn"), NOT_A_ROW.map(at("plant.friction_row_kn"))),
    ("fig4.21", ("plant", "friction_row_kn"), NOT_A_ROW.map(at("plant.friction_row_kn"))),
    # windows: start after end, or past the end of the run
    ("fig4.3", ("window_start_s",), floats(200.0, 1e6).map(at("window_start_s"))),
    ("fig4.3", ("duration_s",), floats(0.0, 100.0, exclude_min=True).map(at("duration_s"))),
    ("fig4.3", ("save_step_s",), floats(200.0, 1e6, exclude_min=True).map(at("save_step_s"))),
    ("fig4.8", ("zoom_s",), ordered(0.0, 150.0).map(lambda w: (w[::-1], "zoom_s"))),
    ("fig4.8", ("zoom_s",), ordered(200.0, 1e4).map(lambda w: ([w[0] - 100.0, w[1]], "zoom_s"))),
    ("fig4.8", ("calibration_inertias_kgm2",), ordered(0.5, 2.0).map(lambda w: (w[::-1], "calibration_inertias_kgm2"))),
    ("fig4.11", ("windows_s",), floats(90.0, 1e4).map(lambda on: ([[on, None]], "windows_s"))),
    ("fig4.11", ("windows_s",), ordered(0.0, 80.0).map(lambda w: ([w[::-1]], "windows_s[0]"))),
    ("fig4.21", ("windows_s",), ordered(0.0, 200.0).map(lambda w: ([[w[0], None], [w[1], None]], "windows_s[0]"))),
    ("fig4.21", ("windows_s",), ordered(10.0, 200.0).map(lambda w: ([[w[0], w[1]], [w[0] - 5.0, None]],
                                                                     "windows_s[1]"))),
    ("fig4.21", ("windows_s",), st.integers(5, 9).map(lambda n: ([[10.0 * i, 10.0 * i + 5] for i in range(n)],
                                                                 "windows_s"))),
    ("fig4.11", ("measure_last_s",), floats(90.0, 1e4).map(at("measure_last_s"))),
    ("fig4.18", ("actuator", "ceiling_nm"), floats(-1e3, 22.62).map(at("actuator.ceiling_nm"))),
    ("table4.3", ("uncontrolled_window_s",), ordered(0.0, 1e4).filter(lambda w: w[1] > 200.0).map(
        at("uncontrolled_window_s"))),
    ("table4.3", ("uncontrolled_window_s",), ordered(0.0, 200.0).map(lambda w: (w[::-1], "uncontrolled_window_s"))),
    ("table4.3", ("switch_on_s",), floats(200.0, 1e4).map(at("switch_on_s"))),
    ("table4.3", ("cases",), with_repeat(list("abcdef")).map(lambda c: (c[0], f"cases[{c[1]}]"))),
    ("drill_control_comparison", ("switch_on_s",), floats(120.0, 1e4).map(at("switch_on_s"))),
    ("drill_control_comparison", ("measure_last_s",), floats(110.0, 1e4).map(at("measure_last_s"))),
    ("drill_control_comparison", ("duration_s",), floats(1.0, 60.0).map(at("duration_s"))),
    # tables and records that failed at run time
    ("table4.1", ("table",), st.sampled_from(["table_4_2_motor_inertia_damping", "table_3_3_torque_law_pdc_3_875in_"
                                              "sandstone", "no_such_table", "../table_4_1"]).map(at("table"))),
    ("table4.2", ("table",), st.sampled_from(["table_4_1_motor_torque_pairs", "missing"]).map(at("table"))),
    ("table4.2", ("synthetic_step_s",), floats(0.36, 1e3).map(at("synthetic_step_s"))),
    ("table4.2", ("linear_part_s",), floats(12.0, 1e3).map(at("linear_part_s"))),
    ("driven_pendulum", ("step_s",), floats(20.0, 1e4, exclude_min=True).map(at("step_s"))),
    ("example.rotation_map", ("point", "window_s"), floats(100.0, 1e4, exclude_min=True).map(at("point.window_s"))),
    ("example.rotation_map", ("point", "step_s"), floats(20.0, 1e4, exclude_min=True).map(at("point.step_s"))),
    ("example.rotation_map", ("point", "theta0_rad"), ordered(-5.0, 5.0).map(lambda w: (w[::-1], "point.theta0_rad"))),
    ("example.rotation_map", ("amplitude_rad_s2",), ordered(0.0, 5.0).map(lambda w: (w[::-1], "amplitude_rad_s2"))),
    ("example.rotation_map", ("frequency_rad_s",), ordered(0.1, 5.0).map(lambda w: (w[::-1], "frequency_rad_s"))),
    ("fig6.3", ("record",), st.integers(150, 10**4).map(at("record"))),
    ("fig6.3", ("periods",), st.integers(8, 16).map(at("periods"))),
    ("fig6.3", ("p_values",), with_repeat([0.01, 0.1, 0.2, 0.5]).map(lambda c: (c[0], f"p_values[{c[1]}]"))),
    ("pendulum_initiation", ("window_s",), floats(30.0, 1e4).map(at("window_s"))),
    ("pendulum_initiation", ("save_interval_s",), NOT_WHOLE_MS.map(at("save_interval_s"))),
    ("fig6.4", ("controllers",), with_repeat(["none", "tdf", "bang_bang"]).map(
        lambda c: (c[0], f"controllers[{c[1]}]"))),
    ("fig6.9", ("save_interval_s",), NOT_WHOLE_MS.map(at("save_interval_s"))),
    ("fig6.9", ("ramps",), st.just(([{"name": "slow"}, {"name": "slow", "hold_s": 1.0}], "ramps[1].name"))),
    ("fig6.10", ("save_interval_s",), NOT_WHOLE_MS.map(at("save_interval_s"))),
    ("fig6.10", ("noise_on",), with_repeat(["control", "excitation"]).map(lambda c: (c[0], f"noise_on[{c[1]}]"))),
    ("fig6.16", ("step_s",), floats(100.0, 1e4, exclude_min=True).map(at("step_s"))),
    ("fig6.21", ("example",), st.integers(24, 10**6).map(at("example"))),
    ("fig6.21", ("step_s",), floats(100.0, 1e4, exclude_min=True).map(at("step_s"))),
    # the Fig. 6.23 jobs rebuilt each case's wave at run time: this reading cannot scale it
    ("fig6.23", ("amplitude_rule",), st.just(("midpoint", "amplitude_rule"))),
    ("fig6.23", ("step_s",), floats(100.0, 1e4, exclude_min=True).map(at("step_s"))),
    ("fig6.23", ("cases",), with_repeat(list("abcdef")).map(lambda c: (c[0], f"cases[{c[1]}]"))),
    ("fig6.11", ("omega_min_rad_s",), floats(1000.0, 1e6).map(at("omega_min_rad_s"))),
    ("fig6.12", ("step_s",), floats(100.0, 1e4, exclude_min=True).map(at("step_s"))),
    ("fig6.13", ("sample_interval_s",), floats(100.0, 1e4, exclude_min=True).map(at("sample_interval_s"))),
    ("fig6.15", ("rig_step_s",), floats(100.0, 1e4, exclude_min=True).map(at("rig_step_s"))),
]


@pytest.mark.parametrize(("scenario", "path", "values"), RULES,
                         ids=[f"{sid}:{dotted(path)}:{i}" for i, (sid, path, _) in enumerate(RULES)])
@PROPERTY
@given(data=st.data())
def test_a_rule_between_fields_names_the_field_set(scenario: str, path: tuple[str | int, ...],
                                                   values: st.SearchStrategy[tuple[Any, str]], data: st.DataObject,
                                                   toml_file: Path) -> None:
    value, field = data.draw(values, label="value")
    with pytest.raises(ConfigError) as caught:
        run_config(scenario, with_value(scenario, path, value), toml_file)
    check_error(caught.value, field)


def test_a_partial_table_keeps_the_scenarios_other_values(toml_file: Path) -> None:
    # Fig. 4.12 is case 2 (w_d = 5 rad/s); the ideal figures have no actuator delay or floor
    config = run_config("fig4.12", {"controller": {"m_k": 4.0}, "actuator": {"ceiling_nm": 90.0}}, toml_file)
    assert (config.controller.target_speed_rad_s, config.controller.m_k) == (5.0, 4.0)
    assert (config.actuator.delay_s, config.actuator.floor_nm, config.actuator.ceiling_nm) == (0.0, None, 90.0)
    assert run_config("rotor.linear", {"sweep": {"max_period": 12}}, toml_file).sweep.lyapunov_periods == 0
    with pytest.raises(ConfigError) as caught:  # the rule names what the user set, not what the default filled in
        run_config("fig4.11", {"actuator": {"floor_nm": 95.0, "ceiling_nm": 90.0}}, toml_file)
    check_error(caught.value, "actuator.ceiling_nm", 90.0)


def test_none_is_written_as_the_string_none(toml_file: Path) -> None:
    config = run_config("fig4.18", {"actuator": {"floor_nm": NONE}, "windows_s": [[30.0, NONE]]}, toml_file)
    assert config.actuator.floor_nm is None and config.windows_s == ((30.0, None),)
    with pytest.raises(ConfigError) as caught:
        run_config("fig4.18", {"actuator": {"delay_s": NONE}}, toml_file)
    check_error(caught.value, "actuator.delay_s", NONE)


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_defaults_and_quick_config_round_trip(scenario: str, toml_file: Path) -> None:
    for config in (SCENARIOS[scenario].Config(), SCENARIOS[scenario].quick_config()):
        assert run_config(scenario, config.model_dump(), toml_file) == config
        assert type(config).model_validate_json(config.model_dump_json()) == config  # as metrics read it


def test_example_configs_load() -> None:
    for path in sorted((ROOT / "examples" / "configs").glob("*.toml")):
        data = load_toml(path)
        registry.get(data.pop("scenario")).Config.from_dict(data)


def test_every_scenario_and_field_is_covered() -> None:
    assert len(SCENARIOS) >= 30 and {f.scenario for f in LEAVES} == set(SCENARIOS)
    assert {(f.path, repr(f.annotation), f.metadata, repr(f.default)) for f in LEAVES} == {
        (f.path, repr(f.annotation), f.metadata, repr(f.default)) for f in DISTINCT_LEAVES}
    nested = [f for f in LEAVES if len(f.path) > 1]
    assert nested and any(isinstance(p, int) for f in nested for p in f.path)
