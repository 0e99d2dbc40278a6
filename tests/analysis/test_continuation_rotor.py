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
