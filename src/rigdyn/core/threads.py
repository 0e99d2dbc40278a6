"""Independent blocks of compiled work spread over Python threads.

The ensemble loops (the fixed-step engine's chunks of members, the pendulum's lane blocks) run a
compiled kernel compiled with ``nogil=True`` once per block, on a few Python threads that take the
next block as they free up. The kernel releases the GIL for the whole block, so the threads run side
by side on the cores. numba's parallel loops did the same with one more compile per function: the
loop body as a gufunc and its scheduler, 1.3 s for the fixed-step engine's and up to 3 s for a
pendulum loop, in every process with empty caches. Blocks write disjoint rows of their output
arrays, so the numbers do not depend on the number of threads or on which thread ran a block.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numba

__all__ = ["run_blocks", "thread_count"]


def thread_count(workers: int | None = None) -> int:
    """``workers``, or numba's thread count for the calling thread (what the executors set per task)."""
    return max(1, int(workers or numba.get_num_threads()))


def run_blocks(kernel: Callable[..., object], n_blocks: int, args: tuple, workers: int | None = None) -> None:
    """Call ``kernel(b, *args)`` for every block b = 0 .. n_blocks - 1, on ``workers`` threads.

    Parameters
    ----------
    kernel : compiled function (``nogil=True``)
        Runs block b and writes its results into the arrays of ``args`` (numba compiles it once, at
        the first call, whichever thread makes it).
    n_blocks : int
        Blocks to run; they are taken in order, each by the next free thread.
    args : tuple
        The other arguments, the same for every block.
    workers : int, optional
        Threads (default: :func:`thread_count`); never more than there are blocks.
    """
    threads = min(thread_count(workers), n_blocks)
    if threads <= 1:
        for b in range(n_blocks):
            kernel(b, *args)
        return
    blocks = itertools.count()  # next() on it is atomic under the GIL

    def work() -> None:
        while (b := next(blocks)) < n_blocks:
            kernel(b, *args)

    with ThreadPoolExecutor(threads) as pool:
        for future in [pool.submit(work) for _ in range(threads)]:
            future.result()
