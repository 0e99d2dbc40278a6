"""The wave scenarios (Figs 6.11-6.15): quick runs, Dataset conventions and the thesis numbers."""

import matplotlib
import pytest

from rigdyn.scenarios import registry
from rigdyn.testing import assert_dataset_roundtrips

matplotlib.use("Agg")

IDS = ["fig6.11", "fig6.12", "fig6.13", "fig6.15"]


@pytest.fixture(scope="module")
def results():
    out = {}
    for id_ in IDS:
        scenario = registry.get(id_)
        ds = scenario.run(scenario.quick_config(), workers=1)
        out[id_] = (scenario, ds, scenario.metrics(ds))
    return out


@pytest.mark.parametrize("id_", IDS)
def test_dataset_conventions_and_plot(results, id_, tmp_path):
    scenario, ds, quantities = results[id_]
    assert_dataset_roundtrips(ds, tmp_path)
    assert quantities and all(q.ok is not None for q in quantities.values())
    scenario.plot(ds)


def test_fig_6_11_peaks(results):
    quantities = results["fig6.11"][2]
    for label in ["1e-4", "1e-3", "1e-2", "1e-1"]:
        assert quantities[f"peak_frequency_hs_{label}_rad_s"].ok


def test_fig_6_13_peaks_are_periodogram_bins(results):
    q = results["fig6.13"][2]
    assert not q["analytic_peak_rad_s"].ok  # 1.2854 is not the thesis' 1.1937 ...
    assert q["periodogram_peak_rad_s"].ok  # ... the 0.19 Hz bin of 0:0.01:100 is
    assert q["periodogram_peak_spread_rad_s"].ok
    assert q["scaled_peak_rad_s"].reproduced == pytest.approx(12.0332, abs=1e-4)
    assert q["scaled_periodogram_peak_rad_s"].ok
    assert q["band_energy_share_error"].ok


def test_fig_6_12_and_6_15_claims(results):
    for id_ in ("fig6.12", "fig6.15"):
        failed = [name for name, q in results[id_][2].items() if not q.ok]
        assert failed == ([] if id_ == "fig6.12" else ["dominant_component_rad_s"])
