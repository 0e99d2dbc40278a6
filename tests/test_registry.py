"""The scenario protocol (Quantity, provenance, Dataset checks) and the registry with its discovery."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import matplotlib.figure
import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

import rigdyn
import rigdyn.scenarios
from rigdyn.config import Config
from rigdyn.errors import ConfigError
from rigdyn.scenarios import base, registry
from rigdyn.scenarios.base import Quantity, check_dataset, provenance


class Empty(Config):
    size: int = 3


class Stub:
    """The smallest scenario: the registry only needs the protocol's attributes."""

    title = "a stub"
    Config = Empty

    def __init__(self, id_: str = "stub.a"):
        self.id = id_

    def quick_config(self) -> Empty:
        return Empty(size=1)

    def run(self, config: Empty, *, workers: int) -> xr.Dataset:
        return xr.Dataset(attrs=provenance(config))

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        return {}

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        return matplotlib.figure.Figure()


@pytest.fixture
def empty_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    """A registry holding nothing and searching no modules; the real one is restored afterwards."""
    monkeypatch.setattr(registry, "_SCENARIOS", {})
    monkeypatch.setattr(registry, "_discovered", True)


@pytest.mark.usefixtures("empty_registry")
def test_register_as_call_and_as_class_decorator() -> None:
    stub = Stub("stub.b")
    assert registry.register(stub) is stub

    @registry.register
    class Decorated(Stub):
        def __init__(self) -> None:
            super().__init__("stub.c")

    assert isinstance(Decorated, type)  # the decorator gives the class back
    assert registry.get("stub.b") is stub
    assert isinstance(registry.get("stub.c"), Decorated)
    assert [s.id for s in registry.all_scenarios()] == ["stub.b", "stub.c"]


@pytest.mark.usefixtures("empty_registry")
def test_all_scenarios_keeps_registration_order() -> None:
    for id_ in ("z", "a", "m"):
        registry.register(Stub(id_))
    assert [s.id for s in registry.all_scenarios()] == ["z", "a", "m"]


@pytest.mark.usefixtures("empty_registry")
def test_unknown_id_lists_the_known_ones() -> None:
    registry.register(Stub("fig4.3"))
    registry.register(Stub("fig4.8"))
    with pytest.raises(ConfigError) as caught:
        registry.get("fig9.9")
    assert str(caught.value) == "scenario: got 'fig9.9'; allowed: one of fig4.3, fig4.8"


@pytest.mark.usefixtures("empty_registry")
def test_duplicate_id_and_non_scenarios_are_refused() -> None:
    registry.register(Stub("dup"))
    with pytest.raises(ValueError, match="registered twice"):
        registry.register(Stub("dup"))
    with pytest.raises(TypeError, match="lacks .*run"):
        registry.register(object())

    class NotAConfig(Stub):
        Config = dict  # type: ignore[assignment]

    with pytest.raises(TypeError, match="Config must subclass"):
        registry.register(NotAConfig("other"))


@pytest.mark.usefixtures("empty_registry")
def test_unregister_removes() -> None:
    registry.register(Stub("gone"))
    registry.unregister("gone")
    assert registry.all_scenarios() == []
    with pytest.raises(ConfigError):
        registry.unregister("gone")


MODULE = """
from rigdyn.scenarios.registry import register
from test_registry import Stub
register(Stub({id!r}))
"""


