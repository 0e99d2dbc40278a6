"""Scenarios run ahead in worker processes: the same Datasets, once per code, rigs spread over workers."""

import pytest
import xarray as xr

from rigdyn.execute import ahead
from rigdyn.execute.ahead import RunAhead
from rigdyn.execute.context import run_scenario
from rigdyn.execute.local import usable_cpus
from rigdyn.scenarios import registry


def fake(module: str, id_: str):
    return type("Fake", (), {"__module__": f"rigdyn.scenarios.{module}", "id": id_})()


def test_rigs_take_turns():
    jobs = [(fake(m, i), None) for m, i in [("drill_a", "d1"), ("drill_b", "d2"), ("_pendulum_c", "p1"),
                                            ("pendulum_d", "p2"), ("rotor_e", "r1")]]
    assert [s.id for s, _ in ahead._spread(jobs)] == ["d1", "p1", "r1", "d2", "p2"]


@pytest.mark.skipif(usable_cpus() < 2, reason="nothing runs side by side on one CPU")
def test_scenarios_run_ahead_give_the_same_datasets_once_per_code(tmp_path, monkeypatch):
    monkeypatch.setenv("RIGDYN_KERNEL_DIR", str(tmp_path / "kernels"))
    jobs = [(registry.get(id_), registry.get(id_).quick_config()) for id_ in ("fig6.11", "fig6.12")]
    own = (type("Own", (), {"id": "own"})(), None)  # not rigdyn's: the command runs it
    with RunAhead([*jobs, own], workers=2, out=tmp_path / "out", quick=True) as pool:
        assert pool.processes == 2 and pool.threads == 1
        assert sorted(s.id for s, _ in pool.in_turn([*jobs, own])) == ["fig6.11", "fig6.12", "own"]
        assert pool.take("own") is None
        for scenario, config in jobs:
            ds, seconds = pool.take(scenario.id)
            expected = run_scenario(scenario, config, workers=1, execution=None)
            xr.testing.assert_identical(ds.drop_attrs(), expected.drop_attrs())
            assert seconds > 0
            pool.record(scenario)
        assert pool.take("fig6.11") is None  # taken already: the command runs it itself
    with RunAhead(jobs, workers=2, out=tmp_path / "out", quick=True) as again:
        assert again.processes == 0  # both ran since the code last changed
    with RunAhead(jobs, workers=2, out=tmp_path / "out", quick=False) as full:
        assert full.processes == 2  # the full sizes have not run
