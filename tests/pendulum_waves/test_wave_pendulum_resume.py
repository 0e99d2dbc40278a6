"""The fig6.23 study killed with SIGKILL mid-run resumes: only the missing chunks run, the numbers are the same."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from rigdyn.execute import Execution, LocalExecutor
from rigdyn.pendulum.study import WaveStudyConfig, run_study

CHUNK, MEMBERS = 16, 480
CONFIG = dict(cases=("a", "f"), realisations=MEMBERS, duration_s=20.0, examples=0, bootstrap=20)

SCRIPT = f"""
import sys
from pathlib import Path
from rigdyn.execute import Execution, LocalExecutor
from rigdyn.pendulum.study import WaveStudyConfig, run_study
execution = Execution(LocalExecutor(1), chunk_size={CHUNK}, stores=Path(sys.argv[1]))
run_study(WaveStudyConfig(**{CONFIG!r}), execution=execution)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL is POSIX")
def test_sigkill_mid_study_then_rerun_computes_only_the_missing_chunks(tmp_path):
    stores = tmp_path / "chunks"
    case_a = stores / "wave_pendulum.case_a"
    process = subprocess.Popen([sys.executable, "-c", SCRIPT, str(stores)], stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while len(list(case_a.glob("members-*.npz"))) < 3:
            assert process.poll() is None, process.stderr.read().decode()[-2000:]
            assert time.monotonic() < deadline, "no chunk was written within 120 s"
            time.sleep(0.01)
        process.send_signal(signal.SIGKILL)
    finally:
        process.kill()
        process.wait()
        process.stderr.close()
    finished = len(list(case_a.glob("members-*.npz")))
    assert 3 <= finished < MEMBERS // CHUNK, "the study was not killed mid-run"
    assert not (stores / "wave_pendulum.case_f").exists()

    lines = []
    resumed = run_study(WaveStudyConfig(**CONFIG), execution=Execution(LocalExecutor(2), stores=stores,
                                                                       log=lines.append))
    assert f"reusing {finished} chunks ({finished * CHUNK} of {MEMBERS} members)" in lines[0]
    assert "reusing 0 chunks" in lines[2]
    uninterrupted = run_study(WaveStudyConfig(**CONFIG), workers=2)
    xr.testing.assert_identical(resumed.drop_vars("seconds"), uninterrupted.drop_vars("seconds"))
    assert np.array_equal(resumed["rotation_number"].values, uninterrupted["rotation_number"].values)
