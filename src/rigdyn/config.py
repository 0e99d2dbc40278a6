"""Validated configuration: the base model of every scenario config, TOML loading, one-line errors.

Configs are pydantic models in SI units. A bad value anywhere (a TOML file, a Python call, a command
line option) becomes one :class:`~rigdyn.errors.ConfigError` whose message names the dotted field, the
value given and what is allowed::

    solver.rtol: got -1.0; allowed: a number > 0

Values keep their TOML type: ``true`` is not a number, ``1`` or ``"yes"`` is not a boolean and
``"2.5"`` is not a number. TOML has no null, so the string ``"none"`` stands for ``None`` wherever a
field (or an item of one) may be ``None``. A rule between fields (a window's start before its end)
names, of the fields it relates, the one the user set.
"""

from __future__ import annotations

import collections.abc
import enum
import re
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, Self

import annotated_types as at
import pydantic
from pydantic.fields import FieldInfo

from rigdyn.errors import ConfigError

__all__ = ["MISSING", "NONE", "Config", "FieldError", "config_error", "distinct", "distinct_names", "load_toml"]


class _Missing:
    def __repr__(self) -> str:
        return "nothing"


MISSING = _Missing()
"""The value a :class:`ConfigError` shows for a required field that was not given (``got nothing``)."""

NONE = "none"
"""How a TOML file writes ``None`` (TOML has no null) for a field that may be ``None``."""


class FieldError(ValueError):
    """Raised by a validator to name the field at fault, its value and what is allowed.

    A plain ``ValueError`` from a model validator names the whole model; this one names ``field``,
    a location relative to where the validator sits: a field name (``"window_s"``) or a path
    (``("windows_s", 1)``) for a model validator, an item index path (``(1,)``) or ``()`` for a
    field validator.

    Parameters
    ----------
    field : str or tuple of str and int
        Location of the bad value below the validated model or field.
    value : object
        The value at fault.
    allowed : str
        What would have been accepted.
    """

    def __init__(self, field: str | tuple[str | int, ...], value: object, allowed: str):
        self.path: tuple[str | int, ...] = (field,) if isinstance(field, str) else tuple(field)
        self.value, self.allowed = value, allowed
        super().__init__(allowed)


