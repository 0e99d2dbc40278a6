"""Jobs and chunk stores in-process: chunk invariance, resuming, refusing foreign or damaged stores."""

import json
import os

import numpy as np
import pytest
from sample_jobs import draw_chunk, draw_job, noisy_job, same_arrays, short_pendulum

from rigdyn.core.system import Variable
from rigdyn.errors import ConfigError
from rigdyn.examples.driven_pendulum_jobs import BasinGridConfig, basin_grid_job, monte_carlo_job
from rigdyn.execute import ChunkStore, Job, LocalExecutor, run_job
from rigdyn.execute.job import _TAKES_MEMBER_INDEX
from rigdyn.execute.store import checksum


@pytest.mark.parametrize("chunk_size", [None, 1, 7, 1000])
def test_results_do_not_depend_on_the_chunking(chunk_size):
    job = draw_job(members=1000)
    direct = draw_chunk(job.config, np.arange(1000), job.seed)
    result = run_job(job, executor=LocalExecutor(1), chunk_size=chunk_size)
    assert same_arrays(result.arrays, direct)
    assert result.computed_members == 1000 and result.reused_chunks == 0


def test_pendulum_jobs_are_chunk_and_thread_invariant():
    job = monte_carlo_job(short_pendulum(), members=300, seed=5)
    direct = job.run_chunk(job.config, np.arange(300), 5)
    chunked = run_job(job, executor=LocalExecutor(2), chunk_size=37)
    assert same_arrays(chunked.arrays, direct)
    assert set(np.unique(direct["label"])) <= {0, 1, 2}
    basins = basin_grid_job(BasinGridConfig(ensemble=short_pendulum(), n_theta=12, n_omega=10))
    grid = run_job(basins, executor=LocalExecutor(1), chunk_size=25)
    assert same_arrays(grid.arrays, basins.run_chunk(basins.config, np.arange(120), 0))
    theta, omega = basins.config.axes()
    assert grid["theta0"][13] == theta[1] and grid["omega0"][13] == omega[1]  # member 13: row 1, column 1


def test_random_draws_inside_the_engine_follow_the_member_not_the_row():
    job = noisy_job()
    if not _TAKES_MEMBER_INDEX:  # simulate_ensemble keys members by row: chunking would change the noise
        with pytest.raises(ConfigError, match="until simulate_ensemble takes member_index"):
            run_job(job, executor=LocalExecutor(1), chunk_size=7)
        return
    whole = run_job(job, executor=LocalExecutor(1), chunk_size=40)
    assert same_arrays(run_job(job, executor=LocalExecutor(2), chunk_size=7).arrays, whole.arrays)


class Stop(Exception):
    pass


def _stop_after(chunks):
    def on_chunk(done):
        if done.computed_members >= chunks * 100:
            raise Stop
    return on_chunk


def test_rerun_computes_only_the_missing_chunks(tmp_path):
    job = draw_job(members=1000)
    with pytest.raises(Stop):
        run_job(job, executor=LocalExecutor(1), store=tmp_path, chunk_size=100, on_chunk=_stop_after(3))
    lines = []
    result = run_job(job, executor=LocalExecutor(1), store=tmp_path, chunk_size=250, log=lines.append)
    assert (result.reused_chunks, result.reused_members, result.computed_members) == (3, 300, 700)
    assert "reusing 3 chunks (300 of 1000 members)" in lines[0]
    assert same_arrays(result.arrays, draw_chunk(job.config, np.arange(1000), job.seed))
    index = json.loads((tmp_path / "job.json").read_text())
    assert [run["complete"] for run in index["runs"]] == [False, True]
    assert index["runs"][-1]["reused_members"] == 300 and len(index["chunks"]) == 6
    again = run_job(job, executor=LocalExecutor(1), store=tmp_path)
    assert again.computed_chunks == 0 and same_arrays(again.arrays, result.arrays)


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.name != ".lock"}


@pytest.mark.parametrize("other", [draw_job(seed=2), draw_job(scale=2.0), draw_job(members=999)])
def test_a_store_of_another_job_is_refused_and_left_intact(tmp_path, other):
    run_job(draw_job(), store=tmp_path, executor=LocalExecutor(1))
    before = _snapshot(tmp_path)
    with pytest.raises(ConfigError, match="results of another job") as error:
        run_job(other, store=tmp_path, executor=LocalExecutor(1))
    message = str(error.value)
    assert "\n" not in message and f"store {tmp_path}" in message and "use another --out" in message
    assert _snapshot(tmp_path) == before


def test_the_refusal_shows_where_two_long_values_differ():
    from rigdyn.execute.store import _change

    old = "rigdyn.execute.parameter_map._map_chunk(rigdyn.scenarios.drill_stick_slip_map.run_grid)"
    said = _change(old, old.replace("run_grid", "run_members"))
    before, after = said.split(" -> ")
    assert before.endswith("run_grid)'") and after.endswith("run_members)'") and len(said) < 90
    assert _change(1.0, 2.0) == "1.0 -> 2.0"


