"""The rigdyn command: list, reproduce and run, with one-line errors and exit status 2 for bad input.

A tiny scenario (exponential decay, computed with numpy) stands in for the thesis scenarios, so that
the whole machinery runs for real: registry, configs, Dataset checks, NetCDF, PNG, summary and report.
"""

from __future__ import annotations

import json
import os
import math
import subprocess
import sys
from pathlib import Path

import matplotlib.figure
import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner, Result
from pydantic import Field

import rigdyn
from rigdyn.cli import cli
from rigdyn.config import Config
from rigdyn.scenarios import registry
from rigdyn.report import verdicts
from rigdyn.scenarios.base import Quantity, provenance


class DecaySolver(Config):
    samples: int = Field(201, ge=2)


class DecayConfig(Config):
    rate: float = Field(1.0, gt=0)
    duration: float = Field(5.0, gt=0)
    solver: DecaySolver = DecaySolver()


class Decay:
    """x(t) = exp(-rate t); the 'thesis' half-life is ln 2 s (rate 1/s)."""

    id = "test.decay"
    title = "Exponential decay"
    Config = DecayConfig

    def quick_config(self) -> DecayConfig:
        return DecayConfig(solver=DecaySolver(samples=21))

    def run(self, config: DecayConfig, *, workers: int) -> xr.Dataset:
        t = np.linspace(0.0, config.duration, config.solver.samples)
        return xr.Dataset(
            {"x": ("time", np.exp(-config.rate * t), {"units": "m", "long_name": "displacement"})},
            coords={"time": ("time", t, {"units": "s", "long_name": "time"})},
            attrs={**provenance(config), "workers": workers},
        )

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        x, t = ds["x"].values, ds["time"].values
        half_life = float(np.interp(0.5, x[::-1], t[::-1]))
        steepest = float(np.max(np.diff(x)))
        return {
            "half_life_s": Quantity(thesis=math.log(2), reproduced=half_life, unit="s", tolerance=0.01,
                                    basis="predicted", tolerance_reason="the 0.01 s sampling"),
            "monotonic": Quantity(None, steepest, "m", None, claim="x decreases", ok=steepest < 0),
        }

    def plot(self, ds: xr.Dataset) -> matplotlib.figure.Figure:
        figure = matplotlib.figure.Figure(figsize=(3, 2))
        figure.add_subplot().plot(ds["time"], ds["x"])
        return figure


class Broken(Decay):
    id = "test.broken"
    title = "Always fails"

    def run(self, config: DecayConfig, *, workers: int) -> xr.Dataset:
        raise RuntimeError("solver diverged\nat t = 1 s")


@pytest.fixture(autouse=True)
def scenarios(monkeypatch: pytest.MonkeyPatch) -> None:
    """Only the test scenarios are registered; the real registry is restored afterwards."""
    monkeypatch.setattr(registry, "_SCENARIOS", {})
    monkeypatch.setattr(registry, "_discovered", True)
    registry.register(Decay)
    registry.register(Broken)


def invoke(*args: str) -> Result:
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_strict_fails_naming_a_flipped_verdict(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    expected = tmp_path / "expected.json"
    monkeypatch.setattr(verdicts, "EXPECTED_PATH", expected)
    out = tmp_path / "out"
    assert invoke("reproduce", "test.decay", "--quick", "--out", str(out)).exit_code == 0
    verdicts.record(json.loads((out / "summary.json").read_text()), expected)
    result = invoke("reproduce", "test.decay", "--quick", "--strict", "--out", str(out))
    assert result.exit_code == 0, result.output
    data = json.loads(expected.read_text())
    data["quick"]["test.decay"]["monotonic"] = False  # as if the claim used to fail
    expected.write_text(json.dumps(data))
    result = invoke("reproduce", "test.decay", "--quick", "--strict", "--out", str(out))
    assert result.exit_code == 3
    assert "rigdyn: verdict changed: test.decay: monotonic: expected does not hold, got holds" in result.stderr


def test_reproducing_one_scenario_keeps_the_others_of_the_same_sizes(tmp_path: Path) -> None:
    assert invoke("reproduce", "--quick", "--out", str(tmp_path)).exit_code == 1  # test.broken fails
    result = invoke("reproduce", "test.decay", "--quick", "--out", str(tmp_path))
    assert result.exit_code == 0, result.output  # the earlier failure is reported, not re-judged
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["scenarios"]) == {"test.decay", "test.broken"}
    assert "2 scenarios, 1 from an earlier run" in result.stdout
    invoke("reproduce", "test.decay", "--out", str(tmp_path))  # other sizes: the quick entries go
    assert list(json.loads((tmp_path / "summary.json").read_text())["scenarios"]) == ["test.decay"]


