"""The general continuation on the rotor: the no-impact orbit followed in spin speed up to its grazing."""

from __future__ import annotations

import math

import numpy as np

from rigdyn.analysis.continuation import continue_orbit
from rigdyn.rotor.linear import grazing_frequency, linear_steady_state
from rigdyn.rotor.model import jeffcott_rotor
from rigdyn.rotor.presets import table_5_2


def test_the_no_impact_branch_grazes_at_the_closed_form_speed() -> None:
    params = table_5_2(omega=78.0)
    branch = continue_orbit(jeffcott_rotor(params), linear_steady_state(params), "omega",
                            period=lambda s: 2 * math.pi / s.params.omega, bounds=(78.0, 82.0),
                            unknowns=[0, 1, 2, 3], step=0.05, max_points=60, unit="rad/s")
    # the rotor's states (x_r, y_r and their rates) are periodic; the relaxed ring's clock is not solved for
    assert branch.grazings, "no grazing located on the way to 82 rad/s"
    located = branch.grazings[0].parameter
    assert abs(located - grazing_frequency(params)) < 1e-4  # issue acceptance: 1e-4 rad/s
    no_impact = branch.grazings[0].orbit
    assert no_impact.n_events == 0 and np.all(np.abs(no_impact.multipliers) < 1)  # a stable no-contact orbit


def test_the_impacting_orbit_monodromy_matches_finite_differences_of_the_flow() -> None:
    """Period-1 impacting orbit at 85 rad/s (one impact and one separation per period): the monodromy
    assembled from the segments' variational flows and the two saltation matrices against central
    differences of the event-accurate flow (issue acceptance: 1e-6)."""
    from rigdyn.analysis.continuation import monodromy, periodic_orbit
    from rigdyn.integrate.solve import solve

    params = table_5_2(omega=85.0)
    system = jeffcott_rotor(params)
    T = 2 * math.pi / params.omega
    t0 = 300 * T
    settled = solve(system, linear_steady_state(params), (0.0, t0), save_at=[t0])
    mode = system.mode_names[int(settled.mode[-1])]
    orbit = periodic_orbit(system, settled.x[-1], T, t0=t0, unknowns=[0, 1, 2, 3], mode0=mode)
    assert orbit.converged and orbit.n_events == 2 and orbit.stable
    m, _ = monodromy(system, orbit.x0, T, t0=t0, mode0=mode)

    def flow(x):
        return solve(system, x, (t0, t0 + T), save_at=[t0 + T], rtol=1e-12, atol=1e-14, event_tol=1e-14,
                     mode0=mode).x[-1]

    columns = []
    for i in range(4):
        h = np.zeros(orbit.x0.size)
        h[i] = 1e-5 * abs(orbit.x0[i])
        columns.append((flow(orbit.x0 + h) - flow(orbit.x0 - h))[:4] / (2 * h[i]))
    fd = np.column_stack(columns)
    assert np.max(np.abs(m[:4, :4] - fd)) / np.max(np.abs(fd)) < 1e-6
