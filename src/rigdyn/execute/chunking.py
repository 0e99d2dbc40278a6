"""Which members go into the next task: the gaps a store leaves, cut into chunks.

With a chunk size given, every chunk has that many members (the last of a gap fewer). Without one,
the planner measures: the first chunks are small probes, and once the time per member is known a
chunk holds enough members that the executor's per-task overhead is below ``OVERHEAD_FRACTION`` of
the task, aims at tasks of about ``TASK_SECONDS`` (short enough that a killed worker or a killed job
loses little), and shrinks towards the end so that every slot stays busy. The chunking never changes
the results: each member is a pure function of (config, member index, seed).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable

__all__ = ["ChunkPlanner", "gaps"]

OVERHEAD_FRACTION = 0.02  # per-task overhead below 2 % of the task's time
TASK_SECONDS = 2.0  # a task's target duration [s]
PROBE_MEMBERS_PER_THREAD = 64  # the engine's own parallel chunk: fewer would idle threads


def gaps(members: int, finished: Iterable[tuple[int, int]]) -> list[tuple[int, int]]:
    """Member ranges ``[start, stop)`` of ``range(members)`` not covered by ``finished`` (sorted)."""
    out, at = [], 0
    for start, stop in sorted(finished):
        if start > at:
            out.append((at, start))
        at = max(at, stop)
    if at < members:
        out.append((at, members))
    return out


class ChunkPlanner:
    """Hands out the next member range to compute.

    Parameters
    ----------
    missing : list of (int, int)
        Member ranges still to compute (from :func:`gaps`).
    slots : int
        Tasks the executor runs at once.
    overhead_s : float
        The executor's cost per task beyond the computation itself [s].
    chunk_size : int, optional
        Fixed members per chunk; None chooses from measured times.
    threads : int
        Threads each task uses (a probe gives each of them some members).
    """

    def __init__(self, missing: list[tuple[int, int]], *, slots: int, overhead_s: float,
                 chunk_size: int | None = None, threads: int = 1):
        self._gaps = deque(missing)
        self.remaining = sum(stop - start for start, stop in missing)
        self.slots, self.overhead_s, self.chunk_size = max(1, slots), overhead_s, chunk_size
        self._probe = max(1, min(PROBE_MEMBERS_PER_THREAD * threads, math.ceil(self.remaining / (8 * self.slots))))
        self.member_seconds: float | None = None  # the best time per member seen [s]

    def next(self) -> tuple[int, int] | None:
        """The next range ``[start, stop)``, or None when everything has been handed out."""
        if not self._gaps:
            return None
        start, stop = self._gaps.popleft()
        end = min(stop, start + self.size())
        if end < stop:
            self._gaps.appendleft((end, stop))
        self.remaining -= end - start
        return start, end

    def record(self, members: int, seconds: float) -> None:
        """Learn from a finished chunk; the fastest one counts (the first pays for compilation)."""
        if members > 0 and seconds > 0:
            per_member = seconds / members
            self.member_seconds = min(per_member, self.member_seconds or per_member)

    def size(self) -> int:
        """Members in the next chunk."""
        if self.chunk_size is not None:
            return self.chunk_size
        if self.member_seconds is None:
            return self._probe
        low = math.ceil(self.overhead_s / (OVERHEAD_FRACTION * self.member_seconds))
        target = math.ceil(TASK_SECONDS / self.member_seconds)
        balance = math.ceil(self.remaining / (2 * self.slots))
        return max(1, low, min(target, balance))
