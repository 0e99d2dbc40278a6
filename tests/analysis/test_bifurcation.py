"""The sweep engine on systems with known answers: linear resonance, Duffing hysteresis, event counts,
Lyapunov exponents, parallel ranges."""

import math
from dataclasses import dataclass, replace

import numba
import numpy as np
import pytest

from rigdyn.analysis.bifurcation import (ResponseKind, SweepOptions, response_label, response_windows,
                                         stroboscopic_lyapunov, sweep, sweep_up_down)
from rigdyn.core.system import Guard, Mode, Params, System, Variable
from rigdyn.errors import ConfigError
from rigdyn.examples.driven_pendulum import DrivenPendulumParams, driven_pendulum


@dataclass(frozen=True)
class ForcedParams(Params):
    zeta: float = 0.05  # damping ratio [1]
    cubic: float = 0.0  # Duffing coefficient [1/(m^2 s^2)]
    force: float = 1.0  # forcing amplitude per unit mass [m/s^2]
    omega: float = 1.0  # forcing angular frequency [rad/s]
    level: float = 1e9  # position whose upward crossings are counted [m]


@numba.njit(cache=True)
def forced_rhs(t, x, u, p, dx):
    """x'' + 2 zeta x' + x + cubic x^3 = force cos(omega t) (natural frequency 1 rad/s)."""
    dx[0] = x[1]
    dx[1] = -2 * p[0] * x[1] - x[0] - p[1] * x[0] ** 3 + p[2] * math.cos(p[3] * t)


@numba.njit(cache=True)
def above_level(t, x, u, z, p):
    return x[0] - p[4]


def forced(params=None):
    """One structure for every test (one compilation): the crossing guard fires only if ``level`` is
    within reach (by default it is not)."""
    states = (Variable("x", "m", "position"), Variable("v", "m/s", "velocity"))
    return System("forced", states, params or ForcedParams(), (Mode("free", forced_rhs),),
                  guards=(Guard("crossing", above_level, +1),))


def linear_steady(p):
    """Closed-form steady state at t = 0 of the linear oscillator."""
    a = p.force / complex(1 - p.omega ** 2, 2 * p.zeta * p.omega)
    return np.array([a.real, (1j * p.omega * a).real])


FAST = SweepOptions(transient_periods=100, sampling_periods=20, max_period=4, points_per_period=8)


def test_windows_of_a_label_sequence():
    values = np.arange(8.0)
    kind = [0, 0, 1, 1, 3, 1, 1, 1]
    period = [1, 1, 3, 3, -1, 2, 2, 2]
    w = response_windows(values, kind, period)
    assert [x.label for x in w] == ["no impact", "period-3 impacting", "unclassified", "period-2 impacting"]
    assert (w[1].before, w[1].first, w[1].last, w[1].after, w[1].n_steps) == (1.0, 2.0, 3.0, 4.0, 2)
    assert math.isnan(w[0].before) and math.isnan(w[-1].after)
    assert response_label(ResponseKind.CHAOTIC, -1) == "chaotic"


def test_linear_resonance_sweep_is_period_one_on_the_closed_form():
    system = forced()
    values = np.linspace(0.6, 1.4, 9)
    result = sweep(system, "omega", values, linear_steady, options=FAST)
    assert np.all(result.kind == ResponseKind.NO_IMPACT) and np.all(result.period == 1)
    for v, samples in zip(values, result.samples):
        exact = linear_steady(system.params.replace(omega=v))
        assert np.allclose(samples, exact, rtol=0, atol=1e-8 * np.max(np.abs(exact)))  # of the amplitude
    assert result.direction == "up" and len(result.windows()) == 1


def test_continuation_carries_the_state_from_step_to_step():
    """With no transient, a step's first sample is where the previous step ended after one period."""
    system = forced()
    opts = SweepOptions(transient_periods=0, sampling_periods=8, max_period=4, points_per_period=4)
    result = sweep(system, "omega", [1.0, 1.0], np.array([0.3, 0.0]), options=opts)
    again = sweep(system, "omega", [1.0], result.x_final[0], options=opts)
    assert np.allclose(result.samples[1], again.samples[0], rtol=0, atol=1e-12)


def duffing_bistable_interval(p, omegas):
    """Frequencies where harmonic balance, [(1 - w^2 + 3/4 b A^2)^2 + (2 zeta w)^2] A^2 = F^2, has
    three positive amplitudes (the jump interval of a hardening Duffing oscillator)."""
    inside = []
    for w in omegas:
        # cubic in s = A^2: (9/16 b^2) s^3 + (3/2 b d) s^2 + (d^2 + c^2) s - F^2 = 0, d = 1 - w^2
        d, c, b = 1 - w * w, 2 * p.zeta * w, p.cubic
        roots = np.roots([9 / 16 * b * b, 1.5 * b * d, d * d + c * c, -p.force ** 2])
        inside.append(np.sum((np.abs(roots.imag) < 1e-9) & (roots.real > 0)) == 3)
    inside = np.array(inside)
    return omegas[inside].min(), omegas[inside].max()