class Config(pydantic.BaseModel):
    """Base of every scenario configuration.

    Unknown keys are errors; instances are immutable (and hashable when their fields are: use tuples,
    not lists); defaults are validated too, so a bad default in a scenario is a bug found at once; and
    NaN or infinity is never a valid value: a quantity without bound is written as ``float | None``
    with ``None`` meaning unbounded (``"none"`` in TOML). Numbers, booleans and strings are not
    converted into one another. A rule between fields goes in a ``model_validator(mode="after")``
    (so that every field it reads is validated, whatever their order) and fails through
    :meth:`require`, which names the field the user set.
    """

    model_config = pydantic.ConfigDict(
        extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False
    )

    @pydantic.model_validator(mode="wrap")
    @classmethod
    def _from_mapping(cls, data: Any, handler: pydantic.ModelWrapValidatorHandler[Self]) -> Self:
        # (A model validator: pydantic allows no field validator before a union's discriminator.)
        if not isinstance(data, collections.abc.Mapping):
            return handler(data)
        given = data.given if isinstance(data, _Given) else None
        checked = dict(data)
        for key, value in data.items():
            field = _field(cls, key)
            if field is None:
                continue  # an unknown key: pydantic names it
            # pydantic's lax mode reads true as 1, 1 and "yes" as true and "2.5" as 2.5: a value of
            # the wrong TOML type is refused here instead; "none" becomes None where None is allowed.
            value = _toml_value(field.annotation, field.metadata, value, (key,))
            default = field.default
            if isinstance(value, collections.abc.Mapping) and isinstance(default, Config) and (
                    type(default) is _unwrap(field.annotation, [])[0]):
                # A partial table changes only the keys it gives: the rest keep the scenario's default
                # (IdealCase2Config's controller is case 2; [controller] m_k = 4 must not reset it).
                value = _merged(default.model_dump(exclude_unset=True, by_alias=True), value)
            checked[key] = value
        config = handler(checked)
        if given is not None:
            # The keys filled in from a default were not set by the user: rules must not name them
            # (the rules of subclasses run after this validator, so they see the keys given).
            object.__setattr__(config, "__pydantic_fields_set__", {
                name for name, info in type(config).model_fields.items() if {name, info.alias} & given})
        return config

    def require(self, condition: bool, allowed: collections.abc.Mapping[str, str]) -> None:
        """Fail a rule between fields unless ``condition`` holds, naming the field the user set.

        Parameters
        ----------
        condition : bool
            Whether the rule holds.
        allowed : Mapping[str, str]
            For each field the rule relates, what that field would have to be
            (``{"window_s": "a time < duration_s = 30.0 [s]", "duration_s": "a duration > ..."}``).
            The error names the first of them that was set explicitly, or else the first.

        Raises
        ------
        FieldError
            When ``condition`` is false (pydantic turns it into a validation error at that field).
        """
        if condition:
            return
        names = list(allowed)
        given = [name for name in names if name in self.model_fields_set]
        name = (given or names)[0]
        raise FieldError(name, getattr(self, name), allowed[name])

    def require_order(self, low: str, high: str, *, strict: bool = False, unit: str = "") -> None:
        """Require ``low <= high`` (``<`` when ``strict``) between two numeric fields, as :meth:`require`.

        Parameters
        ----------
        low, high : str
            The field names (``"step_s"``, ``"duration_s"``).
        strict : bool, optional
            Whether the two may not be equal.
        unit : str, optional
            Unit shown in the message (``"s"``).
        """
        a, b = getattr(self, low), getattr(self, high)
        below, above = ("<", ">") if strict else ("<=", ">=")
        unit = f" [{unit}]" if unit else ""
        self.require(a < b if strict else a <= b, {low: f"a number {below} {high} = {b}{unit}",
                                                   high: f"a number {above} {low} = {a}{unit}"})

    @classmethod
    def from_dict(cls, data: collections.abc.Mapping[str, Any], *, prefix: str = "") -> Self:
        """Validate a mapping (e.g. a parsed TOML table) into this config.

        Parameters
        ----------
        data : Mapping[str, Any]
            Field values; nested configs are nested mappings.
        prefix : str, optional
            Dotted name of where ``data`` sits, prepended to field names in errors.

        Returns
        -------
        Self
            The validated configuration.

        Raises
        ------
        ConfigError
            For the first bad field, in one line.
        """
        try:
            return cls.model_validate(data)
        except pydantic.ValidationError as error:
            raise config_error(error, cls, prefix=prefix) from None


    def notices(self) -> list[str]:
        """Settings that are valid but do nothing, or less than their value says (a gain beyond the limit
        that clips the command, a noise on a signal no controller uses): one sentence each, naming the
        field. ``rigdyn run`` prints them as warnings before it runs, and the summary keeps them.
        A config with such settings overrides this; the base has none."""
        return []

    def changes_from(self, reference: Config) -> list[str]:
        """Dotted names of the fields whose values differ from ``reference``'s (nested tables walked,
        a list compared whole), in field order: what a user's config changed in a scenario's setup."""
        return _changes(reference.model_dump(mode="json"), self.model_dump(mode="json"), "")


def _changes(old: Any, new: Any, prefix: str) -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        found = []
        for key in dict.fromkeys([*old, *new]):
            found += _changes(old.get(key, MISSING), new.get(key, MISSING), f"{prefix}{key}.")
        return found
    return [] if old == new else [prefix.rstrip(".")]


