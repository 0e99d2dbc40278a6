"""Validated configuration: the base model of every scenario config, TOML loading, one-line errors.

Configs are pydantic models in SI units. A bad value anywhere (a TOML file, a Python call, a command
line option) becomes one :class:`~rigdyn.errors.ConfigError` whose message names the dotted field, the
value given and what is allowed::

    solver.rtol: got -1.0; allowed: a number > 0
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

__all__ = ["MISSING", "Config", "config_error", "load_toml"]


class _Missing:
    def __repr__(self) -> str:
        return "nothing"


MISSING = _Missing()
"""The value a :class:`ConfigError` shows for a required field that was not given (``got nothing``)."""


class Config(pydantic.BaseModel):
    """Base of every scenario configuration.

    Unknown keys are errors; instances are immutable (and hashable when their fields are: use tuples,
    not lists); defaults are validated too, so a bad default in a scenario is a bug found at once; and
    NaN or infinity is never a valid value: a quantity without bound is written as ``float | None``
    with ``None`` meaning unbounded.
    """

    model_config = pydantic.ConfigDict(
        extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False
    )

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
    if kind in ("value_error", "assertion_error"):
        # A validator's own message is the most precise statement of the rule.
        return ConfigError(field, first["input"], str(ctx.get("error", first["msg"])))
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
        parts = [_describe(*_unwrap(a, [])) for a in args if a is not type(None)]
        if None in parts:
            return None
        return " or ".join(parts) + (", or None" if type(None) in args else "")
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


def _dotted(prefix: str, path: list[str | int]) -> str:
    text = prefix
    for element in path:
        text += f"[{element}]" if isinstance(element, int) else (f".{element}" if text else str(element))
    return text