def test_an_out_folder_without_write_permission_is_a_usage_error(tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(self: Path, data: bytes) -> int:  # as a read-only folder answers (root is never refused)
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "write_bytes", refuse)
    result = invoke("reproduce", "test.decay", "--quick", "--out", str(tmp_path))
    assert result.exit_code == 2
    assert result.stderr == (f"rigdyn: error: --out: got {str(tmp_path)!r}; allowed: a folder this user can write "
                             "to (Permission denied)\n")


def test_list_shows_ids_and_titles() -> None:
    result = invoke("list")
    assert result.exit_code == 0
    assert result.stdout.splitlines() == ["test.decay   Exponential decay", "test.broken  Always fails"]


def test_reproduce_writes_data_figure_summary_and_report(tmp_path: Path) -> None:
    result = invoke("reproduce", "test.decay", "--quick", "--out", str(tmp_path), "--workers", "2")
    assert result.exit_code == 0, result.output
    assert "test.decay: predicted 1 of 1 hold, claim 1 of 1 hold" in result.stdout
    assert "all 1 scenarios run: predicted 1 of 1 hold, claim 1 of 1 hold" in result.stdout
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["rigdyn_version"] == rigdyn.__version__ and summary["quick"] is True
    entry = summary["scenarios"]["test.decay"]
    assert {"title", "seconds", "status", "quantities", "created", "config_hash"} <= set(entry)
    assert entry["status"] == "ok" and entry["setup"] == "thesis setup" and "changed" not in entry
    assert entry["quantities"]["half_life_s"]["ok"] is True
    with xr.open_dataset(tmp_path / "test.decay.nc", engine="h5netcdf") as ds:
        assert ds.sizes["time"] == 21  # the quick size
        assert ds.attrs["scenario"] == "test.decay" and ds.attrs["workers"] == 2
        assert json.loads(ds.attrs["config"])["solver"] == {"samples": 21}
        assert ds["x"].attrs["units"] == "m"
    assert (tmp_path / "test.decay.png").read_bytes().startswith(b"\x89PNG")
    page = (tmp_path / "report.html").read_text()
    assert "data:image/png;base64," in page and "half_life_s" in page


def test_a_failing_scenario_is_reported_and_the_others_still_run(tmp_path: Path) -> None:
    result = invoke("reproduce", "--quick", "--out", str(tmp_path))
    assert result.exit_code == 1
    closing = result.stdout.splitlines()[-3:]  # counts, the slowest scenarios, where the report is
    assert closing[0] == "all 2 scenarios run, 1 failed (test.broken): predicted 1 of 1 hold, claim 1 of 1 hold"
    assert closing[1].startswith("slowest: ") and "test.decay" in closing[1] and "test.broken" in closing[1]
    assert closing[2] == f"report: {tmp_path / 'report.html'}"
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary["scenarios"]) == ["test.decay", "test.broken"]
    failed = summary["scenarios"]["test.broken"]
    assert failed["status"] == "failed" and failed["quantities"] == {}
    assert failed["error"] == "RuntimeError: solver diverged at t = 1 s"
    assert "solver diverged" in (tmp_path / "test.broken.traceback.txt").read_text()
    assert summary["scenarios"]["test.decay"]["status"] == "ok"
    assert (tmp_path / "test.decay.nc").exists() and not (tmp_path / "test.broken.nc").exists()