def distinct(values: collections.abc.Sequence[Any], what: str) -> Any:
    """``values`` unless an item repeats an earlier one; for field validators of lists whose items
    name coordinates or runs (two runs of one case would share a label).

    Parameters
    ----------
    values : sequence
        The validated list.
    what : str
        What each item is (``"a forcing amplitude p > 0"``), for the message.

    Returns
    -------
    sequence
        ``values``, unchanged.

    Raises
    ------
    FieldError
        At the first repeated item.
    """
    for i, value in enumerate(values):
        if value in values[:i]:
            first = list(values).index(value)
            raise FieldError((i,), value, f"{what}, each once (item {first} is the same)")
    return values


def distinct_names(items: collections.abc.Sequence[Any], what: str) -> Any:
    """``items`` unless one's ``name`` repeats an earlier one's; for lists of tables whose names label a
    coordinate (cases, ramps).

    Raises
    ------
    FieldError
        At the ``name`` of the first repeat, listing the names before it; ``what`` is what an item is
        (``"case"``).
    """
    names = [item.name for item in items]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise FieldError((i, "name"), name, f"a name not used by an earlier {what} ({', '.join(names[:i])})")
    return items


def _ordered_window(window: tuple[float, float]) -> tuple[float, float]:
    if not 0 <= window[0] < window[1]:
        raise FieldError((), window, "a window [start, end] with 0 <= start < end [s]")
    return window


