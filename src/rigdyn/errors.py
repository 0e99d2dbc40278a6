"""Errors raised at rigdyn's boundaries and the status codes that runs end with.

Bad input raises :class:`ConfigError` (a ``ValueError``) whose message is one line naming the field,
the value given and what is allowed. A run that fails numerically does not raise: it ends with a
:class:`Status` other than ``SUCCESS``, and each status carries the remedy in its message.
"""

from __future__ import annotations

import enum


class RigdynError(Exception):
    """Base of rigdyn's own exceptions."""


class ConfigError(RigdynError, ValueError):
    """A configuration field or argument has a value that is not allowed.

    Parameters
    ----------
    field : str
        Dotted name of the field (``"solver.rtol"``, ``"--workers"``).
    value : object
        The value that was given.
    allowed : str
        What would have been accepted (``"a number > 0"``, ``"one of fig4.3, fig4.8"``).
    """

    def __init__(self, field: str, value: object, allowed: str):
        self.field, self.value, self.allowed = field, value, allowed
        super().__init__(f"{field}: got {value!r}; allowed: {allowed}")


class Status(enum.IntEnum):
    """How a run ended. Compiled kernels return the integer; messages say what to do."""

    SUCCESS = 0
    TERMINATED = 1
    EVENT_CAP = 2
    NON_FINITE = 3
    STEP_TOO_SMALL = 4
    MAX_STEPS = 5
    NO_CONVERGENCE = 6
    DELAY_OUT_OF_RANGE = 7

    @property
    def message(self) -> str:
        return _MESSAGES[self]

    @property
    def ok(self) -> bool:
        return self in (Status.SUCCESS, Status.TERMINATED)


_MESSAGES = {
    Status.SUCCESS: "reached the end of the time span",
    Status.TERMINATED: "stopped at a terminal event",
    Status.EVENT_CAP: "too many events per unit time, or a guard crossed again in its direction within "
    "the nudge after its reset (chattering or Zeno behaviour, e.g. a ball bouncing to rest); the run "
    "ends at the last event it resolved. Add a mode that holds the state (rest, sticking) entered "
    "by the reset below a threshold, or raise max_event_rate if the events are real",
    Status.NON_FINITE: "the state became non-finite; reduce the step or check the parameters",
    Status.STEP_TOO_SMALL: "the step size fell below its minimum; loosen the tolerances or check for a "
    "discontinuity that is not declared as a guard",
    Status.MAX_STEPS: "the step limit was reached before the end of the time span; raise max_steps",
    Status.NO_CONVERGENCE: "an iteration (Newton, shooting, root finding) did not converge",
    Status.DELAY_OUT_OF_RANGE: "a lag was shorter than the step or longer than max_lag; reduce the "
    "step or raise the system's max_lag",
}
