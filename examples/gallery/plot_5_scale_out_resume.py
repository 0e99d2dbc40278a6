"""
Scale-out: an ensemble job with a chunk store, interrupted and resumed
======================================================================

An ensemble in rigdyn is a job: a config, a master seed, a member count and a pure function that
computes any range of members (``docs/scale-out.md``). :func:`rigdyn.execute.run_job` cuts it into
chunks, runs them on an executor and writes each finished chunk to a store; run again into the same
folder, it computes only the chunks that are missing, and the result is bitwise the one of an
uninterrupted run.

The job here is the driven pendulum's Monte Carlo (600 members from random initial states, each
labelled oscillating, rotating forwards or rotating backwards at the end). The first run is stopped
after two chunks; the second finishes it.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from rigdyn.examples.driven_pendulum_jobs import PendulumEnsembleConfig, monte_carlo_job
from rigdyn.execute import LocalExecutor, run_job

job = monte_carlo_job(PendulumEnsembleConfig(duration_s=60.0, window_s=20.0), members=600, seed=1)


class Interrupted(Exception):
    """Stands for Ctrl-C or a lost machine in the middle of a run."""


def stop_after_two(done):
    """Called after each stored chunk: stop the run once 200 members are in the store."""
    if done.computed_members >= 200:
        raise Interrupted


with tempfile.TemporaryDirectory() as folder:
    store = Path(folder) / "mc"
    try:
        run_job(job, executor=LocalExecutor(2), store=store, chunk_size=100, log=print, on_chunk=stop_after_two)
    except Interrupted:
        print("interrupted; in the store:", sorted(p.name for p in store.glob("members-*.npz")))

    resumed = run_job(job, executor=LocalExecutor(2), store=store, chunk_size=100, log=print)
    print(f"reused {resumed.reused_members} members, computed {resumed.computed_members}")

    # the same job from scratch, in memory and in other chunks: the same bits
    fresh = run_job(job, executor=LocalExecutor(2), chunk_size=250, log=print)
    print("identical to an uninterrupted run:",
          all(np.array_equal(resumed.arrays[k], fresh.arrays[k]) for k in fresh.arrays))
    ds = resumed.to_dataset()

# %%
# The result
# ----------
# ``to_dataset()`` gives the members' arrays with units and long names; the label of each member
# against its initial state.

fig, ax = plt.subplots(figsize=(6, 3.5))
names = {0: "oscillating", 1: "rotating forwards", 2: "rotating backwards", -1: "unclassified"}
for label, name in names.items():
    pick = ds["label"].values == label
    if pick.any():
        ax.scatter(ds["theta0"].values[pick], ds["omega0"].values[pick], s=6, label=f"{name} ({pick.sum()})")
ax.set(xlabel=f"theta0 [{ds['theta0'].attrs['units']}]", ylabel=f"omega0 [{ds['omega0'].attrs['units']}]",
       title="driven pendulum, 600 members")
ax.legend(fontsize="small", loc="upper right")
plt.show()