TimeWindow = typing.Annotated[tuple[float, float], pydantic.AfterValidator(_ordered_window)]
"""A time window ``(start, end)`` [s] with ``0 <= start < end``, for a Config field."""


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file into a dictionary.

    Parameters
    ----------
    path : str or Path
        The file to read.

    Returns
    -------
    dict[str, Any]
        The parsed document (nested tables are nested dicts).

    Raises
    ------
    ConfigError
        If the file cannot be read or is not valid TOML (the message gives the line).
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as error:
        raise ConfigError("config file", str(path), f"a readable TOML file ({error.strerror})") from None
    except UnicodeDecodeError:
        raise ConfigError("config file", str(path), "a TOML file in UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        # tomllib reports "<what> (at line L, column C)"; show the offending line as the value.
        found = re.search(r"at line (\d+)", str(error))
        line = int(found.group(1)) if found else 0
        lines = text.splitlines()
        given = lines[line - 1].strip() if 0 < line <= len(lines) else text[:40]
        raise ConfigError(f"{path} line {line}", given, f"valid TOML ({error})") from None


def config_error(
    error: pydantic.ValidationError, model: object = None, *, prefix: str = ""
) -> ConfigError:
    """Turn a pydantic validation error into one :class:`ConfigError` for its first problem.

    Parameters
    ----------
    error : pydantic.ValidationError
        The error raised by validating against ``model``.
    model : type or annotation, optional
        What was validated: a :class:`pydantic.BaseModel` subclass or the type given to a
        :class:`pydantic.TypeAdapter`. With it, the message describes the field (``an integer >= 1``)
        and union tags that pydantic adds to locations are dropped; without it the location is used
        as it is and pydantic's own message says what is allowed.
    prefix : str, optional
        Name of where the validated value sits (``"solver"``, ``"--workers"``), prepended to the
        dotted field.

    Returns
    -------
    ConfigError
        ``<field>: got <value>; allowed: <what is allowed>``.
    """
    first = error.errors(include_url=False)[0]
    path, target = _resolve(model, first["loc"])
    field = _dotted(prefix, path) or "config"
    kind = first["type"]
    ctx = first.get("ctx", {})
    if kind == "extra_forbidden":
        keys = sorted(_keys(target.parent)) if target.parent is not None else []
        allowed = f"one of the keys {', '.join(keys)}" if keys else "no such key"
        return ConfigError(field, first["input"], allowed)
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        # Point at the discriminator key itself: that is what the user has to change.
        key = ctx["discriminator"].strip("'")
        tags = ", ".join(repr(t) for t in _tags(target.annotation, key)) or ctx.get("expected_tags", "?")
        value = ctx.get("tag", MISSING)
        required = " (required)" if value is MISSING else ""
        return ConfigError(f"{field}.{key}", value, f"one of {tags}{required}")
    if kind == "value_error" and isinstance(ctx.get("error"), FieldError):
        # A validator that names the field at fault, below the location pydantic reports.
        fault = ctx["error"]
        return ConfigError(_dotted(prefix, path + list(fault.path)) or "config", fault.value, fault.allowed)
    if kind == "value_error" and isinstance(ctx.get("error"), ConfigError):
        # A validator that checks a value with a domain function (table_3_3_law): its field is
        # internal, the location is the one the user wrote.
        fault = ctx["error"]
        return ConfigError(field, fault.value, fault.allowed)
    if kind in ("value_error", "assertion_error"):
        # A validator's own message is the most precise statement of the rule.
        return ConfigError(field, first["input"], str(ctx.get("error", first["msg"])))
    if kind == "missing" and path and isinstance(path[-1], int):
        # A list with too few items for a fixed-length field: name the list the user wrote.
        path, target = _resolve(model, tuple(first["loc"])[:-1])
        allowed = _describe(target.annotation, target.metadata) if target.annotation is not None else None
        return ConfigError(_dotted(prefix, path) or "config", first["input"], allowed or "a longer list")
    allowed = _describe(target.annotation, target.metadata) if target.annotation is not None else None
    if allowed is None:
        allowed = "a value" if kind == "missing" else re.sub(r"^Input should be ", "", first["msg"])
    if kind == "finite_number":
        allowed = allowed.replace("a number", "a finite number", 1)
    if kind == "missing":
        return ConfigError(field, MISSING, f"{allowed} (required)")
    return ConfigError(field, first["input"], allowed)


_SEQUENCES = (list, tuple, set, frozenset, collections.abc.Sequence)


class _Target(typing.NamedTuple):
    """What an error location points at: its annotation, constraints and enclosing model."""

    annotation: Any
    metadata: list[Any]
    parent: type[pydantic.BaseModel] | None


def _resolve(model: object, loc: tuple[str | int, ...]) -> tuple[list[str | int], _Target]:
    """Walk ``loc`` through ``model``'s annotations, dropping the tags pydantic adds inside unions."""
    path: list[str | int] = []
    annotation, metadata = _unwrap(model, [])
    parent = None
    for step, element in enumerate(loc):
        if annotation is None:  # lost track of the schema: keep the location as pydantic gives it
            path.append(element)
            continue
        origin = typing.get_origin(annotation)
        if _is_model(annotation):
            parent = annotation
            path.append(element)
            info = _field(annotation, element)
            annotation, metadata = _unwrap(info.annotation, info.metadata) if info else (None, [])
        elif origin in (typing.Union, types.UnionType):
            member = _member(annotation, element)
            if step < len(loc) - 1:  # the error lies inside one member; at the end, describe the union
                annotation, metadata = _unwrap(member, [])
        elif isinstance(element, int) and origin in _SEQUENCES:
            path.append(element)
            annotation, metadata = _unwrap(_item(annotation, element), [])
        elif origin in (dict, collections.abc.Mapping):
            path.append(element)
            annotation, metadata = _unwrap(typing.get_args(annotation)[1], [])
        elif not isinstance(element, str):
            path.append(element)
            annotation = None
        # else: a string under a scalar is a pydantic tag (e.g. "function-after[...]"): skip it.
    return path, _Target(annotation, metadata, parent)


def _unwrap(annotation: Any, metadata: list[Any]) -> tuple[Any, list[Any]]:
    """Strip ``Annotated`` and ``X | None`` (pydantic adds no location tag for those)."""
    metadata = list(metadata)
    while True:
        if typing.get_origin(annotation) is typing.Annotated:
            annotation, *extra = typing.get_args(annotation)
            metadata.extend(extra)
        elif typing.get_origin(annotation) in (typing.Union, types.UnionType):
            members = [a for a in typing.get_args(annotation) if a is not type(None)]
            if len(members) != 1:
                break
            annotation = members[0]
        else:
            break
    # Field(gt=0) inside Annotated arrives as a FieldInfo whose constraints are its own metadata.
    flat: list[Any] = []
    for item in metadata:
        flat.extend(item.metadata if isinstance(item, FieldInfo) else [item])
    return annotation, flat


def _is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, pydantic.BaseModel)


