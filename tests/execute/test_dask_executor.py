"""The same jobs on a real Dask cluster on loopback (a scheduler and two worker processes): the same bits.

The cluster is shared by the module; each worker process compiles the kernels on its first chunk.
"""

import os
import signal
import socket

import numpy as np
import pytest
import xarray as xr
from sample_jobs import same_arrays, short_pendulum

distributed = pytest.importorskip("distributed")

from click.testing import CliRunner  # noqa: E402

from rigdyn.cli import cli  # noqa: E402
from rigdyn.errors import ConfigError  # noqa: E402
from rigdyn.examples.driven_pendulum_jobs import BasinGridConfig, basin_grid_job, monte_carlo_job  # noqa: E402
from rigdyn.examples.pendulum_rotation_map import PendulumRotationMap  # noqa: E402
from rigdyn.execute import DaskExecutor, LocalExecutor, run_job  # noqa: E402
from rigdyn.scenarios import registry  # noqa: E402


@pytest.fixture(scope="module")
def cluster():
    """A scheduler and two worker processes of one thread each, on 127.0.0.1 (what --cluster local:2 starts)."""
    with DaskExecutor.local_cluster(2) as local:
        yield local.cluster


@pytest.fixture(scope="module")
def dask_executor(cluster):
    """A client of that cluster through its address, as --scheduler connects."""
    with DaskExecutor.connect(cluster.scheduler_address) as executor:
        yield executor


def test_monte_carlo_and_basins_on_dask_are_bitwise_the_in_process_results(dask_executor, tmp_path):
    assert dask_executor.slots == 2
    monte_carlo = monte_carlo_job(short_pendulum(), members=2000, seed=42)
    basins = basin_grid_job(BasinGridConfig(ensemble=short_pendulum(), n_theta=50, n_omega=40), seed=42)
    for job in (monte_carlo, basins):
        local = run_job(job, executor=LocalExecutor(2))
        remote = run_job(job, executor=dask_executor, store=tmp_path / job.name)
        assert remote.computed_chunks > 1 and remote.executor.startswith("dask")
        assert same_arrays(remote.arrays, local.arrays)
    assert len(np.unique(local["label"])) >= 2  # the grid shows more than one basin


def test_a_worker_killed_mid_job_changes_nothing(dask_executor):
    # 10 000 steps per member: each chunk runs a few tenths of a second, so the kill lands mid-task
    job = monte_carlo_job(short_pendulum(duration_s=100.0), members=2000, seed=7)
    killed = []

    def kill_a_busy_worker(done):
        if killed:
            return
        busy = [address for address, keys in dask_executor.client.processing().items() if keys]
        pid = dask_executor.client.run(os.getpid, workers=busy[:1])[busy[0]]
        os.kill(pid, signal.SIGKILL)  # the nanny starts a new worker; the scheduler reruns its chunk
        killed.append(pid)

    remote = run_job(job, executor=dask_executor, chunk_size=100, on_chunk=kill_a_busy_worker)
    assert killed and remote.computed_members == 2000
    assert killed[0] not in dask_executor.client.run(os.getpid).values()  # it really died
    assert same_arrays(remote.arrays, run_job(job, executor=LocalExecutor(2)).arrays)


def test_an_unreachable_scheduler_is_one_line():
    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with pytest.raises(ConfigError, match=rf"--scheduler: got 'tcp://127.0.0.1:{port}'; allowed: the address "
                                          "of a running dask scheduler"):
        DaskExecutor.connect(f"tcp://127.0.0.1:{port}")


@pytest.fixture()
def rotation_map():
    """The example map, registered by the package (rigdyn.scenarios.example_rotation_map)."""
    return registry.get(PendulumRotationMap.id).id


def test_the_command_line_runs_a_scenario_on_the_scheduler(cluster, rotation_map, tmp_path):
    runner = CliRunner()
    local = runner.invoke(cli, ["reproduce", rotation_map, "--quick", "--out", str(tmp_path / "local")])
    remote = runner.invoke(cli, ["reproduce", rotation_map, "--quick", "--out", str(tmp_path / "remote"),
                                 "--scheduler", cluster.scheduler_address, "--chunk-size", "30"])
    assert local.exit_code == 0 and remote.exit_code == 0, remote.output
    a, b = (xr.load_dataset(tmp_path / where / f"{rotation_map}.nc") for where in ("local", "remote"))
    assert a["rotating"].values.tobytes() == b["rotating"].values.tobytes()
    assert a["theta_final"].values.tobytes() == b["theta_final"].values.tobytes()