def test_discovery_imports_each_module_in_natural_order(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name, id_ in (("fig10_1", "fig10.1"), ("fig4_3", "fig4.3"), ("fig4_10", "fig4.10")):
        (tmp_path / f"{name}.py").write_text(MODULE.format(id=id_), encoding="utf-8")
    (tmp_path / "_helpers.py").write_text("raise AssertionError('private modules are not scenarios')\n")
    monkeypatch.setattr(rigdyn.scenarios, "__path__", [str(tmp_path)])
    monkeypatch.setattr(registry, "_SCENARIOS", {})
    monkeypatch.setattr(registry, "_discovered", False)
    monkeypatch.setitem(sys.modules, "test_registry", sys.modules[__name__])
    try:
        assert [s.id for s in registry.all_scenarios()] == ["fig4.3", "fig4.10", "fig10.1"]
        assert registry.get("fig4.10").id == "fig4.10"
    finally:
        for name in ("fig10_1", "fig4_3", "fig4_10"):
            sys.modules.pop(f"rigdyn.scenarios.{name}", None)


def test_discovery_skips_base_and_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    imported: list[str] = []
    monkeypatch.setattr(registry.importlib, "import_module", imported.append)
    monkeypatch.setattr(registry, "_SCENARIOS", {})
    monkeypatch.setattr(registry, "_discovered", False)
    registry.all_scenarios()
    assert "rigdyn.scenarios.base" not in imported and "rigdyn.scenarios.registry" not in imported


P = {"basis": "predicted", "tolerance_reason": "printed to 3 decimals"}


def test_quantity_decides_ok_from_thesis_and_tolerance() -> None:
    q = Quantity(thesis=0.545, reproduced=np.float64(0.546), unit="Hz", tolerance=0.02, **P)
    assert q.ok is True and type(q.reproduced) is float
    assert Quantity(thesis=1.0, reproduced=1.5, unit="m", tolerance=0.1, **P).ok is False
    assert Quantity(thesis=1.0, reproduced=math.nan, unit="m", tolerance=0.1, **P).ok is False
    with pytest.raises(ValueError, match="^ok: got True"):
        Quantity(thesis=1.0, reproduced=1.5, unit="m", tolerance=0.1, ok=True, **P)
    with pytest.raises(ValueError, match="^tolerance"):
        Quantity(thesis=1.0, reproduced=1.0, unit="m", tolerance=-0.1, **P)


def test_a_claim_needs_its_statement_and_its_verdict() -> None:
    claim = Quantity(None, 3.0, "1", None, claim="period-3 motion", ok=np.True_)
    assert claim.ok is True and claim.thesis is None and claim.basis == "claim"
    with pytest.raises(ValueError, match="^basis"):
        Quantity(None, 3.0, "1", None, ok=True)
    with pytest.raises(ValueError, match="^ok"):
        Quantity(None, 3.0, "1", None, claim="period-3 motion", basis="claim")


def test_every_basis_states_what_it_needs() -> None:
    with pytest.raises(ValueError, match="^basis: got 'guessed'"):
        Quantity(1.0, 1.0, "m", 0.1, basis="guessed", tolerance_reason="r")
    with pytest.raises(ValueError, match="^tolerance_reason"):
        Quantity(1.0, 1.0, "m", 0.1, basis="predicted")
    with pytest.raises(ValueError, match="^explanation"):
        Quantity(1.0, 1.0, "m", 0.1, basis="calibrated", tolerance_reason="r")
    with pytest.raises(ValueError, match="^ok: got True; allowed: None"):
        Quantity(None, 1.0, "m", None, basis="reported", ok=True, explanation="no thesis value")
    with pytest.raises(ValueError, match="^explanation"):
        Quantity(47.9, 93.9, "%", None, basis="not comparable")
    assert Quantity(47.9, 93.9, "%", None, basis="not comparable", explanation="experiment").ok is None
    inferred = Quantity(None, 1.13, "kg m^2", None, basis="calibrated", explanation="J from 0.49 Hz")
    assert inferred.ok is None
    derived = Quantity(45.29, 45.16, "N m", 0.2, basis="derived", tolerance_reason="rounding envelope")
    assert derived.ok is True


@settings(max_examples=50, deadline=None)
@given(
    thesis=st.floats(-1e6, 1e6),
    error=st.floats(-1e3, 1e3),
    tolerance=st.floats(0, 1e3),
)
def test_ok_is_the_absolute_error_within_tolerance(thesis: float, error: float, tolerance: float) -> None:
    q = Quantity(thesis=thesis, reproduced=thesis + error, unit="1", tolerance=tolerance, **P)
    assert q.ok == (abs(q.reproduced - thesis) <= tolerance)


def test_provenance_records_version_config_seed_and_time() -> None:
    attrs = provenance(Empty(size=7), seed=12345)
    assert attrs["rigdyn_version"] == rigdyn.__version__
    assert json.loads(str(attrs["config"])) == {"size": 7}
    assert attrs["config_type"].endswith("Empty")
    assert attrs["seed"] == 12345 and "created" in attrs
    assert provenance(Empty(), seed=2**100)["seed"] == str(2**100)  # beyond NetCDF's int64
    assert "seed" not in provenance(Empty())


def test_provenance_without_git(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_git(*args: object, **kwargs: object) -> None:
        raise FileNotFoundError("git")

    monkeypatch.setattr(base.subprocess, "run", no_git)
    base.git_sha.cache_clear()
    try:
        assert "git_sha" not in provenance(Empty())
    finally:
        base.git_sha.cache_clear()


def test_provenance_git_failure_is_not_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    def failing(*args: object, **kwargs: object) -> None:
        raise subprocess.CalledProcessError(128, "git")

    monkeypatch.setattr(base.subprocess, "run", failing)
    base.git_sha.cache_clear()
    try:
        assert "git_sha" not in provenance(Empty())
    finally:
        base.git_sha.cache_clear()


def _dataset(**attrs: object) -> xr.Dataset:
    return xr.Dataset(
        {"x": ("time", np.zeros(3), {"units": "m", "long_name": "displacement"})},
        coords={"time": ("time", np.arange(3.0), {"units": "s", "long_name": "time"})},
        attrs={**provenance(Empty()), **attrs},
    )


def test_check_dataset_accepts_a_complete_dataset(tmp_path: Path) -> None:
    ds = _dataset(note="fine", gains=np.array([1.0, 2.0]), count=3)
    check_dataset(ds)
    ds.to_netcdf(tmp_path / "ok.nc", engine="h5netcdf")  # what check_dataset admits, NetCDF stores


def test_check_dataset_names_what_is_missing() -> None:
    ds = _dataset()
    ds["v"] = ("time", np.ones(3), {"units": "m/s"})
    with pytest.raises(ValueError, match="without units or long_name attrs: v$"):
        check_dataset(ds)
    with pytest.raises(ValueError, match="lack rigdyn_version, config, created"):
        check_dataset(xr.Dataset())
    with pytest.raises(ValueError, match="'params' is a dict"):
        check_dataset(_dataset(params={"k": 1.0}))
    with pytest.raises(ValueError, match="'converged' is a bool"):
        check_dataset(_dataset(converged=True))


def test_the_index_restates_the_registered_scenarios() -> None:
    # rigdyn list reads the index without importing the rigs: it must say what the modules register.
    from rigdyn.scenarios._index import SCENARIOS

    probe = ("import importlib, json, pkgutil, rigdyn.scenarios as s; from rigdyn.scenarios import registry; "
             "names = sorted((m.name for m in pkgutil.iter_modules(s.__path__) "
             "if m.name not in ('base', 'registry') and not m.name.startswith('_')), key=registry._natural); "
             "found = []\n"
             "for name in names:\n"
             "    before = set(registry._SCENARIOS); importlib.import_module('rigdyn.scenarios.' + name)\n"
             "    found += [(i, name, registry._SCENARIOS[i].title) for i in registry._SCENARIOS if i not in before]\n"
             "print(json.dumps(found))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    registered = [tuple(entry) for entry in json.loads(done.stdout)]
    table = "\n".join(f"    ({i!r}, {m!r},\n     {t!r})," for i, m, t in registered)
    assert sorted(registered) == sorted(SCENARIOS), f"paste into rigdyn/scenarios/_index.py:\n{table}"
    assert registry.listing() == [(i, t) for i, _, t in SCENARIOS]


def test_get_imports_the_one_rig_it_needs() -> None:
    probe = ("import sys; from rigdyn.scenarios import registry; registry.get('table4.1'); "
             "print(sorted(m for m in ('rigdyn.rotor', 'rigdyn.pendulum', 'rigdyn.waves') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
