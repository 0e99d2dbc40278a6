"""Periodic orbits, monodromy with saltation matrices, and continuation, checked on systems with
closed forms: the harmonically forced linear oscillator with a rigid stop, the bouncing ball on a
vibrating table, and a Duffing oscillator's fold."""

from dataclasses import dataclass

import numba
import numpy as np
import pytest

from rigdyn import Guard, Mode, Params, System, Variable, solve
from rigdyn.analysis.continuation import (
    continue_orbit,
    floquet_multipliers,
    monodromy,
    periodic_orbit,
    switch_branch,
)
from rigdyn.errors import ConfigError


@dataclass(frozen=True)
class ImpactParams(Params):
    zeta: float = 0.1  # damping ratio [1]
    a: float = 0.2  # forcing amplitude [m]
    w: float = 0.8  # forcing frequency [rad/s]
    d: float = 1.0  # position of the stop [m]
    r: float = 0.8  # coefficient of restitution [1]


@numba.njit
def forced(t, x, u, p, dx):  # x'' + 2 zeta x' + x = a cos(w t)
    dx[0] = x[1]
    dx[1] = -2.0 * p[0] * x[1] - x[0] + p[1] * np.cos(p[2] * t)


@numba.njit
def gap(t, x, u, z, p):
    return p[3] - x[0]


@numba.njit
def rebound(t, x, u, z, p):
    x[1] = -p[4] * x[1]


def oscillator(**values) -> System:
    return System("impact_oscillator", (Variable("x", "m"), Variable("v", "m/s")), ImpactParams(**values),
                  modes=(Mode("free", forced),), guards=(Guard("impact", gap, direction=-1, reset=rebound),))


def harmonic_response(zeta, a, w):
    """x(0), v(0) of the periodic response a Re(e^{i w t} / (1 - w^2 + 2 i zeta w))."""
    c = a / (1 - w**2 + 2j * zeta * w)
    return np.array([c.real, (1j * w * c).real])