def test_summary_is_rewritten_after_each_scenario(tmp_path: Path) -> None:
    seen: list[list[str]] = []

    class Spy(Decay):
        id = "test.spy"

        def run(self, config: DecayConfig, *, workers: int) -> xr.Dataset:
            seen.append(list(json.loads((tmp_path / "summary.json").read_text())["scenarios"]))
            return super().run(config, workers=workers)

    registry.register(Spy)
    assert invoke("reproduce", "test.decay", "test.spy", "--quick", "--out", str(tmp_path)).exit_code == 0
    assert seen == [["test.decay"]]


def test_a_dataset_without_units_fails_its_scenario(tmp_path: Path) -> None:
    class Unitless(Decay):
        id = "test.unitless"

        def run(self, config: DecayConfig, *, workers: int) -> xr.Dataset:
            return super().run(config, workers=workers).assign(v=("time", np.zeros(21)))

    registry.register(Unitless)
    assert invoke("reproduce", "test.unitless", "--quick", "--out", str(tmp_path)).exit_code == 1
    error = json.loads((tmp_path / "summary.json").read_text())["scenarios"]["test.unitless"]["error"]
    assert error == "ValueError: variables without units or long_name attrs: v"


def test_run_uses_the_users_config(tmp_path: Path) -> None:
    config = tmp_path / "fast.toml"
    config.write_text('scenario = "test.decay"\nrate = 2.0\n[solver]\nsamples = 401\n')
    result = invoke("run", str(config), "--out", str(tmp_path / "out"))
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    entry = summary["scenarios"]["test.decay"]
    half_life = entry["quantities"]["half_life_s"]
    assert half_life["reproduced"] == pytest.approx(math.log(2) / 2, abs=1e-3)
    # the thesis number is for rate 1/s: another setup is not judged against it
    assert half_life["ok"] is None and half_life["thesis"] is None
    assert entry["setup"] == "your configuration" and entry["changed"] == ["rate", "solver.samples"]
    assert "test.decay: your configuration (changed rate, solver.samples): 2 quantities not compared" in result.stdout
    page = (tmp_path / "out" / "report.html").read_text()
    assert "Your configuration: changed rate, solver.samples." in page
    with xr.open_dataset(tmp_path / "out" / "test.decay.nc", engine="h5netcdf") as ds:
        assert json.loads(ds.attrs["config"]) == {"rate": 2.0, "duration": 5.0, "solver": {"samples": 401}}


TOML_ERRORS = [
    ('scenario = "test.decay"\nrate = "fast"\n', "rate: got 'fast'; allowed: a number > 0"),
    ('scenario = "test.decay"\nrate = -1.0\n', "rate: got -1.0; allowed: a number > 0"),
    ('scenario = "test.decay"\n[solver]\nsamples = 1\n', "solver.samples: got 1; allowed: an integer >= 2"),
    ('scenario = "test.decay"\nspeed = 3\n', "speed: got 3; allowed: one of the keys duration, rate, solver"),
    ('scenario = "test.decay"\n[solver]\nstep = 0.1\n', "solver.step: got 0.1; allowed: one of the keys samples"),
    ('scenario = "fig9.9"\n', "scenario: got 'fig9.9'; allowed: one of test.decay, test.broken"),
    ("rate = 1.0\n", "scenario: got nothing; allowed: a scenario id, one of test.decay, test.broken"),
]


@pytest.mark.parametrize(("text", "message"), TOML_ERRORS)
def test_run_bad_config_is_one_line_with_status_2(tmp_path: Path, text: str, message: str) -> None:
    config = tmp_path / "bad.toml"
    config.write_text(text)
    result = invoke("run", str(config), "--out", str(tmp_path / "out"))
    assert (result.exit_code, result.stderr, result.stdout) == (2, f"rigdyn: error: {message}\n", "")
    assert not (tmp_path / "out").exists()  # nothing is written for a config that is refused


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["reproduce", "fig9.9"], "scenario: got 'fig9.9'; allowed: one of test.decay, test.broken"),
        (["reproduce", "--workers", "0"], "--workers: got 0; allowed: an integer >= 1"),
        (["reproduce", "--workers", "many"], "--workers: got 'many'; allowed: an integer >= 1"),
        (["run", "--workers", "-3", "x.toml"], "--workers: got -3; allowed: an integer >= 1"),
        (["run", "absent.toml"], "config file: got 'absent.toml'; allowed: a readable TOML file"),
    ],
)
def test_bad_argument_is_one_line_with_status_2(args: list[str], message: str) -> None:
    result = invoke(*args)
    assert result.exit_code == 2
    assert result.stderr.startswith(f"rigdyn: error: {message}") and result.stderr.count("\n") == 1