def test_the_refusal_says_what_changed(tmp_path):
    run_job(draw_job(), store=tmp_path, executor=LocalExecutor(1))
    with pytest.raises(ConfigError, match=r"config.scale 1.0 -> 2.0"):
        run_job(draw_job(scale=2.0), store=tmp_path, executor=LocalExecutor(1))
    with pytest.raises(ConfigError, match=r"seed 1 -> 2"):
        run_job(draw_job(seed=2), store=tmp_path, executor=LocalExecutor(1))


def _chunk_file(folder):
    return sorted(folder.glob("members-*.npz"))[1]


@pytest.mark.parametrize("damage", ["flip", "truncate", "swap"])
def test_a_corrupted_chunk_is_reported_in_one_line_and_left_intact(tmp_path, damage):
    job = draw_job()
    run_job(job, store=tmp_path, executor=LocalExecutor(1), chunk_size=200)
    victim = _chunk_file(tmp_path)
    data = bytearray(victim.read_bytes())
    if damage == "flip":  # a bit inside the array data
        data[len(data) // 2] ^= 0x10
    elif damage == "truncate":
        data = data[: len(data) // 3]
    else:  # a valid chunk of the same job under another chunk's name
        data = bytearray(sorted(tmp_path.glob("members-*.npz"))[0].read_bytes())
    victim.write_bytes(bytes(data))
    before = _snapshot(tmp_path)
    with pytest.raises(ConfigError) as error:
        run_job(job, store=tmp_path, executor=LocalExecutor(1))
    message = str(error.value)
    assert f"corrupted chunk {victim.name}" in message and "\n" not in message
    assert "delete that file" in message
    assert _snapshot(tmp_path) == before


def test_checksums_in_the_index_catch_a_chunk_rewritten_with_its_own_record(tmp_path):
    """A chunk whose arrays and embedded record were both changed still disagrees with the index."""
    job = draw_job()
    run_job(job, store=tmp_path, executor=LocalExecutor(1), chunk_size=500)
    victim = _chunk_file(tmp_path)
    with np.load(victim) as data:
        arrays = {k: data[k] for k in data.files if k != "__chunk__"}
    arrays["u"] = arrays["u"] + 1.0
    meta = {"config_hash": job.config_hash, "seed": job.seed, "start": 500, "stop": 1000,
            "sha256": checksum(arrays), "job": job.name}
    np.savez(victim, **arrays, __chunk__=np.array(json.dumps(meta)))
    with pytest.raises(ConfigError, match="corrupted chunk .*checksum"):
        run_job(job, store=tmp_path, executor=LocalExecutor(1))


def test_a_chunk_killed_while_being_written_is_ignored(tmp_path):
    job = draw_job(members=100)
    tmp_path.mkdir(exist_ok=True)
    stale = tmp_path / ".members-00000000-00000100.npz.tmp-999999"
    stale.write_bytes(b"half a zip")
    result = run_job(job, store=tmp_path, executor=LocalExecutor(1))
    assert result.computed_members == 100 and not stale.exists()


def test_one_writer_per_store(tmp_path):
    job = draw_job()
    with ChunkStore(tmp_path, job):
        with pytest.raises(ConfigError, match="another process is writing"):
            with ChunkStore(tmp_path, job):
                pass
    with ChunkStore(tmp_path, job) as store:  # released
        assert store.finished == []


def test_bad_jobs_and_arguments():
    with pytest.raises(ConfigError, match="--chunk-size: got 0; allowed: an integer >= 1"):
        run_job(draw_job(), chunk_size=0)
    with pytest.raises(ConfigError, match="job.run_chunk"):
        Job("x", draw_job().config, 10, 0, lambda c, m, s: {}, draw_job().variables)
    with pytest.raises(ConfigError, match="job.members"):
        draw_job(members=0)
    wrong = Job("x", draw_job().config, 10, 0, draw_chunk, (Variable("u", "1"),))
    with pytest.raises(TypeError, match="expected a dict with the keys"):
        run_job(wrong, executor=LocalExecutor(1))


def test_dataset_has_units_and_provenance():
    result = run_job(draw_job(members=10), executor=LocalExecutor(1))
    ds = result.to_dataset()
    assert ds["u"].attrs["units"] == "1" and ds["index"].dims == ("member", "index_axis1")
    assert ds.attrs["seed"] == 1 and json.loads(ds.attrs["config"]) == {"scale": 1.0}
    assert ds.attrs["config_hash"] == result.job.config_hash
    assert os.path.basename(ds.attrs["config_type"]).endswith("DrawConfig")
