"""Scenarios run ahead in worker processes and the command: the same Datasets and figures, longest first."""

import json

import pytest
import xarray as xr

from rigdyn.execute import ahead
from rigdyn.execute.ahead import RunAhead
from rigdyn.execute.context import figure_png, run_scenario
from rigdyn.execute.local import usable_cpus
from rigdyn.scenarios import registry


def fake(module: str, id_: str):
    return type("Fake", (), {"__module__": f"rigdyn.scenarios.{module}", "id": id_})()


def test_longest_recorded_first_and_unrecorded_before_them(tmp_path, monkeypatch):
    table = tmp_path / "seconds.json"
    table.write_text(json.dumps({"quick": {"a": 1.0, "b": 30.0, "c": 5.0}, "full": {"a": 90.0}}))
    monkeypatch.setattr(ahead, "SECONDS_PATH", table)
    jobs = [(fake("drill_a", i), None) for i in ("a", "b", "new", "c")]
    assert [s.id for s, _ in ahead._longest_first(jobs, quick=True)] == ["new", "b", "c", "a"]
    assert [s.id for s, _ in ahead._longest_first(jobs, quick=False)] == ["b", "new", "c", "a"]


def test_recorded_seconds_replace_those_of_the_run_alone(tmp_path):
    table = tmp_path / "seconds.json"
    table.write_text(json.dumps({"quick": {"a": 1.0, "b": 2.0}, "full": {"a": 3.0}}))
    summary = {"quick": True, "scenarios": {"b": {"seconds": 7.04, "status": "ok"},
                                            "c": {"seconds": 9.0, "status": "failed"}}}
    ahead.record_seconds(summary, table)
    assert json.loads(table.read_text()) == {"quick": {"a": 1.0, "b": 7.0}, "full": {"a": 3.0}}


@pytest.mark.skipif(usable_cpus() < 2, reason="nothing runs side by side on one CPU")
def test_scenarios_run_ahead_give_the_same_datasets_and_figures(tmp_path, monkeypatch):
    monkeypatch.setenv("RIGDYN_KERNEL_DIR", str(tmp_path / "kernels"))
    jobs = [(registry.get(id_), registry.get(id_).quick_config()) for id_ in ("fig6.11", "fig6.12", "fig6.13")]
    own = (type("Own", (), {"id": "own"})(), None)  # not rigdyn's: the command runs it
    with RunAhead([*jobs, own], workers=2, out=tmp_path / "out", quick=True) as pool:
        assert pool.processes == 1 and pool.threads == 1  # the command takes part
        assert sorted(s.id for s, _ in pool.in_turn([*jobs, own])) == ["fig6.11", "fig6.12", "fig6.13", "own"]
        # one worker holds at most two jobs (one running, one queued): the command took one back at least
        assert pool.taken_back
        assert pool.take("own") is None
        for scenario, config in jobs:
            ds, seconds, png = pool.take(scenario.id)
            expected = run_scenario(scenario, config, workers=1, execution=None)
            xr.testing.assert_identical(ds.drop_attrs(), expected.drop_attrs())
            assert seconds > 0
            assert png == figure_png(scenario, expected)  # the figure the command would draw
        assert pool.take("fig6.11") is None  # taken already: the command runs it itself
    with RunAhead(jobs[:1], workers=2, out=tmp_path / "out", quick=True) as single:
        assert single.processes == 0  # one scenario: nothing to run beside it
    with RunAhead(jobs, workers=1, out=tmp_path / "out", quick=True) as one_cpu:
        assert one_cpu.processes == 0
