"""Figs 6.16-6.17 and 6.21-6.22: quick runs, Dataset conventions, metrics decided, plots drawn."""

import matplotlib
import numpy as np
import pytest

from rigdyn.scenarios import registry
from rigdyn.testing import assert_dataset_roundtrips

matplotlib.use("Agg")

IDS = ["fig6.16", "fig6.21", "fig6.22"]


@pytest.fixture(scope="module")
def results():
    out = {}
    for id_ in IDS:
        scenario = registry.get(id_)
        ds = scenario.run(scenario.quick_config(), workers=2)
        out[id_] = (scenario, ds, scenario.metrics(ds))
    return out


@pytest.mark.parametrize("id_", IDS)
def test_dataset_conventions_and_plot(results, id_, tmp_path):
    scenario, ds, quantities = results[id_]
    assert_dataset_roundtrips(ds, tmp_path)
    claims = {name: q for name, q in quantities.items() if q.basis == "claim"}
    assert claims and all(isinstance(q.ok, bool) and q.claim for q in claims.values())
    # the caption's statement itself holds at quick sizes: a mixed response, runs that need the control
    key = "mixed_response_fraction" if id_ == "fig6.16" else "runs_rotating_only_with_control_fraction"
    assert claims[key].ok, claims[key].claim
    scenario.plot(ds)


def test_fig_6_21_and_6_22_use_their_table_6_1_cases(results):
    assert results["fig6.21"][1].attrs["p"] == 0.1774
    assert results["fig6.22"][1].attrs["p"] == 0.1984
    assert registry.get("fig6.22").Config().case == "e"


@pytest.mark.parametrize("id_", ["fig6.21", "fig6.22"])
def test_control_is_constant_or_zero_and_members_match_the_study(results, id_):
    scenario, ds, quantities = results[id_]
    assert quantities["u_constant_or_zero_max_departure"].reproduced == 0.0
    from rigdyn.pendulum.study import WaveStudyConfig, wave_case_chunk

    config = scenario.Config()
    chunk = wave_case_chunk(WaveStudyConfig(seed=config.seed).case_config(config.case), np.arange(3), config.seed)
    assert np.array_equal(chunk["rotation_controlled"], ds["rotation_number"].values[:3, 1])


def test_fig_6_16_waves_are_the_fig_6_15_scaling(results):
    _, ds, _ = results["fig6.16"]
    assert ds.attrs["forcing_amplitude_p"] == pytest.approx(0.47 / 0.271)
    assert ds["frequency"].values[0] == pytest.approx(2.0)  # the dominant component at 2 w_n
    y = ds["y"].values
    assert 4 * np.sqrt(np.sum(ds["amplitude"].values ** 2) / 2) == pytest.approx(ds.attrs["forcing_amplitude_p"])
    assert np.max(np.abs(y)) < 2.0  # Fig. 6.16's y axis
