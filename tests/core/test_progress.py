"""Progress of long loops: a line at most every interval when standard error is a log, not a terminal."""

from __future__ import annotations

import pytest

from rigdyn.core import progress as progress_module
from rigdyn.core.progress import Progress


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def log(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> tuple[pytest.CaptureFixture[str], Clock]:
    clock = Clock()  # standard error is pytest's capture: not a terminal
    monkeypatch.setattr(progress_module.time, "monotonic", clock)
    return capsys, clock


def test_a_log_gets_a_line_per_interval_and_a_closing_line(log: tuple[pytest.CaptureFixture[str], Clock]) -> None:
    stream, clock = log
    with Progress("wait_and_act", 10_000, "member", initial=1000, every_s=60.0) as bar:
        for _ in range(9):
            clock.now += 20.0  # 180 s in all: lines after 60, 120 and 180 s, then the closing one
            bar.update(1000)
    lines = stream.readouterr().err.splitlines()
    assert lines == [
        "rigdyn: wait_and_act: 4000 of 10000 members (40 %) after 60 s",
        "rigdyn: wait_and_act: 7000 of 10000 members (70 %) after 120 s",
        "rigdyn: wait_and_act: 10000 of 10000 members (100 %) after 180 s",
        "rigdyn: wait_and_act: 10000 of 10000 members (100 %) after 180 s",
    ]


def test_a_short_loop_writes_nothing(log: tuple[pytest.CaptureFixture[str], Clock]) -> None:
    stream, clock = log
    with Progress("sweep", 4, "range") as bar:
        clock.now += 5.0
        bar.update(4)
    assert stream.readouterr().err == ""
