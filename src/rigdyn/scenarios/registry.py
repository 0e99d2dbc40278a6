"""The map from scenario ids ("fig4.3") to scenarios.

Each module (or subpackage) of :mod:`rigdyn.scenarios` other than ``base``, ``registry`` and names
starting with ``_`` is imported on first use and registers its scenarios, so adding a scenario is
adding one module::

    @register
    class BitSpeedSpectrum:
        id = "fig4.3"
        ...
"""

from __future__ import annotations

import importlib
import pkgutil
import re
from typing import TYPE_CHECKING, TypeVar

import rigdyn.scenarios
from rigdyn.errors import ConfigError
from rigdyn.scenarios._index import SCENARIOS as INDEX

if TYPE_CHECKING:  # imported where used: listing the scenarios must not import pydantic and numpy
    from rigdyn.scenarios.base import Scenario

__all__ = ["all_scenarios", "get", "listing", "register", "unregister"]

_SKIP = {"base", "registry"}
_SCENARIOS: dict[str, Scenario] = {}
_discovered = False
_MODULES = {id_: module for id_, module, _ in INDEX}

T = TypeVar("T")


def register(scenario: T) -> T:
    """Add a scenario to the registry; usable as a class decorator or as a call.

    Parameters
    ----------
    scenario : class or object
        A scenario object, or a class whose instance (made with no arguments) is one.

    Returns
    -------
    class or object
        ``scenario`` unchanged, so that a decorated class stays a class.

    Raises
    ------
    TypeError
        If it lacks part of the :class:`~rigdyn.scenarios.base.Scenario` protocol.
    ValueError
        If another scenario already has its id.
    """
    from rigdyn.config import Config
    from rigdyn.scenarios.base import Scenario

    instance = scenario() if isinstance(scenario, type) else scenario
    if not isinstance(instance, Scenario):
        needed = ["id", "title", "Config", "quick_config", "run", "metrics", "plot"]
        lacking = [name for name in needed if not hasattr(instance, name)]
        raise TypeError(f"{scenario!r} is not a scenario: it lacks {', '.join(lacking)}")
    if not isinstance(instance.id, str) or not instance.id:
        raise TypeError(f"{scenario!r}: id must be a non-empty string")
    if not (isinstance(instance.Config, type) and issubclass(instance.Config, Config)):
        raise TypeError(f"{instance.id}: Config must subclass rigdyn.config.Config")
    if instance.id in _SCENARIOS:
        raise ValueError(f"scenario id {instance.id!r} is registered twice")
    _SCENARIOS[instance.id] = instance
    return scenario


def unregister(id: str) -> None:
    """Remove a scenario from the registry (for notebooks and tests that redefine one).

    Parameters
    ----------
    id : str
        The scenario's id.

    Raises
    ------
    ConfigError
        If no scenario has that id.
    """
    get(id)
    del _SCENARIOS[id]


def get(id: str) -> Scenario:
    """Return the scenario with the given id.

    Parameters
    ----------
    id : str
        The scenario's id (``"fig4.3"``).

    Returns
    -------
    Scenario
        The registered scenario.

    Raises
    ------
    ConfigError
        Listing the known ids when ``id`` is not one of them.
    """
    if id not in _SCENARIOS and not _discovered and id in _MODULES:
        _import(_MODULES[id])  # that rig alone: the others stay unimported
    if id not in _SCENARIOS:
        _discover()
    if id not in _SCENARIOS:
        raise ConfigError("scenario", id, "one of " + (", ".join(s.id for s in all_scenarios()) or "(none registered)"))
    return _SCENARIOS[id]


def all_scenarios() -> list[Scenario]:
    """Return every registered scenario: the packaged ones in thesis order, then any others in
    registration order.

    Returns
    -------
    list[Scenario]
        The scenarios.
    """
    _discover()
    order = {id_: i for i, (id_, _, _) in enumerate(INDEX)}
    return sorted(_SCENARIOS.values(), key=lambda s: order.get(s.id, len(order)))


def listing() -> list[tuple[str, str]]:
    """(id, title) of every scenario, as :func:`all_scenarios` orders them, without importing a rig
    module that is not imported yet (the packaged scenarios are read from the index)."""
    if _discovered:
        return [(s.id, s.title) for s in all_scenarios()]
    packaged = [(id_, title) for id_, _, title in INDEX]
    known = {id_ for id_, _ in packaged}
    return packaged + [(s.id, s.title) for s in _SCENARIOS.values() if s.id not in known]


def _discover() -> None:
    """Import the scenario modules once; each registers its scenarios at import."""
    global _discovered
    if _discovered:
        return
    _discovered = True  # set first: a scenario module that calls get() must not recurse
    names = [m.name for m in pkgutil.iter_modules(rigdyn.scenarios.__path__)]
    try:
        for name in sorted(names, key=_natural):
            if name not in _SKIP and not name.startswith("_"):
                _import(name)
    except BaseException:
        _discovered = False  # a broken module is reported again on the next call, not hidden
        raise


def _import(module: str) -> None:
    importlib.import_module(f"{rigdyn.scenarios.__name__}.{module}")


def _natural(name: str) -> list[int | str]:
    """Sort key that orders embedded numbers by value."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]