def test_bad_toml_syntax_is_one_line_with_status_2(tmp_path: Path) -> None:
    config = tmp_path / "broken.toml"
    config.write_text('scenario = "test.decay"\nrate = = 1\n')
    result = invoke("run", str(config))
    assert result.exit_code == 2
    assert result.stderr.startswith(f"rigdyn: error: {config} line 2: got 'rate = = 1'; allowed: valid TOML")
    assert result.stderr.count("\n") == 1


@pytest.mark.parametrize("args", [["reproduce", "--bogus"], ["frobnicate"], ["run"]])
def test_click_usage_errors_are_one_line_with_status_2(args: list[str]) -> None:
    result = invoke(*args)
    assert result.exit_code == 2
    assert result.stderr.startswith("rigdyn: error: ") and result.stderr.count("\n") == 1


def test_no_command_shows_help() -> None:
    result = invoke()
    assert result.exit_code == 0 and "reproduce" in result.stdout


def test_an_unwritable_out_folder_is_a_bad_argument(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    result = invoke("reproduce", "test.decay", "--out", str(blocker / "sub"))
    assert result.exit_code == 2
    assert result.stderr.startswith(f"rigdyn: error: --out: got '{blocker / 'sub'}'; allowed: a folder")


def test_console_script_prints_no_traceback(tmp_path: Path) -> None:
    # The real entry point in a fresh process (with the real, not the test, registry).
    done = subprocess.run(
        [sys.executable, "-c", "from rigdyn.cli import main; main()", "run", "absent.toml", "--workers", "0"],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr == "rigdyn: error: --workers: got 0; allowed: an integer >= 1\n"


def test_version_is_the_package_version() -> None:
    result = invoke("--version")
    assert result.exit_code == 0
    assert result.stdout == f"rigdyn {rigdyn.__version__}\n"


def test_list_and_version_import_no_rig_and_no_numerics() -> None:
    # In a fresh process: listing reads the packaged index, so none of the seconds-long imports happen.
    probe = ("import sys; from rigdyn.cli import cli; cli.main(['list'], standalone_mode=False); "
             "cli.main(['--version'], standalone_mode=False); "
             "print(sorted(m for m in ('numba', 'xarray', 'matplotlib', 'scipy', 'numpy', "
             "'rigdyn.drillstring', 'rigdyn.rotor', 'rigdyn.pendulum') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("fig3.18 ") and lines[-1] == "[]", lines
    assert f"rigdyn {rigdyn.__version__}" in lines


def test_a_setting_without_effect_is_a_warning_before_the_run(tmp_path: Path) -> None:
    # fig6.4's bang-bang command k sgn(theta') is clipped at the motor limit: a larger gain does nothing
    from rigdyn.scenarios.pendulum_fig6_4_bang_bang import BangBangConfig

    config = BangBangConfig.from_dict({"bang_bang_gain": 0.5, "motor_limit": 0.3})
    assert config.notices() == ["bang_bang_gain: 0.5 exceeds motor_limit = 0.3: the bang-bang command k sgn(theta') "
                                "is clipped to the limit, so a gain above it changes nothing"]
    assert BangBangConfig().notices() == []
    quiet = BangBangConfig.from_dict({"controllers": ["none"], "tdf_gain": 0.2})
    assert quiet.notices() == ["tdf_gain: set, but no controller acts (controllers = ['none']): it has no effect"]

