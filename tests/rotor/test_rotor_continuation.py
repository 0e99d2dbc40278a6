"""continuation.rotor on the quick run: its branches against their own multipliers, its located period
doubling against orbits solved on either side, and the window ends' convention."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from rigdyn.analysis.bifurcation import ResponseKind, Window
from rigdyn.analysis.continuation import periodic_orbit
from rigdyn.integrate.solve import solve
from rigdyn.rotor import jeffcott_rotor, linear_steady_state
from rigdyn.scenarios.rotor_sweep_continuation import ROTOR_STATES, _end, _start
from rigdyn.scenarios.rotor_common import RotorConfig


@pytest.fixture(scope="module")
def ds(quick_run) -> xr.Dataset:
    out, summary = quick_run
    assert summary["scenarios"]["continuation.rotor"]["status"] == "ok", summary["scenarios"]["continuation.rotor"]
    with xr.open_dataset(out / "continuation.rotor.nc") as data:
        return data.load()


def test_stability_is_the_multipliers(ds) -> None:
    stable, mult = ds["branch_stable"].values, ds["branch_max_multiplier"].values
    assert np.all(stable == (mult < 1.0))
    assert np.any(stable) and np.any(~stable)


def test_each_located_point_lies_on_its_branch(ds) -> None:
    assert ds.sizes["special"] > 0
    for b, omega in zip(ds["special_branch"].values, ds["special_omega"].values):
        on = ds["branch_omega"].values[ds["branch_index"].values == b]
        step = np.max(np.abs(np.diff(on)))  # a fold is the branch's extreme: it may lie past its points
        assert on.min() - step <= omega <= on.max() + step


def test_the_period_one_branch_loses_stability_at_its_located_period_doubling(ds) -> None:
    """Orbits solved 0.01 rad/s on either side of the located period doubling: stable above, with a
    multiplier near -1 on both sides, unstable below."""
    label = ds["branch_label"].values
    period_one = np.unique(ds["branch_index"].values[label == "period-1 impacting"])
    pd = [w for b, k, w in zip(ds["special_branch"].values, ds["special_kind"].values, ds["special_omega"].values)
          if k == "period doubling" and b in period_one and 83.0 < w < 84.5]
    assert pd, "no period doubling located on the period-1 branch"
    rig = RotorConfig().params()
    above = rig.replace(omega=pd[0] + 0.01)
    system = jeffcott_rotor(above)
    T = 2 * math.pi / above.omega
    settled = solve(system, linear_steady_state(above), (0.0, 400 * T), save_at=[400 * T])
    mode = system.mode_names[int(settled.mode[-1])]
    # the state at t = 400 T is the orbit's at the forcing's phase 0, which t0 = 0 is at any speed
    found = {"above": periodic_orbit(system, settled.x[-1], T, unknowns=ROTOR_STATES, mode0=mode)}
    # below, the period-1 orbit is unstable: Newton from the orbit above, at the same phase
    below = jeffcott_rotor(rig.replace(omega=pd[0] - 0.01))
    found["below"] = periodic_orbit(below, found["above"].x0, 2 * math.pi / (pd[0] - 0.01),
                                    unknowns=ROTOR_STATES, mode0=mode)
    for orbit in found.values():
        assert orbit.converged and orbit.n_events == 2
        assert np.min(np.abs(orbit.multipliers + 1.0)) < 0.1
    assert found["above"].stable and not found["below"].stable


def test_a_window_end_lies_midway_between_its_step_and_the_neighbour() -> None:
    w = Window("period-1 impacting", ResponseKind.IMPACTING, 1, 3, 7, 83.81, 85.12, 83.80, 85.13)
    assert _start(w) == pytest.approx(83.805) and _end(w) == pytest.approx(85.125)
    edge = Window("no impact", ResponseKind.NO_IMPACT, 1, 0, 3, 80.0, 81.04, math.nan, math.nan)
    assert _start(edge) == 80.0 and _end(edge) == 81.04
