"""A job killed with SIGKILL mid-run resumes: only the missing chunks are computed, the bits are the same."""

import signal
import subprocess
import sys
import time

import pytest
from sample_jobs import same_arrays

from rigdyn.examples.driven_pendulum_jobs import PendulumEnsembleConfig, monte_carlo_job
from rigdyn.execute import LocalExecutor, run_job

MEMBERS, CHUNK = 2000, 100
# 10 000 RK4 steps per member: a chunk takes a few tenths of a second, so the kill lands mid-job
CONFIG = dict(duration_s=100.0, window_s=10.0, step_s=0.01)

SCRIPT = f"""
import sys
from rigdyn.examples.driven_pendulum_jobs import PendulumEnsembleConfig, monte_carlo_job
from rigdyn.execute import LocalExecutor, run_job
job = monte_carlo_job(PendulumEnsembleConfig(**{CONFIG!r}), members={MEMBERS}, seed=11)
run_job(job, executor=LocalExecutor(1), store=sys.argv[1], chunk_size={CHUNK})
"""


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL is POSIX")
def test_sigkill_mid_run_then_rerun_computes_only_the_missing_chunks(tmp_path):
    store = tmp_path / "store"
    process = subprocess.Popen([sys.executable, "-c", SCRIPT, str(store)], stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while len(list(store.glob("members-*.npz"))) < 3:
            assert process.poll() is None, process.stderr.read().decode()[-2000:]
            assert time.monotonic() < deadline, "no chunk was written within 120 s"
            time.sleep(0.01)
        process.send_signal(signal.SIGKILL)
    finally:
        process.kill()
        process.wait()
        process.stderr.close()
    finished = len(list(store.glob("members-*.npz")))
    assert 3 <= finished < MEMBERS // CHUNK, "the job was not killed mid-run"

    job = monte_carlo_job(PendulumEnsembleConfig(**CONFIG), members=MEMBERS, seed=11)
    lines = []
    resumed = run_job(job, executor=LocalExecutor(2), store=store, log=lines.append)
    assert resumed.reused_chunks == finished and resumed.reused_members == finished * CHUNK
    assert resumed.computed_members == MEMBERS - finished * CHUNK
    assert f"reusing {finished} chunks ({finished * CHUNK} of {MEMBERS} members)" in lines[0]
    uninterrupted = run_job(job, executor=LocalExecutor(2))
    assert same_arrays(resumed.arrays, uninterrupted.arrays)