def _field(model: type[pydantic.BaseModel], key: str | int) -> FieldInfo | None:
    for name, info in model.model_fields.items():
        if key in (name, info.alias):
            return info
    return None


def _keys(model: type[pydantic.BaseModel]) -> list[str]:
    return [info.alias or name for name, info in model.model_fields.items()]


def _member(union: Any, tag: str | int) -> Any:
    """The member of ``union`` that pydantic names ``tag`` (class name or discriminator value)."""
    for member in typing.get_args(union):
        if tag in (getattr(member, "__name__", None), str(member)):
            return member
        if _is_model(member) and any(
            typing.get_origin(f.annotation) is typing.Literal and tag in typing.get_args(f.annotation)
            for f in member.model_fields.values()
        ):
            return member
    return None


def _tags(union: Any, key: str) -> list[Any]:
    """The values of discriminator ``key`` that the members of ``union`` accept."""
    tags: list[Any] = []
    for member in typing.get_args(union):
        info = _field(member, key) if _is_model(member) else None
        if info is not None and typing.get_origin(info.annotation) is typing.Literal:
            tags.extend(typing.get_args(info.annotation))
    return tags


def _item(sequence: Any, index: int) -> Any:
    args = typing.get_args(sequence)
    if typing.get_origin(sequence) is tuple and args and args[-1] is not Ellipsis:
        return args[index] if index < len(args) else None
    return args[0] if args else None


