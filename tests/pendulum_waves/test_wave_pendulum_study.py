"""The Monte-Carlo study: jobs by member, chunking invariance, summaries, the fig6.23 Dataset and metrics."""

import matplotlib
import numpy as np
import pytest
import xarray as xr

from rigdyn.execute import Execution, LocalExecutor, run_job
from rigdyn.pendulum.study import WaveStudyConfig, case_job, case_summary, run_study, wave_case_chunk
from rigdyn.scenarios import registry
from rigdyn.testing import assert_dataset_roundtrips

matplotlib.use("Agg")

SMALL = WaveStudyConfig(realisations=24, duration_s=20.0, examples=1, bootstrap=20, record_every=200)


def test_a_chunk_is_the_same_whatever_the_split():
    config = SMALL.case_config("c")
    whole = wave_case_chunk(config, np.arange(20), 5)
    halves = [wave_case_chunk(config, np.arange(0, 7), 5), wave_case_chunk(config, np.arange(7, 20), 5)]
    for name, values in whole.items():
        assert np.array_equal(values, np.concatenate([h[name] for h in halves])), name


def test_job_members_are_realisations_with_both_variants():
    job = case_job(SMALL.case_config("d"), 40, seed=3)
    result = run_job(job, executor=LocalExecutor(2), chunk_size=16)
    r_u, r_c = result["rotation_uncontrolled"], result["rotation_controlled"]
    assert r_u.shape == r_c.shape == (40,) and np.all(result["status_controlled"] == 0)
    assert np.all(result["effort"] >= 0) and np.all(result["pushes"] <= result["decisions"])
    # the controlled run integrates more: every push repeats its peak-to-valley interval
    assert np.all(result["steps_controlled"] >= result["steps_uncontrolled"])
    assert job.name == "wave_pendulum.case_d"


def test_case_summary_intervals_on_known_samples():
    r_u = np.linspace(0.0, 0.4, 401)  # mean 0.2 exactly
    r_c = r_u + 0.5
    s = case_summary(r_u, r_c, np.full(401, 0.02))
    assert s["fraction_R_gt_half"][0][0] == 0.0 and s["fraction_R_gt_half"][1][0] == pytest.approx(np.mean(r_c > 0.5))
    assert s["gain_mean_R"] == pytest.approx((0.5, 0.5, 0.5))
    low, high = s["mean_R"][0][1:]
    assert low < 0.2 < high and high - low < 0.03
    assert s["mean_effort"] == pytest.approx((0.02, 0.02, 0.02))


@pytest.fixture(scope="module")
def study():
    scenario = registry.get("fig6.23")
    ds = scenario.run(SMALL, workers=2)
    return scenario, ds


def test_fig_6_23_dataset_conventions_metrics_and_plot(study, tmp_path):
    scenario, ds = study
    assert_dataset_roundtrips(ds, tmp_path)
    q = scenario.metrics(ds)
    for case in "abcdef":
        for name in ("mean_R_uncontrolled", "mean_R_controlled", "fraction_R_gt_half_uncontrolled",
                     "fraction_R_gt_half_controlled", "mean_effort"):
            assert q[f"case_{case}_{name}"].basis == "claim" and isinstance(q[f"case_{case}_{name}"].ok, bool)
            assert "reduced run: 24 realisations per case, 20 s" in q[f"case_{case}_{name}"].claim
    assert {"controller_shifts_pdf_right_cases", "improvement_larger_at_low_p", "effort_falls_as_p_rises"} <= set(q)
    assert ds.attrs["seed"] == SMALL.seed and ds.attrs["phase_stream"] == 6013
    scenario.plot(ds)


def test_summaries_agree_with_the_member_arrays(study):
    _, ds = study
    r = ds["rotation_number"].sel(case="a")
    assert float(ds["mean_R"].sel(case="a", variant="controlled", statistic="estimate")) == pytest.approx(
        float(r.sel(variant="controlled").mean()))
    fraction = float((r.sel(variant="uncontrolled") > 0.5).mean())
    assert float(ds["fraction_R_gt_half"].sel(case="a", variant="uncontrolled", statistic="estimate")) == fraction
    widths = np.diff(ds["R_edges"].values)
    density = ds["R_histogram_density"].sel(case="a", variant="controlled").values
    inside = float(((r.sel(variant="controlled") >= 0) & (r.sel(variant="controlled") <= ds["R_edges"][-1])).mean())
    assert np.sum(density * widths) == pytest.approx(inside)
    examples = ds["example_theta"].sel(case="a", example=0)
    final = examples.isel(time=-1).values  # the example is member 0 run again: the same numbers as the job's
    theta0 = float(ds["theta0"].sel(case="a", member=0))
    tau2 = float(ds.attrs["duration_tau"])
    assert np.abs(final - theta0) / (2 * tau2) == pytest.approx(ds["rotation_number"].sel(case="a", member=0).values)


def test_rerun_into_the_same_store_reuses_every_chunk(tmp_path):
    config = WaveStudyConfig(cases=("b",), realisations=32, duration_s=10.0, examples=0, bootstrap=20)
    lines = []
    execution = Execution(LocalExecutor(2), chunk_size=8, stores=tmp_path, log=lines.append)
    first = run_study(config, execution=execution)
    again = run_study(config, execution=execution)
    assert "reusing 4 chunks (32 of 32 members)" in lines[-2] and "0 computed" in lines[-1]
    xr.testing.assert_identical(first.drop_vars("seconds"), again.drop_vars("seconds"))
