"""Reducers of the ensemble engine: the same numbers as post-processing the saved trajectory, exact
event counts and mode times, a kernel of one's own, independence of chunks and threads."""

from dataclasses import dataclass

import numba
import numpy as np
import pytest

from rigdyn.core.system import Mode, Params, System, Variable
from rigdyn.errors import ConfigError
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.reducers import Custom, EventCounts, Last, ModeTimes, Spectrum, Window
from systems import BallParams, ball_impact_times, bouncing_ball, oscillator

FREQUENCIES = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)  # [rad/s]; the oscillator's is 2


def _oscillators(**options):
    x0 = np.array([[1.0, 0.0], [0.3, -0.8], [-0.2, 1.5], [0.0, 0.1], [2.0, 2.0]])
    return simulate_ensemble(oscillator(), x0, (0.0, 3 * np.pi), 0.01, **options)


def test_window_last_and_spectrum_equal_post_processing_of_the_saved_trajectory():
    every, start, end = 5, 1.0, 3 * np.pi - 1.0
    reducers = [Window("x", start, end, every), Last("v", 7, every, end=end), Spectrum("x", FREQUENCIES, start, end, every)]
    ens = _oscillators(save_every=every, reducers=reducers)
    inside = (ens.t >= start - 1e-9) & (ens.t <= end + 1e-9)
    x, v, t = ens["x"][inside], ens["v"][inside], ens.t[inside]
    s = {k: v.values for k, v in ens.summaries.items()}
    assert np.array_equal(s["x_min"], x.min(axis=0)) and np.array_equal(s["x_max"], x.max(axis=0))
    np.testing.assert_allclose(s["x_mean"], x.mean(axis=0), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(s["x_rms"], np.sqrt((x**2).mean(axis=0)), rtol=1e-12)
    assert np.array_equal(s["v_last"], v[-7:].T)
    w = np.asarray(FREQUENCIES)
    dft = np.exp(-1j * w[:, None] * t[None, :]) @ (x - x.mean(axis=0))  # (frequency, member)
    np.testing.assert_allclose(s["x_amplitude"], 2 * np.abs(dft).T / len(t), rtol=1e-10, atol=1e-13)


def test_spectrum_reads_a_sinusoid_at_its_frequency():
    """x = A cos(2 t + phase) over whole periods: amplitude A at 2 rad/s, the dominant frequency."""
    ens = _oscillators(reducers=[Spectrum("x", FREQUENCIES)])
    x0 = np.array([[1.0, 0.0], [0.3, -0.8], [-0.2, 1.5], [0.0, 0.1], [2.0, 2.0]])
    amplitude = np.hypot(x0[:, 0], x0[:, 1] / 2.0)
    np.testing.assert_allclose(ens.summaries["x_amplitude"].values[:, 3],
                               amplitude, rtol=2e-3)
    assert np.all(ens.summaries["x_dominant_frequency"].values == 2.0)


def test_no_trajectory_is_kept_with_reducers():
    ens = _oscillators(reducers=[Window("x")])
    assert ens.x.shape[0] == 0 and ens.t.size == 0
    ds = ens.to_xarray()
    assert ds["x_max"].attrs["units"] == "m" and ds["x_max"].dims == ("member",)
    assert "time" not in ds.dims and "x" not in ds and ds["x_final"].dims == ("member",)
    np.testing.assert_allclose(ds["x_max"].values, np.hypot([1.0, 0.3, -0.2, 0.0, 2.0], [0.0, -0.4, 0.75, 0.05, 1.0]),
                               rtol=1e-4)


def test_event_counts_and_mode_times_are_exact():
    """A ball that comes to rest: impacts at the closed-form times, flight until the last one."""
    g, e, h0 = 9.81, 0.8, 1.0
    times = np.array(ball_impact_times(h0, g, e, 12))
    speeds = np.sqrt(2 * g * h0) * e ** np.arange(1, 13)  # after each impact
    rest_speed = 0.5 * (speeds[7] + speeds[8])  # it sticks at the 9th impact
    ball = bouncing_ball(BallParams(gravity=g, restitution=e, rest_speed=rest_speed))
    window = (0.5, 4.0)
    ens = simulate_ensemble(ball, [[h0, 0.0]], (0.0, 6.0), 1e-3,
                            reducers=[EventCounts(), EventCounts(*window, name="window_count"), ModeTimes(),
                                      ModeTimes(*window, name="window_time")])
    s = ens.summaries
    assert s["event_count"].values[0, 0] == 9 == ens.n_events[0]
    assert s["window_count"].values[0, 0] == np.sum((times[:9] >= window[0]) & (times[:9] <= window[1]))
    np.testing.assert_allclose(s["mode_time"].values[0], [times[8], 6.0 - times[8]], rtol=1e-9)
    flight = min(times[8], window[1]) - window[0]
    np.testing.assert_allclose(s["window_time"].values[0], [flight, window[1] - window[0] - flight], rtol=1e-9)
    assert list(ens.to_xarray()["mode"].values) == ["flight", "rest"]


@dataclass(frozen=True)
class SpringParams(Params):
    omega: float = 2.0  # natural frequency [rad/s]
    gain: float = 3.0  # force per metre [N/m]


@numba.njit
def spring_force(t, x, xd, z, p, u):
    u[0] = -p[1] * x[0]


@numba.njit
def spring_rhs(t, x, u, p, dx):
    dx[0] = x[1]
    dx[1] = -p[0] ** 2 * x[0]


def test_an_input_is_summarised_like_a_state():
    system = System("spring", (Variable("x", "m"), Variable("v", "m/s")), SpringParams(), (Mode("free", spring_rhs),),
                    inputs=(Variable("force", "N"),), input_law=spring_force)
    ens = simulate_ensemble(system, [[1.0, 0.0], [0.5, 1.0]], (0.0, 5.0), 0.01,
                            reducers=[Window("force"), Window("x")])
    s = ens.summaries
    assert np.array_equal(s["force_min"].values, -3.0 * s["x_max"].values)
    assert s["force_min"].attrs["units"] == "N"


@numba.njit
def count_upward_zeros(t, x, u, z, p, mode, acc):
    """acc = [crossings of x = 0 upward, last x]."""
    if acc[1] < 0.0 <= x[0]:
        acc[0] += 1.0
    acc[1] = x[0]


def test_a_reducer_of_ones_own():
    custom = Custom("upward_zeros", count_upward_zeros, 2, initial_values=(0.0, np.nan))
    ens = _oscillators(reducers=[custom, Window("x")], save_every=1)
    x = ens["x"]
    expected = np.sum((x[:-1] < 0.0) & (x[1:] >= 0.0), axis=0)
    assert np.array_equal(ens.summaries["upward_zeros"].values[:, 0], expected)
    assert np.array_equal(ens.summaries["upward_zeros"].values[:, 1], x[-1])


def test_summaries_do_not_depend_on_chunks_or_threads():
    reducers = [Window("x", every=3), Last("v", 4), Spectrum("x", FREQUENCIES, start=1.0)]
    a = _oscillators(reducers=reducers, chunk_size=1, workers=1)
    b = _oscillators(reducers=reducers, chunk_size=3, workers=2)
    for name in a.summaries:
        assert np.array_equal(a.summaries[name].values, b.summaries[name].values, equal_nan=True), name


@pytest.mark.parametrize("reducers, field", [
    ([Window("speed")], "reducer.Window.variable"),
    ([Window("x", start=20.0)], "reducer.Window"),
    ([Last("x", 0)], "reducer.Last.count"),
    ([Spectrum("x", (0.0, 1.0))], "reducer.Spectrum.frequencies"),
    ([Custom("a", count_upward_zeros, 2), Custom("b", count_upward_zeros, 2)], "reducers"),
    ([Window("x"), Window("x")], "reducer.name"),
])
def test_bad_reducers_are_named(reducers, field):
    with pytest.raises(ConfigError, match=f"^{field}:"):
        _oscillators(reducers=reducers)