def _describe(annotation: Any, metadata: list[Any]) -> str | None:
    """Say in words what values ``annotation`` with ``metadata`` constraints accepts."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if annotation is bool:
        return "true or false"
    if annotation in (int, float):
        noun = "an integer" if annotation is int else "a number"
        bounds = _bounds(metadata)
        return f"{noun} {' and '.join(bounds)}" if bounds else noun
    if annotation is str:
        return "a string" + _lengths(metadata)
    if annotation is Path:
        return "a path"
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    if isinstance(annotation, type) and issubclass(annotation, enum.Enum):
        return "one of " + ", ".join(repr(m.value) for m in annotation)
    if _is_model(annotation):
        return "a table with the keys " + ", ".join(_keys(annotation))
    if origin in (typing.Union, types.UnionType):
        members = [a for a in args if a is not type(None)]
        # constraints given on the field (``float | None = Field(None, gt=0)``) bind its one member
        extra = metadata if len(members) == 1 else []
        parts = [_describe(*_unwrap(a, extra)) for a in members]
        if None in parts:
            return None
        return " or ".join(parts) + (f', or "{NONE}"' if type(None) in args else "")
    if origin is tuple and args and args[-1] is not Ellipsis:
        inner = [_describe(*_unwrap_annotated(a, [])) or "a value" for a in args]
        if len(set(inner)) == 1:
            return f"a list of {len(args)} items, each {inner[0]}"
        return f"a list of {len(args)} items: " + "; ".join(inner)
    if origin in _SEQUENCES:
        items = [a for a in args if a is not Ellipsis]
        inner = _describe(*_unwrap(items[0], [])) if len(items) == 1 else None
        return "a list" + _lengths(metadata) + (f", each item {inner}" if inner else "")
    if origin in (dict, collections.abc.Mapping):
        return "a table"
    return None


def _bounds(metadata: list[Any]) -> list[str]:
    """Numeric constraints as text (``["> 0", "<= 1"]``)."""
    signs = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}
    found = []
    for item in metadata:
        for attr, sign in signs.items():
            if getattr(item, attr, None) is not None:
                found.append(f"{sign} {getattr(item, attr)}")
        if isinstance(item, at.MultipleOf):
            found.append(f"divisible by {item.multiple_of}")
    return found


def _lengths(metadata: list[Any]) -> str:
    low = next((m.min_length for m in metadata if getattr(m, "min_length", None) is not None), None)
    high = next((m.max_length for m in metadata if getattr(m, "max_length", None) is not None), None)
    if low is not None and low == high:
        return f" of length {low}"
    words = [f"at least {low}"] if low is not None else []
    words += [f"at most {high}"] if high is not None else []
    return f" of length {' and '.join(words)}" if words else ""


class _Given(dict):  # type: ignore[type-arg]
    """A nested table completed from its default, remembering the keys the user gave."""

    given: frozenset[str]


def _merged(default: collections.abc.Mapping[str, Any], table: collections.abc.Mapping[str, Any]) -> _Given:
    """``table`` over ``default`` (a dump of the fields set in a default), tables merged within."""
    out = _Given(default)
    out.given = table.given if isinstance(table, _Given) else frozenset(table)
    for key, value in out.items():
        if isinstance(value, collections.abc.Mapping) and key not in table:
            out[key] = _merged(value, {})
    for key, value in table.items():
        if isinstance(value, collections.abc.Mapping) and isinstance(out.get(key), collections.abc.Mapping):
            value = _merged(out[key], value)
        out[key] = value
    return out


def _toml_value(annotation: Any, metadata: list[Any], value: Any, path: tuple[str | int, ...]) -> Any:
    """``value`` checked against the scalar types in ``annotation`` (items of lists included).

    Raises :class:`FieldError` (``path``: the field's and item's path) for a boolean or string where a
    number is wanted and for anything but a boolean where one is wanted; returns ``value`` with
    ``"none"`` replaced by ``None`` where the annotation allows ``None`` and no string. Anything
    else (models, literals, strings) is left to pydantic.
    """
    annotation, metadata = _unwrap_annotated(annotation, metadata)
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        members = typing.get_args(annotation)
        others = [m for m in members if m is not type(None)]
        if type(None) in members and isinstance(value, str) and value == NONE and not any(
                _admits_str(m) for m in others):
            return None
        if value is None or len(others) != 1:
            return value
        try:
            return _toml_value(others[0], metadata, value, path)
        except FieldError as error:
            raise FieldError(error.path, error.value, _describe(annotation, metadata) or error.allowed) from None
    if annotation is bool:
        if not isinstance(value, bool):
            raise FieldError(path, value, "true or false")
        return value
    if annotation in (int, float):
        if isinstance(value, (bool, str, bytes)):
            raise FieldError(path, value, _describe(annotation, metadata) or "a number")
        return value
    if origin in _SEQUENCES and isinstance(value, (list, tuple)):
        items = [_toml_value(_item(annotation, i), [], v, (*path, i)) for i, v in enumerate(value)]
        return type(value)(items) if any(a is not b for a, b in zip(items, value)) else value
    return value


def _unwrap_annotated(annotation: Any, metadata: list[Any]) -> tuple[Any, list[Any]]:
    metadata = list(metadata)
    while typing.get_origin(annotation) is typing.Annotated:
        annotation, *extra = typing.get_args(annotation)
        metadata.extend(extra)
    flat: list[Any] = []
    for item in metadata:
        flat.extend(item.metadata if isinstance(item, FieldInfo) else [item])
    return annotation, flat


def _admits_str(annotation: Any) -> bool:
    annotation, _ = _unwrap_annotated(annotation, [])
    if annotation is str or annotation is Any:
        return True
    if typing.get_origin(annotation) is typing.Literal:
        return NONE in typing.get_args(annotation)
    return typing.get_origin(annotation) in (typing.Union, types.UnionType) and any(
        _admits_str(a) for a in typing.get_args(annotation))


def _dotted(prefix: str, path: list[str | int]) -> str:
    text = prefix
    for element in path:
        text += f"[{element}]" if isinstance(element, int) else (f".{element}" if text else str(element))
    return text
