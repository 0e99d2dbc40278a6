"""The 1-DOF drill string's stick-slip orbit continued in the top speed (rigdyn.drillstring.orbits),
checked against finite differences of the flow, long simulations, simulations on either side of the
speed where the stick phase vanishes, the core's grazing on the unstable slip orbit that the
stick-slip orbit meets there, and the Coulomb-friction closed form."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.analysis.continuation import continue_orbit, monodromy, periodic_orbit
from rigdyn.drillstring.models import OneDofParams, one_dof, string_torque_1dof
from rigdyn.drillstring.orbits import stick_slip_branch, stick_slip_measures, stick_slip_orbit
from rigdyn.drillstring.torque import breakaway_torque
from rigdyn.errors import ConfigError
from rigdyn.integrate.solve import solve

PARAMS = OneDofParams(top_amplitude=0.0)  # Fig. 4.3 with a constant top speed: autonomous


@pytest.fixture(scope="module")
def branch():
    return stick_slip_branch(PARAMS, (0.5, 25.0))


def relative_max(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def flow_jacobian(system, x0, t_span, h=1e-5):
    """Central differences of the event-accurate flow over a fixed time span, from slip."""
    def flow(x):
        return solve(system, x, t_span, save_at=[t_span[1]], rtol=1e-12, atol=1e-14, event_tol=1e-14,
                     mode0="slip").x[-1]
    return np.column_stack([(flow(x0 + h * e) - flow(x0 - h * e)) / (2 * h) for e in np.eye(len(x0))])


def breakaway_state(p: OneDofParams) -> np.ndarray:
    """Twist at which the string holds the break-away torque with the bit at rest, and bit speed 0."""
    return np.array([(breakaway_torque(p.law) - p.string_damping * p.top_speed) / p.string_stiffness, 0.0])


@pytest.mark.parametrize(("top_speed", "h"), [(3.419, 1e-5), (15.0, 1e-5), (19.0, 1e-6)])
def test_monodromy_of_the_stick_slip_orbit_matches_finite_differences_of_the_flow(top_speed, h):
    """The monodromy (saltations at the stop and at the break-away) against the fixed-span flow's
    Jacobian. At 19 rad/s, 0.035 rad/s below the vanishing of the stick phase, the stop is nearly
    tangential: the flow's curvature grows as the crossing rate falls, and a step of 1e-5 alone
    leaves a truncation error of 4e-6 there; 1e-6 keeps it below the tolerance."""
    p = PARAMS.replace(top_speed=top_speed)
    system = one_dof(p)
    orbit = stick_slip_orbit(p)
    assert orbit.converged and orbit.n_events == 2 and orbit.residual < 1e-10
    m, _ = monodromy(system, orbit.x0, orbit.period, mode0="slip", rtol=1e-12, atol=1e-14)
    error = relative_max(m, flow_jacobian(system, orbit.x0, (0.0, orbit.period), h))
    assert error < 1e-6, error
    # the stick phase forgets the state: multipliers 1 (along the flow) and 0
    np.testing.assert_allclose(np.sort(np.abs(orbit.multipliers)), [0.0, 1.0], atol=1e-9)


def test_branch_period_stick_and_bit_speed_range_match_settled_simulations(branch):
    """Four points of the branch against simulations from rest, measured from their stop events. The
    stick phase forgets the state, so a simulation is on the orbit from its first stick on and the
    differences are integration errors (rtol 1e-11: ~1e-10 s in the event times) and the sampling
    of the largest bit speed (w'' dt^2 / 8 <= 1.1e-8 rad/s for dt = 2e-5 s, w'' <= 220 rad/s^3)."""
    for target in (1.0, PARAMS.top_speed, 10.0, 18.6):
        i = int(np.argmin(np.abs(branch.top_speed - target)))
        p = PARAMS.replace(top_speed=float(branch.top_speed[i]))
        system = one_dof(p)
        sol = solve(system, [0.0, 0.0], (0.0, 40.0), save_at=np.arange(32.0, 40.0, 2e-5), rtol=1e-11, atol=1e-12,
                    event_tol=1e-13)
        stop = [g.name for g in system.guards].index("stop")
        sticks = sol.event_t[(sol.event_guard == stop) & (sol.event_mode_after == system.mode_index("stick"))]
        breaks = sol.event_t[sol.event_guard != stop]
        periods = np.diff(sticks[-5:])
        assert np.ptp(periods) < 1e-10  # settled
        assert abs(periods.mean() - branch.period[i]) < 1e-10, (target, periods.mean() - branch.period[i])
        assert abs(breaks[breaks > sticks[-2]][0] - sticks[-2] - branch.stick_duration[i]) < 1e-9
        window = (sol.t >= sticks[-2]) & (sol.t < sticks[-1])
        w = sol.x[window, 1]
        assert abs(w.max() - branch.bit_speed_max[i]) < 2e-8, (target, w.max() - branch.bit_speed_max[i])
        assert w.min() == branch.bit_speed_min[i] == 0.0


def test_stick_phase_vanishes_where_simulations_stop_sticking(branch):
    """From the break-away state, just below the located speed the bit still stops and sticks, with
    the string torque at the stop short of the break-away torque by C sqrt(relative distance) (the
    stop's crossing rate J dw/dt = T_st - T_cf of a tangency at the located speed: an error eps in
    it would show as sqrt(1 + eps / d)); just above, the bit never stops. Steps of at most 1e-5 s
    let the integrator see the dip of the bit speed below 0, which lasts ~3e-5 s at d = 1e-7."""
    v_g = branch.stick_vanishes_at
    assert 19.0 < v_g < 19.1
    t_cf = breakaway_torque(PARAMS.law)
    ratios = []
    for d in (1e-5, 1e-7, -1e-7):
        p = PARAMS.replace(top_speed=v_g * (1 - d))
        system = one_dof(p)
        sol = solve(system, breakaway_state(p), (0.0, 2.5), mode0="slip", save_at=[2.5], rtol=1e-12, atol=1e-13,
                    event_tol=1e-14, max_step=1e-5)
        names = [system.guards[g].name for g in sol.event_guard]
        if d < 0:
            assert names == [], names  # above: pure slip for 1.4 periods
            continue
        assert names == ["stop", "break-away"] and sol.event_mode_after[0] == system.mode_index("stick")
        gap = t_cf - float(string_torque_1dof(sol.event_t[0], sol.event_x_before[0], p))
        assert 0 < gap < 0.1
        ratios.append(gap / math.sqrt(d))
    assert abs(ratios[1] / ratios[0] - 1) < 1e-3, ratios
    # the core's branch ends just below it, its stick durations shrinking as C sqrt(v_g - v)
    up = branch.leg == 1
    speed, stick = branch.top_speed[up][-4:], branch.stick_duration[up][-4:]
    assert np.all(speed < v_g) and v_g - speed[-1] < 1e-5
    c = stick / np.sqrt(v_g - speed)
    assert np.ptp(c) / c.mean() < 0.02, c
    assert branch.vanishing_period == pytest.approx(branch.period[up][-1], abs=1e-9)


def test_the_core_sees_the_vanishing_as_the_grazing_of_the_unstable_slip_orbit(branch):
    """Below the vanishing the stick-slip orbit coexists with an unstable pure-slip orbit (between it
    and the stable steady drilling); the two meet there, and the stick-slip branch ends. Continued
    upward by the core, the slip orbit's clearance (its smallest bit speed) falls to zero at a
    located grazing, with no orbit beyond: the same speed, up to the clearance left on the grazing
    orbit (divided by its slope, ~0.46 rad/s per rad/s) and the continuation's integration error
    (rtol 1e-11: ~4e-10 rad/s in a bit speed of 38 rad/s, while the break-away arc's lowest bit
    speed moves by only 0.0166 rad/s per rad/s of top speed: ~3e-8 rad/s)."""
    v = 19.0
    p = PARAMS.replace(top_speed=v)
    system = one_dof(p)
    arr, rhs = p.to_array(), system.modes[system.mode_index("slip")].rhs

    def backwards(t, x):  # reversed time makes the unstable orbit attracting
        dx = np.empty(2)
        rhs(t, np.ascontiguousarray(x), np.zeros(0), arr, dx)
        return -dx

    def section(t, x):
        return x[1] - v

    section.direction = -1  # an accelerating crossing in forward time
    out = solve_ivp(backwards, (0.0, 600.0), breakaway_state(p) + [-0.3, 0.5 * v], rtol=1e-10, atol=1e-12,
                    events=section)
    orbit = periodic_orbit(system, out.y_events[0][-1], 1.835, section=(1, v), mode0="slip")
    assert orbit.converged and orbit.n_events == 0 and not orbit.stable
    assert 0 < orbit.min_clearance < 0.05
    slip = continue_orbit(system, orbit.x0, "top_speed", period=orbit.period, bounds=(18.5, 20.0),
                          section=(1, lambda s: s.params.top_speed), mode0="slip", step=0.02, max_step=0.1,
                          max_points=40, unit="rad/s")
    assert slip.grazings, slip.stop_reason
    grazing = slip.grazings[-1]
    clearance = np.array([o.min_clearance for o in slip.orbits])
    slope = -np.diff(clearance[:2])[0] / np.diff(slip.parameter[:2])[0]
    assert 0.4 < slope < 0.5
    assert abs(grazing.parameter - branch.stick_vanishes_at) < grazing.orbit.min_clearance / slope + 5e-8
    assert slip.parameter.max() < branch.stick_vanishes_at


def test_coulomb_limit_matches_the_closed_form():
    """With lambda_str = 0 and c = 0, a large lambda_d makes the kinetic torque the constant T_k below
    the break-away T_s: the slip is harmonic about twist T_k / k with Omega = sqrt(k / J), starting at
    xi0 = (T_s - T_k) / k above it with the bit at rest and ending at -xi0, so
    T = 2 (pi - beta) / Omega + 2 xi0 / w_t with tan(beta) = xi0 Omega / w_t, the stick lasts
    2 xi0 / w_t and the bit peaks at w_t + sqrt(w_t^2 + (Omega xi0)^2). The smooth law approaches
    the limit as ~lambda_d^-0.75 (its start of slip is delayed while T_dr leaves T_s, over bit speeds
    ~1 / lambda_d); lambda_d = 1e4 is as far as the orbit's monodromy, whose difference steps are
    scaled by the largest bit speed, stays sound (its multiplier +1 is 1 + 6e-4 there, and from
    ~1e5 on the variational equations overflow)."""
    base = PARAMS.replace(lambda_str=0.0, string_damping=0.0)
    k, j, v = base.string_stiffness, base.bha_inertia, base.top_speed
    t_s, t_k = 2 / 3 * base.wob * base.lambda_s, 2 / 3 * base.wob * base.lambda_k
    omega, xi0 = math.sqrt(k / j), (t_s - t_k) / k
    beta = math.atan(xi0 * omega / v)
    closed = {"period": 2 * (math.pi - beta) / omega + 2 * xi0 / v, "stick_duration": 2 * xi0 / v,
              "bit_speed_max": v + math.hypot(v, omega * xi0)}
    errors = []
    for lambda_d in (1e2, 1e3, 1e4):
        p = base.replace(lambda_d=lambda_d)
        m = stick_slip_measures(p, stick_slip_orbit(p))
        errors.append([abs(m[key] / value - 1) for key, value in closed.items()])
    errors = np.array(errors)
    assert np.all(errors[:-1] > 3 * errors[1:]), errors  # converging, each decade by > 3
    assert np.all(errors[-1] < [1e-5, 5e-2, 2e-4]), errors[-1]


def test_branch_dataset_and_legs(branch):
    ds = branch.to_xarray()
    for name in list(ds.data_vars) + list(ds.coords):
        assert ds[name].attrs.get("units"), name
    assert ds.top_speed.attrs["units"] == "rad/s" and ds.period.attrs["units"] == "s"
    assert np.all(np.diff(ds.top_speed.values) > 0)
    assert float(ds.stick_vanishes_at) == branch.stick_vanishes_at
    np.testing.assert_array_equal(ds.n_events.values, 2)
    np.testing.assert_allclose(ds.multiplier.values, 0.0, atol=1e-9)  # every point sticks
    assert np.all(ds.stick_duration.values > 0)
    # both legs: down to the lower bound 0.5 rad/s (no failure), up to the vanishing of the stick phase
    assert branch.stop_reason_down.startswith("reached the bound") and branch.top_speed[0] == 0.5
    assert "the stick phase vanishes" in branch.stop_reason_up
    start = int(np.flatnonzero(branch.leg == 0)[0])
    assert branch.top_speed[start] == PARAMS.top_speed
    assert branch.period[start] == pytest.approx(1.8384242645, abs=1e-9)


def test_refuses_a_forced_model_and_bounds_through_zero():
    with pytest.raises(ConfigError):
        stick_slip_branch(OneDofParams(), (0.5, 25.0))  # top_amplitude 0.064: forced
    with pytest.raises(ConfigError):
        stick_slip_branch(PARAMS, (0.0, 25.0))
