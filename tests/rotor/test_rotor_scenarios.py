"""The rotor scenarios: datasets, metrics and plots, and the robustness of the sweep's windows."""

import math

import matplotlib.figure
import numpy as np
import pytest

from rigdyn.scenarios import registry
from rigdyn.scenarios.base import Quantity, check_dataset
from rigdyn.scenarios.rotor_fig5_14 import (UPWARD_SEQUENCE, SweepSettings, Table53Config, grid, main_windows,
                                            run_sweeps, sweeps_dataset)
from rigdyn.analysis.bifurcation import response_windows


def run_quick(id_):
    scenario = registry.get(id_)
    ds = scenario.run(scenario.quick_config(), workers=1)
    check_dataset(ds)
    quantities = scenario.metrics(ds)
    assert quantities and all(isinstance(q, Quantity) for q in quantities.values())
    assert isinstance(scenario.plot(ds), matplotlib.figure.Figure)
    return ds, quantities


def test_linear_check_scenario_holds():
    ds, q = run_quick("rotor.linear")
    assert q["linear_max_relative_error"].ok and q["linear_max_relative_error"].reproduced < 1e-6
    assert q["first_impact_minus_grazing_rad_s"].ok


def test_fig5_14_quick_panels_classify_like_table_5_3():
    ds, q = run_quick("fig5.14")
    assert ds.sizes["panel"] == 4 and np.all(np.isfinite(ds["panel_x_r"].values))
    assert all(v.ok for v in q.values())


@pytest.mark.slow
def test_table5_3_quick_run():
    ds, q = run_quick("table5.3")
    assert {"no_impact_to_rad_s", "period2_from_rad_s", "gap_quasi_periodic_fraction"} <= set(q)
    assert set(ds["sweep"].values) == {"up", "down"}


def window_ends(**changes):
    """Window ends of the upward sweep over the thesis' windows, 0.01 rad/s apart."""
    settings = SweepSettings(lyapunov_periods=0, points_per_period=8, **changes.pop("sweep", {}))
    config = Table53Config(segments=((80.95, 85.2, 0.01),), sweep=settings, **changes)
    ds = sweeps_dataset(run_sweeps(config, grid(config.segments), "up", workers=1))
    found = main_windows(response_windows(ds["omega"].values, ds["kind"].sel(sweep="up").values,
                                          ds["period"].sel(sweep="up").values), UPWARD_SEQUENCE)
    ends = {}
    for label, w in found.items():
        ends[label] = (w.before, w.last) if w is not None else (math.nan, math.nan)
    return ends


@pytest.mark.slow
@pytest.mark.parametrize("changes", [
    {"sweep": {"rtol": 1e-9, "atol": 1e-11}},  # the integrator tolerance tightened tenfold
    {"phi0": 1.0},  # another section phase
    {"separation_rule": "contact"},  # the spec's alternative separation rule
], ids=["tolerance/10", "phi0=1", "separation=contact"])
def test_windows_move_by_no_more_than_the_sweep_step(changes):
    base, other = window_ends(), window_ends(**changes)
    for label in UPWARD_SEQUENCE:
        skip = 1 if label == "no impact" else 0  # the no-impact window has no lower end
        for a, b in zip(base[label][skip:], other[label][skip:]):
            assert abs(a - b) <= 0.01 + 1e-9, (label, base[label], other[label])
