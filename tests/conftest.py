"""Fixtures shared by the tests: the quick (and, for the slow suite, the full) `rigdyn reproduce` run.

The quick run (the reduced sizes of CI) is made once per test session into ``rigdyn-out/quick``
(``RIGDYN_QUICK_OUT`` names another folder; with ``RIGDYN_REUSE_RUN`` set, a folder that already holds a
summary.json of a quick run is reused, which is for working on the checks, not for CI). The full run
goes to ``rigdyn-out/full`` (``RIGDYN_FULL_OUT``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _reproduce(out: Path, *args: str) -> dict:
    summary = out / "summary.json"
    if summary.is_file() and json.loads(summary.read_text())["quick"] == ("--quick" in args) \
            and os.environ.get("RIGDYN_REUSE_RUN"):
        return json.loads(summary.read_text())
    summary.unlink(missing_ok=True)  # a run that fails must not leave an older summary to be read
    done = subprocess.run([sys.executable, "-m", "rigdyn", "reproduce", *args, "--out", str(out)],
                          cwd=ROOT, capture_output=True, text=True)
    sys.stdout.write(done.stdout[-4000:])
    assert summary.is_file(), f"rigdyn reproduce wrote no summary.json:\n{done.stderr[-4000:]}"
    return json.loads(summary.read_text())


@pytest.fixture(scope="session")
def quick_run() -> tuple[Path, dict]:
    out = Path(os.environ.get("RIGDYN_QUICK_OUT", ROOT / "rigdyn-out" / "quick"))
    return out, _reproduce(out, "--quick")


@pytest.fixture(scope="session")
def full_run() -> tuple[Path, dict]:
    out = Path(os.environ.get("RIGDYN_FULL_OUT", ROOT / "rigdyn-out" / "full"))
    return out, _reproduce(out)