def test_duffing_up_and_down_sweeps_show_the_harmonic_balance_hysteresis():
    p = ForcedParams(zeta=0.05, cubic=0.5, force=0.3)
    values = np.round(np.arange(0.8, 2.0001, 0.02), 6)
    up, down = sweep_up_down(forced(p), "omega", values, linear_steady, options=FAST)
    amp_up = np.max(np.abs(up.samples[..., 0]), axis=1)  # stroboscopic x: a proxy for the amplitude
    amp_down = np.max(np.abs(down.samples[..., 0]), axis=1)[::-1]
    lo, hi = duffing_bistable_interval(p, np.linspace(0.8, 2.0, 1201))
    differ = values[amp_up > 2 * amp_down]  # the upward sweep stays on the large branch longer
    assert differ.size >= 5
    # harmonic balance is approximate at this amplitude: allow 3 % on the interval
    assert differ.min() >= 0.97 * lo and differ.max() <= 1.03 * hi
    assert np.all(up.kind == ResponseKind.NO_IMPACT) and np.all(down.kind == ResponseKind.NO_IMPACT)


def test_counted_crossings_make_an_impacting_response_and_a_persistent_contact():
    """A level crossed once per period, counted as an impact into the (only) mode, gives one impact
    per period; counted as nothing while the mode is a contact mode, it is a persistent contact."""
    amplitude = abs(1.0 / complex(1 - 0.8 ** 2, 2 * 0.05 * 0.8))
    p = ForcedParams(omega=0.8, level=0.5 * amplitude)
    system = forced(p)
    impacting = SweepOptions(transient_periods=100, sampling_periods=20, max_period=4, points_per_period=8,
                             impact_guards=("crossing",), contact_modes=("free",))
    result = sweep(system, "omega", [0.8], linear_steady, options=impacting)
    assert result.kind[0] == ResponseKind.IMPACTING and result.n_impacts[0] == 20 and result.n_events[0, 0] == 20
    rub = SweepOptions(transient_periods=100, sampling_periods=20, max_period=4, points_per_period=8,
                       contact_modes=("free",))
    result = sweep(system, "omega", [0.8], linear_steady, options=rub)
    assert result.kind[0] == ResponseKind.PERSISTENT_CONTACT and result.contact_fraction[0] == 1.0


def test_lyapunov_exponent_of_the_linear_stroboscopic_map():
    """Both eigenvalues of the map have modulus exp(-zeta omega_n T): lambda = -zeta T per iterate."""
    p = ForcedParams(zeta=0.05, omega=1.3)
    T = 2 * math.pi / p.omega
    lam = stroboscopic_lyapunov(forced(p), linear_steady(p), T, 60)
    assert math.isclose(lam, -p.zeta * T, rel_tol=2e-3)


def test_chaotic_pendulum_is_classified_chaotic_and_a_periodic_one_is_not():
    """The damped driven pendulum of Baker & Gollub (damping 0.5, drive 1.5 at 2/3 rad/s) is chaotic;
    with drive 0.9 it settles on a period-1 orbit."""
    opts = SweepOptions(transient_periods=200, sampling_periods=48, max_period=8, points_per_period=4,
                        angles=("theta",), lyapunov_periods=150, lyapunov_threshold=0.02)
    chaotic = driven_pendulum(DrivenPendulumParams(damping=0.5, drive_amplitude=1.5))
    result = sweep(chaotic, "drive_amplitude", [1.5], np.array([0.1, 0.0]), frequency="drive_frequency", options=opts)
    assert result.kind[0] == ResponseKind.CHAOTIC and result.lyapunov[0] > 0.1
    periodic = sweep(chaotic, "drive_amplitude", [0.9], np.array([0.1, 0.0]), frequency="drive_frequency", options=opts)
    assert periodic.kind[0] == ResponseKind.NO_IMPACT and periodic.period[0] == 1 and np.isnan(periodic.lyapunov[0])


def test_ranges_in_parallel_match_the_serial_sweep_when_the_attractor_is_unique():
    system = forced()
    values = np.linspace(0.7, 1.3, 12)
    serial = sweep(system, "omega", values, linear_steady, options=FAST)
    split = sweep(system, "omega", values, linear_steady, options=FAST, n_ranges=3, lead_in=2, workers=2)
    assert np.array_equal(split.range_index, np.repeat([0, 1, 2], 4))
    assert np.allclose(split.samples, serial.samples, rtol=1e-7, atol=1e-10)
    ds = split.to_xarray()
    assert all({"units", "long_name"} <= set(v.attrs) for v in ds.variables.values())


