"""A scenario's config as commented TOML: what ``rigdyn show`` prints, ready for ``rigdyn run``.

Every field is written with its value, preceded by a comment giving its meaning, unit and what is
allowed. The meaning is the field's description, else the comment on the line that defines it; the
unit is the bracketed unit of that text (``[s]``), else the one its name ends in (``duration_s``,
``motor_inertia_kgm2``). Nested configs become tables, tuples of them arrays of tables, ``None``
the string ``"none"``, so that the text read back by :func:`rigdyn.config.load_toml` and
``Config.from_dict`` gives the config it was written from (``tests/test_config_toml.py`` checks this
for every registered scenario).
"""

from __future__ import annotations

import functools
import inspect
import io
import json
import math
import re
import textwrap
import tokenize
from typing import Any

import pydantic

from rigdyn.config import NONE, Config, _describe, _unwrap_annotated

__all__ = ["config_toml", "unit_of"]

# Unit suffixes of the project's field names, longest first so that "_nm_per_rad" wins over "_rad".
_SUFFIX_UNITS = (
    ("_nms_per_rad", "N m s/rad"), ("_nm_per_rad", "N m/rad"), ("_n_per_m", "N/m"), ("_ns_per_m", "N s/m"),
    ("_rad_s2", "rad/s^2"), ("_rad_s", "rad/s"), ("_m_s", "m/s"), ("_kgm2", "kg m^2"), ("_kg_m", "kg m"),
    ("_per_s", "1/s"), ("_hz", "Hz"), ("_rpm", "rpm"), ("_kn", "kN"), ("_nm", "N m"), ("_kg", "kg"),
    ("_rad", "rad"), ("_deg", "deg"), ("_mm", "mm"), ("_m", "m"), ("_n", "N"), ("_s", "s"),
    ("_percent", "%"),
)
_BRACKET = re.compile(r"\[([^\]]+)\]")
_WIDTH = 100


def unit_of(name: str, meaning: str = "") -> str | None:
    """The unit of field ``name``: the first bracketed unit of ``meaning``, else its name's suffix."""
    found = _BRACKET.search(meaning)
    if found:
        return found.group(1)
    for suffix, unit in _SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit
    return None


def config_toml(config: Config, *, scenario: str | None = None, title: str = "") -> str:
    """``config`` as commented TOML; with ``scenario``, headed by ``scenario = "<id>"``.

    Parameters
    ----------
    config : Config
        The values to write (a scenario's defaults, its quick sizes, or a user's config).
    scenario : str, optional
        The scenario id, written first so that ``rigdyn run`` knows what to run.
    title : str
        One line written as the opening comment.
    """
    out: list[str] = []
    if title:
        out += _comment(title)
    if scenario is not None:
        out += _comment("Every field with its value; edit any of them and run: rigdyn run THIS.toml",
                        "Fields left out keep these values.")
        out.append(f"scenario = {json.dumps(scenario)}")
    _table(config, (), out)
    return "\n".join(out).strip("\n") + "\n"


def _table(config: Config, path: tuple[str, ...], out: list[str]) -> None:
    model = type(config)
    dumped = config.model_dump(mode="json", by_alias=True)
    nested: list[tuple[str, Any]] = []
    for name, info in model.model_fields.items():
        key = info.alias or name
        value = getattr(config, name)
        if isinstance(value, pydantic.BaseModel) or _models(value):
            nested.append((key, value))
            continue
        out.append("")
        out += _comment(_field_words(model, name, info, key))
        out.append(f"{_key(key)} = {_toml(dumped[key])}")
    for key, value in nested:
        where = ".".join(_key(k) for k in (*path, key))
        items = value if isinstance(value, tuple) else (value,)
        for item in items:
            out.append("")
            out.append(f"[[{where}]]" if isinstance(value, tuple) else f"[{where}]")
            doc = inspect.getdoc(type(item)) or ""
            if doc and doc != inspect.getdoc(Config):
                out += _comment(doc.split("\n\n")[0].replace("\n", " "))
            _table(item, (*path, key), out)


def _models(value: Any) -> bool:
    return isinstance(value, tuple) and bool(value) and all(isinstance(v, pydantic.BaseModel) for v in value)


def _field_words(model: type[Config], name: str, info: Any, key: str) -> str:
    meaning = (info.description or _source_comments(model).get(name, "")).strip()
    unit = unit_of(key, meaning)
    allowed = _describe(*_unwrap_annotated(info.annotation, info.metadata))
    parts = [meaning.rstrip(".") if meaning else key.replace("_", " ")]
    if unit and f"[{unit}]" not in meaning:
        parts[0] += f" [{unit}]"
    if allowed:
        parts.append(f"allowed: {allowed}")
    return "; ".join(parts)


@functools.cache
def _source_comments(model: type[Config]) -> dict[str, str]:
    """Field name -> the comment on the line that defines it, for ``model`` and its bases."""
    found: dict[str, str] = {}
    for cls in reversed(model.__mro__):
        if not (isinstance(cls, type) and issubclass(cls, Config)) or cls is Config:
            continue
        try:
            source = textwrap.dedent(inspect.getsource(cls))
        except (OSError, TypeError):  # defined where no source is kept (an interactive session)
            continue
        found.update(_comments_in(source, set(cls.__annotations__)))
    return found


def _comments_in(source: str, names: set[str]) -> dict[str, str]:
    found: dict[str, str] = {}
    current: str | None = None
    depth = 0
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
    except (tokenize.TokenError, SyntaxError):
        return found
    for i, token in enumerate(tokens):
        if token.type == tokenize.OP and token.string in "([{":
            depth += 1
        elif token.type == tokenize.OP and token.string in ")]}":
            depth -= 1
        elif (token.type == tokenize.NAME and depth == 0 and token.start[1] == 4 and token.string in names
              and i + 1 < len(tokens) and tokens[i + 1].string == ":"):
            current = token.string
        elif token.type == tokenize.COMMENT and current is not None and depth == 0:
            text = token.string.lstrip("#").strip()
            if text and not text.startswith(("noqa", "type:")):
                found[current] = text
            current = None
        elif token.type == tokenize.NEWLINE:
            current = None
    return found


def _comment(*paragraphs: str) -> list[str]:
    lines: list[str] = []
    for paragraph in paragraphs:
        lines += ["# " + line for line in textwrap.wrap(paragraph, _WIDTH - 2)] or ["#"]
    return lines


def _key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def _toml(value: Any) -> str:
    """A value of a ``model_dump(mode="json")`` as TOML text."""
    if value is None:
        return json.dumps(NONE)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{value!r} has no TOML form a config accepts")
        return repr(value)
    if isinstance(value, (int, str)):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_toml(v)}" for k, v in value.items()) + "}"
    raise ValueError(f"{value!r} has no TOML form")
