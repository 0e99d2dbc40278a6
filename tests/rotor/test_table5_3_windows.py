"""The Table 5.3 windows pinned by tests/rotor/data/table5_3_windows.json (see its provenance): narrow
upward sweeps on every run, the full scenario under -m slow."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rigdyn.analysis.bifurcation import ResponseKind
from rigdyn.scenarios import registry
from rigdyn.scenarios.rotor_fig5_14 import Table53Config, grid, run_sweeps

REFERENCE = json.loads((Path(__file__).parent / "data" / "table5_3_windows.json").read_text())
PERIODIC = (ResponseKind.NO_IMPACT, ResponseKind.IMPACTING)
ON_GRID = 1e-9  # [rad/s] window ends are grid points, rounded to 1e-9 rad/s


@pytest.mark.parametrize("case", REFERENCE["narrow_sweeps"], ids=lambda c: "{}-{}".format(*c["segment"][:2]))
def test_narrow_upward_sweep_has_the_full_sweeps_window_ends(case):
    config = Table53Config(segments=(tuple(case["segment"]),))
    result = run_sweeps(config, grid(config.segments), "up", workers=1)["up"]
    periodic = [(w.label, w.first, w.last) for w in result.windows() if w.kind in PERIODIC]
    for label, first, last in case["windows"]:
        assert any(lab == label and math.isclose(a, first, abs_tol=ON_GRID) and math.isclose(b, last, abs_tol=ON_GRID)
                   for lab, a, b in periodic), (label, first, last, periodic)
    settled = result.sampled < config.sweep.sampling_periods
    assert np.all(result.kind[settled] <= ResponseKind.IMPACTING)  # only periodic steps settle


@pytest.mark.slow
def test_full_table5_3_run_keeps_the_windows():
    scenario = registry.get("table5.3")
    q = scenario.metrics(scenario.run(scenario.Config(), workers=2))
    for name, value in REFERENCE["up"].items():
        assert q[f"{name}_rad_s"].reproduced == pytest.approx(value, abs=ON_GRID), name
    for name, value in REFERENCE["down"].items():
        assert q[f"down_{name}_rad_s"].reproduced == pytest.approx(value, abs=ON_GRID), name
    for name, values in REFERENCE["down_chaos_decided"].items():
        got = q[f"down_{name}_rad_s"].reproduced
        assert any(math.isclose(got, v, abs_tol=ON_GRID) for v in values), (name, got, values)
    # a finite-time exponent of a gap step near the threshold may fall either side: allow two of the 32
    chaotic = q["gap_chaotic_fraction"].reproduced
    assert abs(chaotic - REFERENCE["gap_chaotic_fraction"]) <= 2 / REFERENCE["gap_steps"] + 1e-12
    assert q["gap_chaotic_fraction"].ok
