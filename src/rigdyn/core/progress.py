"""Progress of a long loop inside a scenario: a bar on a terminal, a line a minute in a log.

Ensemble jobs (members), sweeps (ranges) and studies (trials) report through :class:`Progress`, so
that a scenario of minutes never sits silent: on a terminal it draws a tqdm bar under the scenarios'
bar; when standard error is not a terminal (CI, a batch queue, ``2> log``) it writes one line at the
start, at most one a minute, and one at the end::

    rigdyn: wait_and_act: 3000 of 10000 members (30 %) after 61 s
"""

from __future__ import annotations

import sys
import time
from types import TracebackType

from tqdm import tqdm

__all__ = ["Progress"]

LOG_EVERY_S = 60.0  # seconds between two lines in a log


class Progress:
    """Count ``total`` units of work named ``what``; use as a context manager.

    Parameters
    ----------
    what : str
        What is being done (a job's name, "sweep ranges").
    total : int
        Units of work in all.
    unit : str
        Name of one unit ("member", "range", "trial").
    initial : int
        Units already done (reused from a store).
    every_s : float
        Seconds between two log lines when standard error is not a terminal.
    """

    def __init__(self, what: str, total: int, unit: str, *, initial: int = 0, every_s: float = LOG_EVERY_S):
        self.what, self.total, self.unit, self.every_s = what, int(total), unit, every_s
        self.done = int(initial)
        self._start = self._last = time.monotonic()
        self._bar = None
        if _terminal():
            self._bar = tqdm(total=self.total, initial=self.done, desc=what, unit=unit, file=sys.stderr, leave=False)

    def update(self, n: int = 1) -> None:
        """Record ``n`` more units done."""
        self.done += int(n)
        if self._bar is not None:
            self._bar.update(n)
            return
        now = time.monotonic()
        if now - self._last >= self.every_s:
            self._last = now
            self._line(now)

    def close(self) -> None:
        """Remove the bar, or write the closing line of a log that had progress lines."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif time.monotonic() - self._start >= self.every_s:
            self._line(time.monotonic())

    def _line(self, now: float) -> None:
        share = f" ({100 * self.done / self.total:.0f} %)" if self.total else ""
        line = f"rigdyn: {self.what}: {self.done} of {self.total} {self.unit}s{share} after {now - self._start:.0f} s"
        tqdm.write(line, file=sys.stderr)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        self.close()


def _terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # a closed or replaced stream
        return False
