"""Scale-out and resilience: ensembles as jobs of chunks, run in-process or on Dask, stored resumably.

A :class:`Job` is a config, a seed, a member count and a pure ``run_chunk(config, members, seed)``.
:func:`run_job` cuts it into chunks, runs them on an executor (:class:`LocalExecutor`: compiled
threads in this process; :class:`DaskExecutor`: a ``dask.distributed`` cluster), writes each finished
chunk to a :class:`ChunkStore` and, when rerun into the same folder, computes only what is missing.
The results are bitwise the same for any chunking, thread count or executor. Scenarios receive an
:class:`Execution` (executor, chunk size, store folder) from the command line. See docs/scale-out.md.

    from rigdyn.execute import Job, run_job, LocalExecutor, DaskExecutor
    from rigdyn.execute import Axis, parameter_map_job, map_dataset, plot_map
"""

from rigdyn.execute.context import Execution, ExecutorChoice, check_out_folder, figure_png, run_scenario
from rigdyn.execute.job import Job, compute_chunk, simulate_members, task_threads
from rigdyn.execute.local import LocalExecutor
from rigdyn.execute.parameter_map import Axis, ParameterMapConfig, map_dataset, parameter_map_job, plot_map
from rigdyn.execute.runner import ChunkDone, Executor, JobResult, run_job
from rigdyn.execute.store import ChunkStore

__all__ = [
    "Axis", "ChunkDone", "ChunkStore", "DaskExecutor", "Execution", "Executor", "ExecutorChoice", "Job",
    "JobResult", "LocalExecutor", "ParameterMapConfig", "check_out_folder", "compute_chunk", "figure_png",
    "map_dataset", "parameter_map_job", "plot_map", "run_job", "run_scenario", "simulate_members", "task_threads",
]


def __getattr__(name: str):
    # dask is an optional extra: import it only when its executor is asked for
    if name == "DaskExecutor":
        from rigdyn.execute.dask import DaskExecutor

        return DaskExecutor
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