def relative_max(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def flow_jacobian(system, x0, t_span, h=1e-5):
    """Central differences of the event-accurate flow (tight tolerances: noise ~ 1e-12 / h)."""
    def flow(x):
        return solve(system, x, t_span, save_at=[t_span[1]], rtol=1e-12, atol=1e-14, event_tol=1e-14).x[-1]
    return np.column_stack([(flow(x0 + h * e) - flow(x0 - h * e)) / (2 * h) for e in np.eye(len(x0))])


def test_no_impact_orbit_is_the_harmonic_response_with_the_linear_multipliers():
    zeta, a, w = 0.1, 0.2, 0.8
    T = 2 * np.pi / w
    orbit = periodic_orbit(oscillator(zeta=zeta, a=a, w=w), [0.0, 0.0], T)
    assert orbit.converged and orbit.n_events == 0
    np.testing.assert_allclose(orbit.x0, harmonic_response(zeta, a, w), atol=1e-9)
    lam = np.linalg.eigvals(np.array([[0.0, 1.0], [-1.0, -2 * zeta]]))
    expected = floquet_multipliers(np.diag(np.exp(lam * T)))
    assert np.max(np.abs(np.sort_complex(orbit.multipliers) - np.sort_complex(expected))) < 1e-9
    assert orbit.stable
    # the clearance of the stop is d minus the response amplitude
    amplitude = a / np.hypot(1 - w**2, 2 * zeta * w)
    assert abs(orbit.min_clearance - (1.0 - amplitude)) < 1e-9


def test_monodromy_with_saltation_matches_finite_differences_on_an_impacting_orbit():
    system = oscillator(zeta=0.1, a=0.6, w=0.8, d=1.0, r=0.8)
    T = 2 * np.pi / 0.8
    settled = solve(system, [0.0, 0.0], (0.0, 100 * T), save_at=[100 * T]).x[-1]
    orbit = periodic_orbit(system, settled, T)
    assert orbit.converged and orbit.n_events == 1 and orbit.residual < 1e-10
    m, _ = monodromy(system, orbit.x0, T)
    error = relative_max(m, flow_jacobian(system, orbit.x0, (0.0, T)))
    assert error < 1e-6, error
    # the impact matters: the flow without the stop has another derivative, by O(1)
    free = System("free_oscillator", system.states, system.params, modes=system.modes)
    assert relative_max(m, flow_jacobian(free, orbit.x0, (0.0, T))) > 0.1
    # a flow with two impacts per period, from a point off the orbit
    system2 = oscillator(zeta=0.1, a=1.0, w=0.8, d=0.5, r=0.8)
    x0 = np.array([-0.3, -0.55])
    m2, sol = monodromy(system2, x0, T)
    assert sol.event_t.size == 2
    assert relative_max(m2, flow_jacobian(system2, x0, (0.0, T))) < 1e-6


@dataclass(frozen=True)
class TableParams(Params):
    gravity: float = 9.81  # [m/s^2]
    restitution: float = 0.5  # [1]
    amplitude: float = 0.02  # table displacement amplitude [m]
    omega: float = 2 * np.pi * 5.0  # table angular frequency [rad/s]


@numba.njit
def flight(t, x, u, p, dx):
    dx[0] = x[1]
    dx[1] = -p[0]


@numba.njit
def above_table(t, x, u, z, p):
    return x[0] - p[2] * np.sin(p[3] * t)


@numba.njit
def table_bounce(t, x, u, z, p):
    x[1] = -p[1] * x[1] + (1.0 + p[1]) * p[2] * p[3] * np.cos(p[3] * t)


def test_bouncing_ball_on_a_vibrating_table_time_dependent_guard_and_reset():
    p = TableParams()
    ball = System("table_ball", (Variable("height", "m"), Variable("velocity", "m/s")), p,
                  modes=(Mode("flight", flight),),
                  guards=(Guard("impact", above_table, direction=-1, reset=table_bounce),))
    T = 2 * np.pi / p.omega
    # period-1 orbit: flight time T, impact at phase phi with cos(phi) = g T (1 - r) / (2 (1 + r) A omega)
    phi = np.arccos(p.gravity * T * (1 - p.restitution) / (2 * (1 + p.restitution) * p.amplitude * p.omega))
    t0 = phi / p.omega + T / 2  # the apex
    apex = np.array([p.amplitude * np.sin(phi) + p.gravity * T**2 / 8, 0.0])
    orbit = periodic_orbit(ball, apex + [1e-4, 1e-3], T, t0=t0)
    assert orbit.converged and orbit.n_events == 1
    np.testing.assert_allclose(orbit.x0, apex, atol=1e-10)
    m, _ = monodromy(ball, orbit.x0, T, t0=t0)
    assert relative_max(m, flow_jacobian(ball, orbit.x0, (t0, t0 + T), h=1e-6)) < 1e-6
    # a moving table makes the multipliers differ from those of a fixed one (r and r)
    assert abs(np.prod(orbit.multipliers) - p.restitution**2) < 1e-7  # det S = r^2 (relative velocity scaled by -r)
    assert np.max(np.abs(orbit.multipliers - p.restitution)) > 1e-3


def test_continuation_in_the_amplitude_locates_the_grazing():
    zeta, w, d = 0.1, 0.8, 1.0
    system = oscillator(zeta=zeta, a=0.2, w=w, d=d)
    branch = continue_orbit(system, [0.0, 0.0], "a", period=2 * np.pi / w, bounds=(0.1, 0.5), step=0.05,
                            unit="m")
    a_graze = d * np.sqrt((1 - w**2) ** 2 + (2 * zeta * w) ** 2)
    assert len(branch.grazings) == 1
    graze = branch.grazings[0]
    assert abs(graze.parameter - a_graze) < 1e-6, graze.parameter - a_graze
    assert graze.events_before == 0 and graze.orbit.min_clearance < 1e-9
    n_events = np.array([o.n_events for o in branch.orbits])
    assert np.all(n_events[branch.parameter < a_graze] == 0) and np.all(n_events[branch.parameter > a_graze] == 1)
    assert not branch.folds
    ds = branch.to_xarray()
    assert ds["a"].attrs["units"] == "m" and ds["period"].attrs["units"] == "s"
    assert ds["grazing_a"].values[0] == pytest.approx(a_graze, abs=1e-6)
    assert all("units" in ds[v].attrs and "long_name" in ds[v].attrs for v in ds.variables)
    assert ds.attrs["system"] == "impact_oscillator" and ds.attrs["stop_reason"].startswith("reached the bound")
    # stopped at the grazing: the same grazing, and no point beyond the first with an impact
    stopped = continue_orbit(system, [0.0, 0.0], "a", period=2 * np.pi / w, bounds=(0.1, 0.5), step=0.05,
                             unit="m", stop_at="grazing")
    assert stopped.stop_reason.startswith("stopped at the grazing at a = ")
    assert stopped.grazings[0].parameter == graze.parameter and len(stopped.orbits) < len(branch.orbits)
    assert sum(o.n_events > 0 for o in stopped.orbits) <= 1


@dataclass(frozen=True)
class DuffingParams(Params):
    zeta: float = 0.05  # damping ratio [1]
    beta: float = 0.1  # cubic stiffness [1/m^2]
    a: float = 0.2  # forcing amplitude [m]
    w: float = 1.0  # forcing frequency [rad/s]


@numba.njit
def duffing(t, x, u, p, dx):  # x'' + 2 zeta x' + x + beta x^3 = a cos(w t)
    dx[0] = x[1]
    dx[1] = -2.0 * p[0] * x[1] - x[0] - p[1] * x[0] ** 3 + p[2] * np.cos(p[3] * t)


def test_continuation_in_frequency_finds_the_folds_of_a_hardening_duffing_oscillator():
    system = System("duffing", (Variable("x", "m"), Variable("v", "m/s")), DuffingParams(w=0.9),
                    modes=(Mode("smooth", duffing),))
    branch = continue_orbit(system, [0.0, 0.0], "w", period=lambda s: 2 * np.pi / s.params.w,
                            bounds=(0.8, 1.6), step=0.05, max_step=0.2, unit="rad/s", max_points=120)
    assert len(branch.folds) == 2, branch.stop_reason
    for fold in branch.folds:
        largest = np.max(fold.orbit.multipliers.real)
        assert abs(largest - 1.0) < 1e-4, largest
    upper, lower = sorted(f.parameter for f in branch.folds)[::-1]
    assert upper > lower  # the hysteresis loop: the upper fold at the larger frequency
    # between the folds the middle branch is unstable, the outer ones stable
    stable = np.array([o.stable for o in branch.orbits])
    assert stable[0] and stable[-1] and not stable.all()


def test_stop_at_a_fold_ends_one_point_past_the_first_fold_of_the_full_branch():
    system = System("duffing", (Variable("x", "m"), Variable("v", "m/s")), DuffingParams(w=0.9),
                    modes=(Mode("smooth", duffing),))
    common = dict(period=lambda s: 2 * np.pi / s.params.w, bounds=(0.8, 1.6), step=0.05, max_step=0.2,
                  unit="rad/s", max_points=120)
    full = continue_orbit(system, [0.0, 0.0], "w", **common)
    stopped = continue_orbit(system, [0.0, 0.0], "w", stop_at=("fold",), **common)
    assert len(stopped.folds) == 1 and stopped.stop_reason.startswith("stopped at the fold at w = ")
    # the same steps up to there: the same fold, to the bit, located between the last two points
    fold = stopped.folds[0].parameter
    assert fold == full.folds[0].parameter
    n = len(stopped.orbits)
    assert n < len(full.orbits) and np.array_equal(stopped.parameter, full.parameter[:n])
    assert np.max(stopped.parameter) <= fold and full.parameter[n] < full.parameter[n - 1]  # past the turn


def test_bad_input_names_the_field():
    with pytest.raises(ConfigError, match="stop_at"):
        continue_orbit(oscillator(), [0.0, 0.0], "a", period=1.0, bounds=(0.0, 1.0), stop_at=("cusp",))
    with pytest.raises(ConfigError, match="parameter"):
        continue_orbit(oscillator(), [0.0, 0.0], "stiffness", period=1.0, bounds=(0.0, 1.0))
    with pytest.raises(ConfigError, match="bounds"):
        continue_orbit(oscillator(), [0.0, 0.0], "a", period=1.0, bounds=(0.5, 1.0))
    with pytest.raises(ConfigError, match="period"):
        periodic_orbit(oscillator(), [0.0, 0.0], 0.0)


def test_rotation_fold_of_the_parametric_pendulum_is_a_fold_of_its_stroboscopic_map():
    """The period-1 rotation at w = 2, gamma = 0.01 (theta and the forcing phase advance by 2 pi per
    period; effort, impulse and the forcing rate are held) folds at p = 0.041678, and the orbit there
    is a fixed point of the stroboscopic map on the fixed-step RK4 ensemble engine (an independent
    integrator) whose multipliers, by central differences of that map, are those of the fold."""
    import dataclasses

    from rigdyn.pendulum import presets
    from rigdyn.pendulum.model import harmonic_forcing, initial_state, pendulum_system
    from rigdyn.pendulum.orbits import find_rotating_orbit, stroboscopic_map

    pendulum = presets.rig(0.01)
    forcing = harmonic_forcing(0.2, w=2.0, pendulum=pendulum)
    start = find_rotating_orbit(pendulum, forcing)
    system = pendulum_system(pendulum, forcing)
    rate = 2 * np.pi * forcing.frequency

    def set_p(s, p):
        amplitude = p * pendulum.gravity / rate**2
        return s.with_params(dataclasses.replace(s.params, forcing=s.params.forcing.replace(amplitude=amplitude)))

    shift = np.zeros(system.n_states)
    shift[[0, 4]] = 2 * np.pi  # theta and the forcing phase
    branch = continue_orbit(system, initial_state(start.theta0, start.omega0, forcing), "p", value=0.2,
                            set_parameter=set_p, unknowns=[0, 1], shift=shift, period=1 / forcing.frequency,
                            bounds=(0.0, 0.2), step=0.03, max_step=0.3, direction=-1, max_points=40)
    assert len(branch.folds) == 1, branch.stop_reason
    fold = branch.folds[0]
    assert abs(fold.parameter - 0.041678) < 1e-6
    assert abs(np.max(fold.orbit.multipliers.real) - 1.0) < 1e-4
    assert branch.orbits[0].stable and not branch.orbits[-1].stable
    # the RK4 map at the fold: (theta, omega) returns after one period, and DP has the same multipliers
    at_fold = harmonic_forcing(fold.parameter, w=2.0, pendulum=pendulum)
    w_n, h = pendulum.natural_frequency, 1e-6
    x = fold.orbit.x0[:2]
    offsets = np.array([[0, 0], [h, 0], [-h, 0], [0, h * w_n], [0, -h * w_n]])
    images = stroboscopic_map(pendulum, [at_fold] * 5, x + offsets)
    assert np.max(np.abs(images[0] - x - [2 * np.pi, 0.0])) < 1e-6
    scaled = images / [1.0, w_n]
    dp = np.column_stack([(scaled[1] - scaled[2]) / (2 * h), (scaled[3] - scaled[4]) / (2 * h)])
    assert np.allclose(np.sort(np.linalg.eigvals(dp).real), np.sort(fold.orbit.multipliers.real), atol=1e-4)


def test_the_section_moves_when_an_impact_reaches_it():
    """Continued down in w, the impact of this orbit moves onto t = 0, where the flow over one period
    would gain or lose an event: the section moves to the middle of the event-free interval and the
    branch goes on, every orbit periodic with its one impact away from the section."""
    system = oscillator(zeta=0.1, a=0.6, w=0.8, d=1.0, r=0.8)
    settled = solve(system, [0.0, 0.0], (0.0, 100 * 2 * np.pi / 0.8), save_at=[100 * 2 * np.pi / 0.8]).x[-1]
    branch = continue_orbit(system, settled, "w", period=lambda s: 2 * np.pi / s.params.w, bounds=(0.3, 1.0),
                            step=0.05, max_step=0.3, direction=-1, max_points=7, unit="rad/s")
    assert branch.stop_reason == "reached 7 points", branch.stop_reason
    assert all(o.n_events == 1 and o.converged and o.residual < 1e-9 for o in branch.orbits)
    t0 = np.array([o.t0 for o in branch.orbits])
    assert t0[0] == 0.0 and np.any(t0 > 0.0), "the section never moved"
    for o in branch.orbits[int(np.argmax(t0 > 0.0)):]:
        phase = (o.event_t[0] - o.t0) % o.period
        assert 0.02 * o.period < phase < 0.98 * o.period
    assert np.all(np.diff(branch.parameter) < 0)


def test_a_complex_pair_leaving_the_unit_circle_is_a_neimark_sacker_point():
    """The forced linear oscillator's periodic response has the multipliers exp(lambda T),
    lambda = -zeta +- i sqrt(1 - zeta^2): a complex pair that crosses the unit circle at zeta = 0 with
    the angle T mod 2 pi (T = 2 pi / w)."""
    w = 0.7
    T = 2 * np.pi / w
    system = oscillator(zeta=0.05, a=0.2, w=w, d=10.0)
    branch = continue_orbit(system, harmonic_response(0.05, 0.2, w), "zeta", period=T, bounds=(-0.05, 0.06),
                            step=0.02, direction=-1, max_points=30)
    assert [k for k, _ in branch.special_points()] == ["neimark-sacker"], branch.special_points()
    ns = branch.neimark_sackers[0]
    assert abs(ns.parameter) < 1e-8
    assert abs(ns.angle - abs(np.angle(np.exp(1j * T)))) < 1e-6
    assert np.all(branch.stable == (branch.parameter > 0))


def test_the_period_one_bounce_period_doubles_where_the_impact_map_says():
    """Ball on a table y = A sin(w t), restitution r: the period-1 orbit's impact map (t, v) has
    det = r^2 and trace 1 + r^2 - (1 + r)^2 G sin(phi), G = A w^2 / g, with G cos(phi) = pi (1 - r) / (1 + r);
    a multiplier -1 (1 + trace + det = 0) at G sin(phi) = 2 (1 + r^2) / (1 + r)^2. The continuation in A
    locates that point and switches onto the period-2 branch, stable just past it."""
    p = TableParams(amplitude=0.013)
    ball = System("table_ball", (Variable("height", "m"), Variable("velocity", "m/s")), p,
                  modes=(Mode("flight", flight),),
                  guards=(Guard("impact", above_table, direction=-1, reset=table_bounce),))
    r, g, w = p.restitution, p.gravity, p.omega
    T = 2 * np.pi / w
    gamma_pd = np.hypot(np.pi * (1 - r) / (1 + r), 2 * (1 + r**2) / (1 + r) ** 2)
    a_pd = gamma_pd * g / w**2
    phi = np.arccos(np.pi * (1 - r) / ((1 + r) * p.amplitude * w**2 / g))
    t0 = phi / w + T / 2
    apex = np.array([p.amplitude * np.sin(phi) + g * T**2 / 8, 0.0])
    branch = continue_orbit(ball, apex, "amplitude", period=T, t0=t0, bounds=(0.012, 0.017), step=0.2,
                            max_points=40, unit="m")
    assert len(branch.period_doublings) == 1, branch.special_points()
    pd = branch.period_doublings[0]
    assert abs(pd.parameter - a_pd) < 1e-7 * a_pd, (pd.parameter, a_pd)
    assert np.min(np.abs(pd.orbit.multipliers + 1.0)) < 1e-6
    assert branch.orbits[0].stable and not branch.orbits[-1].stable
    doubled = switch_branch(branch, pd, max_points=6, step=0.02)
    assert len(doubled.orbits) == 6, doubled.stop_reason
    beyond = [o for v, o in zip(doubled.parameter, doubled.orbits) if v > a_pd * (1 + 1e-8)]
    assert beyond and all(o.n_events == 2 and o.period == pytest.approx(2 * T) for o in beyond)
    assert beyond[0].stable  # supercritical: the period-2 orbit takes over the stability
    # a genuine period-2 orbit: its state after one forcing period is another point
    half = solve(ball, beyond[0].x0, (beyond[0].t0, beyond[0].t0 + T), save_at=[beyond[0].t0 + T]).x[-1]
    assert np.max(np.abs(half - beyond[0].x0)) > 1e-6
    # the cascade one doubling at a time (stop_at, which the next switch keeps): period 2 doubles at
    # a2, period 4 at a3, and the first ratio (a2 - a1) / (a3 - a2) is already near Feigenbaum's 4.669
    two = switch_branch(branch, pd, step=0.02, bounds=(0.012, 0.02), max_points=80, stop_at=("period doubling",))
    assert two.stop_reason.startswith("stopped at the period doubling") and len(two.period_doublings) == 1
    pd4 = two.period_doublings[0]
    four = switch_branch(two, pd4, step=0.02, max_points=80)
    assert four.stop_reason.startswith("stopped at the period doubling"), four.stop_reason
    assert all(o.n_events == 4 and o.period == pytest.approx(4 * T) for o in four.orbits)
    a1, a2, a3 = pd.parameter, pd4.parameter, four.period_doublings[0].parameter
    assert a1 < a2 < a3 and abs((a2 - a1) / (a3 - a2) / 4.669 - 1) < 0.05, (a1, a2, a3)
