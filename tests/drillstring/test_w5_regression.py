"""W5 members against the reference from before the engine's speed-up (w5_limit_cycles.json)."""

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from w5_limit_cycles import MEMBERS, STEP_S, limit_cycles  # noqa: E402

REFERENCE = json.loads(Path(__file__).with_name("w5_limit_cycles.json").read_text())


def test_w5_limit_cycles_are_those_of_the_reference():
    """Peak-to-peak bit speed of four W5 members at the spec's 1e-3 s step, against the values the
    engine gave before its speed-up. The tolerance is twice the largest discretisation error of those
    values (their distance to the same runs at a quarter of the step, about 1e-5 rad/s): a
    reorganised engine may move them within RK4's error at 1e-3 s, not beyond."""
    assert [tuple(m) for m in REFERENCE["provenance"]["members"]] == list(MEMBERS)
    coarse = np.array(REFERENCE["step_s"][str(STEP_S)]["peak_to_peak"])
    fine = np.array(REFERENCE["step_s"][str(STEP_S / 4)]["peak_to_peak"])
    tolerance = 2 * np.max(np.abs(coarse - fine))
    assert 1e-6 < tolerance < 1e-4  # the reference is what the docstring says it is
    now = limit_cycles()
    assert now["status"] == [0] * len(MEMBERS)
    assert np.all(np.abs(np.array(now["peak_to_peak"]) - coarse) < tolerance)
