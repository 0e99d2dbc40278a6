"""The command line's executor options: one-line errors, resuming into --out, scenarios old and new."""

import socket
from pathlib import Path

import pytest
import xarray as xr
from click.testing import CliRunner

from rigdyn.cli import cli
from rigdyn.config import Config
from rigdyn.examples.pendulum_rotation_map import PendulumRotationMap
from rigdyn.scenarios import registry

SMALL_MAP = """
scenario = "example.rotation_map"
n_amplitude = 3
n_frequency = 2
members_per_point = {members}
[point]
duration_s = 40.0
window_s = 10.0
"""


class OldStyle:
    """A scenario written before the executor layer: run(config, *, workers)."""

    id, title, Config = "test.old_style", "Old style", Config

    def quick_config(self) -> Config:
        return Config()

    def run(self, config: Config, *, workers: int) -> xr.Dataset:
        from rigdyn.scenarios.base import provenance
        return xr.Dataset(attrs={**provenance(config), "workers": workers})

    def metrics(self, ds):
        return {}

    def plot(self, ds):
        from matplotlib.figure import Figure
        return Figure()


@pytest.fixture(autouse=True)
def scenarios():
    known = {s.id for s in registry.all_scenarios()}  # the example map is registered by the package
    added = [s for s in (PendulumRotationMap, OldStyle) if s.id not in known]
    for scenario in added:
        registry.register(scenario)
    yield
    for scenario in added:
        registry.unregister(scenario.id)


def invoke(*args: str):
    return CliRunner().invoke(cli, list(args))


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.mark.parametrize("args,message", [
    (["--chunk-size", "0"], "--chunk-size: got 0; allowed: an integer >= 1"),
    (["--cluster", "local:0"], "--cluster: got 'local:0'; allowed: local:N, with N >= 1 worker processes"),
    (["--cluster", "lots"], "--cluster: got 'lots'; allowed: local:N"),
    (["--cluster", "local:2", "--scheduler", "tcp://127.0.0.1:1"], "--cluster: got 'local:2'; allowed: nothing"),
    (["--scheduler", "nowhere"], "--scheduler: got 'nowhere'; allowed: a scheduler address"),
])
def test_bad_executor_options_are_one_line_with_exit_2(tmp_path, args, message):
    result = invoke("reproduce", "test.old_style", "--out", str(tmp_path), *args)
    assert result.exit_code == 2
    assert result.stderr.startswith(f"rigdyn: error: {message}") and result.stderr.count("\n") == 1
    assert not (tmp_path / "summary.json").exists()


def test_an_unreachable_scheduler_is_one_line_with_exit_2(tmp_path):
    pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{_free_port()}"
    result = invoke("reproduce", "test.old_style", "--out", str(tmp_path), "--scheduler", address)
    assert result.exit_code == 2 and result.stderr.count("\n") == 1
    assert result.stderr.startswith(f"rigdyn: error: --scheduler: got '{address}'; allowed: the address of a "
                                    "running dask scheduler")


def test_scenarios_without_an_execution_keyword_still_run(tmp_path):
    result = invoke("reproduce", "test.old_style", "--quick", "--out", str(tmp_path), "--chunk-size", "5",
                    "--workers", "1")
    assert result.exit_code == 0, result.output
    assert xr.load_dataset(tmp_path / "test.old_style.nc").attrs["workers"] == 1


def _files(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != ".lock"}


def test_rerun_reuses_chunks_and_another_config_is_refused_untouched(tmp_path):
    out, config = tmp_path / "out", tmp_path / "map.toml"
    config.write_text(SMALL_MAP.format(members=10))
    first = invoke("run", str(config), "--out", str(out), "--chunk-size", "12", "--workers", "1")
    assert first.exit_code == 0, first.output
    assert "reusing 0 chunks (0 of 60 members)" in first.stderr
    again = invoke("run", str(config), "--out", str(out), "--workers", "1")
    assert again.exit_code == 0 and "reusing 5 chunks (60 of 60 members)" in again.stderr
    before = _files(out)
    config.write_text(SMALL_MAP.format(members=11))
    refused = invoke("run", str(config), "--out", str(out))
    assert refused.exit_code == 2 and refused.stderr.count("\n") == 1
    assert refused.stderr.startswith(f"rigdyn: error: --out: got '{out}'; allowed: a folder without results "
                                     "of another example.rotation_map config")
    assert _files(out) == before  # data, figure, summary and chunks of the first config


def test_a_corrupted_chunk_is_one_line_with_exit_2_before_anything_is_touched(tmp_path):
    out, config = tmp_path / "out", tmp_path / "map.toml"
    config.write_text(SMALL_MAP.format(members=10))
    assert invoke("run", str(config), "--out", str(out), "--chunk-size", "20", "--workers", "1").exit_code == 0
    victim = sorted(out.glob("chunks/example.rotation_map/*/members-*.npz"))[1]
    victim.write_bytes(victim.read_bytes()[:100])
    before = _files(out)
    result = invoke("run", str(config), "--out", str(out))
    assert result.exit_code == 2 and result.stderr.count("\n") == 1
    assert f"corrupted chunk {victim.name}" in result.stderr and "delete that file" in result.stderr
    assert _files(out) == before