def test_bad_input_raises_config_error():
    system = forced()
    with pytest.raises(ConfigError, match="parameter"):
        sweep(system, "frequency", [1.0], linear_steady)
    with pytest.raises(ConfigError, match="values"):
        sweep(system, "omega", [], linear_steady)
    with pytest.raises(ConfigError, match="sampling_periods"):
        SweepOptions(sampling_periods=10, max_period=8)
    with pytest.raises(ConfigError, match="classify_states"):
        sweep(system, "omega", [1.0], linear_steady, options=SweepOptions(classify_states=("y",)))
    with pytest.raises(ConfigError, match="n_ranges"):
        sweep(system, "omega", [1.0], linear_steady, n_ranges=0)


SETTLING = SweepOptions(transient_periods=150, sampling_periods=20, max_period=4, points_per_period=8,
                        settle_atol=1e-9, impact_guards=("crossing",), contact_modes=("free",))


def test_settled_steps_record_what_the_full_procedure_records():
    """Steps that settle on their cycle early report the classification, counts and samples of the full
    transient and window: the cycle repeated, to within settle_atol."""
    amplitude = abs(1.0 / complex(1 - 0.8 ** 2, 2 * 0.05 * 0.8))
    system = forced(ForcedParams(level=0.5 * amplitude))
    values = np.linspace(0.78, 0.82, 5)
    full = sweep(system, "omega", values, linear_steady, options=replace(SETTLING, settle_atol=None))
    settled = sweep(system, "omega", values, linear_steady, options=SETTLING)
    assert np.all(settled.transient < SETTLING.transient_periods) and np.all(settled.sampled == 1)
    assert np.all(full.transient == SETTLING.transient_periods)
    assert np.all(full.sampled == SETTLING.sampling_periods)
    assert np.array_equal(settled.kind, full.kind) and np.all(settled.kind == ResponseKind.IMPACTING)
    assert np.array_equal(settled.period, full.period) and np.array_equal(settled.n_events, full.n_events)
    assert np.array_equal(settled.n_impacts, full.n_impacts) and np.all(settled.n_impacts == 20)
    assert np.allclose(settled.samples, full.samples, rtol=0, atol=10 * SETTLING.settle_atol)
    assert np.allclose(settled.x_final, full.x_final, rtol=0, atol=10 * SETTLING.settle_atol)
    assert np.array_equal(settled.contact_fraction, full.contact_fraction)


def test_a_chaotic_step_runs_the_full_transient_and_a_periodic_one_settles():
    opts = SweepOptions(transient_periods=200, sampling_periods=48, max_period=8, points_per_period=4,
                        angles=("theta",), lyapunov_periods=150, lyapunov_threshold=0.02, settle_atol=1e-9)
    pendulum = driven_pendulum(DrivenPendulumParams(damping=0.5, drive_amplitude=1.5))
    chaotic = sweep(pendulum, "drive_amplitude", [1.5], np.array([0.1, 0.0]), frequency="drive_frequency", options=opts)
    assert chaotic.kind[0] == ResponseKind.CHAOTIC and chaotic.transient[0] == 200 and chaotic.sampled[0] == 48
    periodic = sweep(pendulum, "drive_amplitude", [0.9], np.array([0.1, 0.0]), frequency="drive_frequency",
                     options=opts)
    assert periodic.kind[0] == ResponseKind.NO_IMPACT and periodic.period[0] == 1
    assert periodic.transient[0] < 200 and periodic.sampled[0] == 1


def constant_exponent(system, x0, period, n_iterates, **kw):
    """A stand-in Lyapunov estimator (module level, so that sweeps can pickle it)."""
    return 0.5


def test_the_lyapunov_estimator_is_the_options_and_only_for_non_periodic_steps():
    opts = SweepOptions(transient_periods=200, sampling_periods=48, max_period=8, points_per_period=4,
                        angles=("theta",), lyapunov_periods=10, lyapunov_estimator=constant_exponent)
    pendulum = driven_pendulum(DrivenPendulumParams(damping=0.5, drive_amplitude=1.5))
    result = sweep(pendulum, "drive_amplitude", [1.5, 0.9], np.array([0.1, 0.0]), frequency="drive_frequency",
                   options=opts)
    assert result.kind[0] == ResponseKind.CHAOTIC and result.lyapunov[0] == 0.5
    assert result.kind[1] == ResponseKind.NO_IMPACT and np.isnan(result.lyapunov[1])
    with pytest.raises(ConfigError, match="lyapunov_estimator"):
        SweepOptions(lyapunov_estimator=0.5)
    with pytest.raises(ConfigError, match="settle_atol"):
        SweepOptions(settle_atol=0.0)
