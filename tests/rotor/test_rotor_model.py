"""The hybrid rotor model: closed-form linear regime, grazing, event physics, and scipy as a cross-check."""

import math

import numpy as np
import pytest

import scipy_rotor
from rigdyn.errors import ConfigError, Status
from rigdyn.integrate.solve import solve
from rigdyn.rotor import (RotorParams, grazing_frequency, jeffcott_rotor, linear_amplitudes, linear_response,
                          linear_steady_state, max_radius, ring_and_force, table_5_2)
from rigdyn.rotor.contact import contact_kinematics

P = table_5_2()
SYSTEM = jeffcott_rotor(P)


def test_table_5_2_preset():
    assert P.k_r == 9.11e4 and P.c_sy == 392.26 and P.gamma == 5e-4 and P.eps_y == -1.9e-4
    assert math.isclose(P.unbalance, 9.5e-4, rel_tol=1e-12)  # m rho = 0.038 * 0.025 kg m (spec)


@pytest.mark.parametrize("omega", [40.0, 75.51, 81.0])
def test_no_contact_response_is_the_closed_form_ellipse(omega):
    p = P.replace(omega=omega)
    ax, ay = linear_amplitudes(p)
    force = p.unbalance * omega ** 2  # the spec's amplitude formula, written out independently
    assert math.isclose(ax, force / math.hypot(p.k_r - p.M * omega ** 2, p.c_rx * omega), rel_tol=1e-13)
    assert math.isclose(ay, force / math.hypot(p.k_r - p.M * omega ** 2, p.c_ry * omega), rel_tol=1e-13)
    T = 2 * math.pi / omega
    t = np.linspace(0, 20 * T, 2001)
    sol = solve(SYSTEM.with_params(p), linear_steady_state(p), (0, t[-1]), save_at=t, rtol=1e-11, atol=1e-15)
    assert sol.status == Status.SUCCESS and np.all(sol.mode == 0) and sol.event_t.size == 0
    scale = np.array([ax, ay, ax * omega, ay * omega])
    assert np.max(np.abs(sol.x[:, :4] - linear_response(p, t)) / scale) < 1e-6


def test_grazing_frequency_separates_free_orbits_from_impacting_ones():
    w_g = grazing_frequency(P)
    assert math.isclose(max_radius(P.replace(omega=w_g)), P.gamma, rel_tol=1e-12)
    for omega, impacts in ((w_g - 0.01, False), (w_g + 0.01, True)):
        p = P.replace(omega=omega)
        T = 2 * math.pi / omega
        sol = solve(SYSTEM.with_params(p), linear_steady_state(p), (0, 20 * T), save_at=[20 * T])
        assert (sol.event_t.size > 0) == impacts


def steady_impacting(omega=84.5, periods=300):
    p = P.replace(omega=omega)
    T = 2 * math.pi / omega
    sol = solve(SYSTEM.with_params(p), linear_steady_state(p), (0, periods * T), save_at=[periods * T])
    return p, T, sol


def test_impacts_and_separations_obey_the_switching_conditions():
    p, T, sol = steady_impacting()
    system = SYSTEM.with_params(p)
    assert sol.status == Status.SUCCESS
    impact, separation = sol.event_guard == 0, sol.event_guard == 1
    assert impact.sum() >= 250 and abs(impact.sum() - separation.sum()) <= 1
    # the rotor state is continuous across every switch (section 5.4.2)
    assert np.array_equal(sol.event_x_before[:, :4], sol.event_x_after[:, :4])
    dx = np.empty(7)
    for xb, xa, k, m in zip(sol.event_x_before, sol.event_x_after, sol.event_guard, sol.event_mode_after):
        if k == 0 and m == 1:
            # Eq. 5.4 transversality: the gap closes (dD/dt > 0), and the ring jumps onto the circle
            system.modes[0].rhs(0.0, xb, np.zeros(1), p.to_array(), dx)
            ring = ring_and_force(xb[None], np.array([0]), p)[0]
            assert (xb[0] - ring[0]) * xb[2] + (xb[1] - ring[1]) * xb[3] > 0
            assert math.isclose(math.hypot(xa[0] - xa[4], xa[1] - xa[5]), p.gamma, rel_tol=1e-12)
        if k == 1:
            # Eq. 5.5: the force has fallen to zero (to the event tolerance) and the ring starts relaxing
            fn = contact_kinematics(*xb[:4], p.k_sx, p.k_sy, p.c_sx, p.c_sy, p.gamma)[4]
            assert abs(fn) < 1e-6 and xa[6] == 0.0


def test_matches_scipy_solve_ivp_with_events():
    p, T, sol0 = steady_impacting()
    x0 = sol0.x[-1]
    assert sol0.mode[-1] == 0  # starts in free flight with the ring relaxed
    t_end = 4 * T
    ours = solve(SYSTEM.with_params(p), x0, (0, t_end), save_at=[t_end], rtol=1e-11, atol=1e-15)
    times, kinds, y, mode = scipy_rotor.run(p, x0[:4], t_end, ring0=x0[4:6], t_sep=-x0[6])
    assert [("impact", "separation")[k] for k in ours.event_guard] == kinds
    assert np.max(np.abs(ours.event_t - times)) < 1e-9
    assert np.allclose(ours.x[-1, :4], y, rtol=0, atol=np.array([1e-11, 1e-11, 1e-9, 1e-9]))


def test_separation_rules_agree_on_a_periodic_impacting_orbit():
    """Both rules of the spec give the same steady period-1 orbit to 1e-5 of its scale (gamma, gamma
    omega): they differ only in the microseconds after each separation."""
    finals = []
    for rule in (0.0, 1.0):
        p = P.replace(omega=84.5, separation_rule=rule)
        T = 2 * math.pi / p.omega
        sol = solve(SYSTEM.with_params(p), linear_steady_state(p), (0, 300 * T), save_at=[300 * T])
        assert sol.status == Status.SUCCESS
        finals.append(sol.x[-1, :4])
        assert np.count_nonzero(sol.event_guard == 0) in (299, 300)  # one impact per period
    scale = np.array([1, 1, p.omega, p.omega]) * p.gamma
    assert np.max(np.abs(finals[0] - finals[1]) / scale) < 1e-5


def test_newton_failure_in_a_run_ends_with_a_status_not_a_value():
    sol = solve(SYSTEM, np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), (0, 0.01), mode0="contact")
    assert sol.status == Status.NON_FINITE


def test_bad_parameters_raise_config_error():
    with pytest.raises(ConfigError, match="gamma"):
        RotorParams(gamma=-1.0)
    with pytest.raises(ConfigError, match="separation_rule"):
        RotorParams(separation_rule=2.0)
    with pytest.raises(ConfigError, match="params"):
        jeffcott_rotor(object())
    with pytest.raises(ConfigError, match="eps_x"):
        RotorParams(eps_x=4e-4, eps_y=-4e-4)  # static centre outside the clearance
    with pytest.raises(ConfigError, match="separation_rule"):
        RotorParams(separation_rule=1.0, c_sx=0.0)
