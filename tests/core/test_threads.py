"""rigdyn.core.threads.run_blocks: every block exactly once, on any number of threads."""

import threading

import numba
import numpy as np
import pytest

from rigdyn.core.threads import run_blocks, thread_count


@numba.njit(nogil=True)
def _fill(b, width, out, calls):
    for i in range(b * width, min(out.shape[0], (b + 1) * width)):
        out[i] = b
    calls[b] += 1


@pytest.mark.parametrize("workers", [1, 2, 3, 8])
@pytest.mark.parametrize("n_blocks", [0, 1, 7])
def test_every_block_runs_once_whatever_the_threads(workers, n_blocks):
    width = 5
    out = np.full(n_blocks * width, -1, np.int64)
    calls = np.zeros(n_blocks, np.int64)
    run_blocks(_fill, n_blocks, (width, out, calls), workers)
    assert np.array_equal(calls, np.ones(n_blocks, np.int64))
    assert np.array_equal(out, np.repeat(np.arange(n_blocks), width))


def test_blocks_run_on_several_threads():
    seen, barrier = set(), threading.Barrier(2, timeout=10)

    def kernel(b):
        seen.add(threading.get_ident())
        barrier.wait()  # both blocks must be running at once for either to return

    run_blocks(kernel, 2, (), 2)
    assert len(seen) == 2


def test_an_error_in_a_block_reaches_the_caller():
    def kernel(b):
        if b == 3:
            raise ValueError("block 3")

    with pytest.raises(ValueError, match="block 3"):
        run_blocks(kernel, 6, (), 2)


def test_thread_count_defaults_to_numba_setting():
    assert thread_count(3) == 3
    assert thread_count() == numba.get_num_threads()
