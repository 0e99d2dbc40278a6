"""The chunk planner: gaps left by a store, fixed and measured chunk sizes."""

import pytest

from rigdyn.execute.chunking import OVERHEAD_FRACTION, TASK_SECONDS, ChunkPlanner, gaps


def test_gaps_are_the_complement_of_the_finished_ranges():
    assert gaps(10, []) == [(0, 10)]
    assert gaps(10, [(3, 5), (0, 2), (8, 10)]) == [(2, 3), (5, 8)]
    assert gaps(10, [(0, 10)]) == []


def _drain(planner):
    out = []
    while (chunk := planner.next()) is not None:
        out.append(chunk)
    return out


def test_fixed_chunk_size_covers_every_gap_without_crossing_it():
    planner = ChunkPlanner([(0, 25), (30, 35)], slots=2, overhead_s=0.01, chunk_size=10)
    assert _drain(planner) == [(0, 10), (10, 20), (20, 25), (30, 35)]


def test_measured_chunk_size_bounds_the_overhead_and_keeps_slots_busy():
    planner = ChunkPlanner([(0, 1_000_000)], slots=4, overhead_s=0.01)
    first = planner.next()
    assert first[1] - first[0] <= 64  # a probe
    planner.record(64, 64 * 1e-3)  # 1 ms per member
    size = planner.size()
    assert size * 1e-3 >= planner.overhead_s / OVERHEAD_FRACTION  # overhead below 2 % of the task
    assert size == pytest.approx(TASK_SECONDS / 1e-3)
    planner.record(10, 10.0)  # a slow chunk (compilation) does not shrink later chunks
    assert planner.size() == size
    tail = ChunkPlanner([(0, 100)], slots=4, overhead_s=1e-6)
    tail.record(1, 1e-4)
    assert tail.size() == 13  # ceil(100 / (2 slots' worth)): the end is shared out, not one task
    members = sum(stop - start for start, stop in _drain(tail))
    assert members == 100


def test_overhead_wins_over_balance_when_members_are_cheap():
    planner = ChunkPlanner([(0, 100)], slots=4, overhead_s=1e-4)
    planner.record(1, 1e-4)
    assert planner.size() == 50  # 13 members would spend 8 % of each task on overhead
