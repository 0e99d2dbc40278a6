"""The two-copy rotor of rigdyn.rotor.twin: its Lyapunov exponent against the two-solve Benettin estimate
and the closed form, and its reference copy against a plain run of the rotor."""

import math

import numpy as np
import pytest

from rigdyn.analysis.bifurcation import stroboscopic_lyapunov
from rigdyn.errors import ConfigError
from rigdyn.integrate.solve import solve
from rigdyn.rotor import jeffcott_rotor, linear_steady_state, table_5_2
from rigdyn.rotor.twin import ROTOR_TWIN, TwinParams, twin_lyapunov, twin_window

STATES = ("x_r", "y_r", "vx_r", "vy_r")


def scales(params):
    return (params.gamma, params.gamma, 80 * params.gamma, 80 * params.gamma)


def settled(omega, periods=300):
    """The rotor's state and mode after ``periods`` forcing periods from the linear steady state."""
    params = table_5_2(omega=omega)
    system = jeffcott_rotor(params)
    T = 2 * math.pi / omega
    sol = solve(system, linear_steady_state(params), (0.0, periods * T), save_at=[periods * T])
    return system, sol.x[-1], system.mode_names[int(sol.mode[-1])], T


def test_no_contact_exponent_is_the_linear_maps_and_the_benettin_estimate():
    """Without contact the stroboscopic map is linear; its slowest decay is the vertical rotor mode's,
    exp(-c_ry / (2 M) T) per period. The 60-iterate estimates carry the O(1/n) error of the mean of
    an oscillating log growth, the same for both methods (same start, same perturbation)."""
    params = table_5_2(omega=75.0)
    system = jeffcott_rotor(params)
    T = 2 * math.pi / params.omega
    x0 = linear_steady_state(params)
    twin = twin_lyapunov(system, x0, T, 60, states=STATES, scales=scales(params))
    benettin = stroboscopic_lyapunov(system, x0, T, 60, states=STATES, scales=scales(params))
    assert twin == pytest.approx(benettin, rel=1e-4)
    assert twin == pytest.approx(-params.c_ry / (2 * params.M) * T, rel=0.03)


def test_impacting_orbit_exponent_matches_the_benettin_estimate():
    """On a stable period-1 impacting orbit (84 rad/s) both copies impact every period; both methods
    follow the same contracting orbit, so they agree closely."""
    system, x0, mode, T = settled(84.0)
    params = system.params
    twin = twin_lyapunov(system, x0, T, 40, mode0=mode, states=STATES, scales=scales(params))
    benettin = stroboscopic_lyapunov(system, x0, T, 40, mode0=mode, states=STATES, scales=scales(params))
    assert twin < -0.1
    assert twin == pytest.approx(benettin, rel=1e-3)


def test_window_reference_copy_is_the_rotor_run_with_its_events():
    system, x0, mode, T = settled(84.0)
    save = T * np.arange(0, 41)
    reference, lam = twin_window(system, x0, T, 40, save_at=save, mode0=mode, states=STATES,
                                 scales=scales(system.params))
    plain = solve(system, x0, (0.0, 40 * T), save_at=save, mode0=mode)
    assert reference.ok and reference.x.shape == plain.x.shape and np.array_equal(reference.mode, plain.mode)
    # the copies share steps, so the reference differs from the plain run at the tolerance level only
    assert np.max(np.abs(reference.x[:, :4] - plain.x[:, :4])) < 1e-6 * system.params.gamma
    assert np.array_equal(reference.event_guard, plain.event_guard)
    assert np.allclose(reference.event_t, plain.event_t, rtol=0, atol=1e-9)
    assert np.array_equal(reference.event_mode_after, plain.event_mode_after)
    assert lam == pytest.approx(ROTOR_TWIN(system, x0, T, 40, mode0=mode, states=STATES,
                                           scales=scales(system.params)), rel=1e-3)


def test_bad_twin_input_raises_config_error():
    with pytest.raises(ConfigError, match="d0"):
        TwinParams(d0=0.0, w_x_r=1.0)
    with pytest.raises(ConfigError, match="w_"):
        TwinParams()
    params = table_5_2()
    with pytest.raises(ConfigError, match="period"):
        twin_lyapunov(jeffcott_rotor(params), linear_steady_state(params), 0.0, 5, states=STATES)
