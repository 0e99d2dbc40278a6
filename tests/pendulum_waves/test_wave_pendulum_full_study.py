"""Slow: the full Fig. 6.23 study (6 x 1000 x 2 runs of 100 s) and the step-size robustness of its statistics."""

import numpy as np
import pytest

from rigdyn.pendulum.study import WaveStudyConfig, wave_case_chunk
from rigdyn.scenarios import registry


@pytest.mark.slow
def test_full_study_controlled_pdf_lies_to_the_right_and_gains_most_at_low_p():
    scenario = registry.get("fig6.23")
    ds = scenario.run(WaveStudyConfig(), workers=2)
    q = scenario.metrics(ds)
    for case in "abcdef":
        assert q[f"case_{case}_mean_R_controlled"].ok and q[f"case_{case}_fraction_R_gt_half_controlled"].ok
        assert np.all(ds["status"].sel(case=case).values == 0)
    assert q["controller_shifts_pdf_right_cases"].ok
    assert q["improvement_larger_at_low_p"].ok


@pytest.mark.slow
def test_halving_the_step_changes_runs_but_not_the_statistics():
    members = np.arange(400)
    coarse = WaveStudyConfig().case_config("d")
    fine = coarse.model_copy(update={"step_s": 5e-4})
    a, b = (wave_case_chunk(c, members, 6023) for c in (coarse, fine))
    assert np.mean(a["rotation_controlled"] != b["rotation_controlled"]) > 0.5  # chaos: single runs differ
    for name in ("rotation_uncontrolled", "rotation_controlled", "effort"):
        diff = a[name].mean() - b[name].mean()
        se = np.hypot(a[name].std(ddof=1), b[name].std(ddof=1)) / np.sqrt(members.size)
        assert abs(diff) < 3 * se, name
