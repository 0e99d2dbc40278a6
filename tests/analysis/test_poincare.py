"""Stroboscopic sampling and section crossings, checked against closed-form trajectories."""

import numpy as np
import pytest
import xarray as xr

from rigdyn.analysis import section_crossings, stroboscopic
from rigdyn.errors import ConfigError

OMEGA = 2.0  # rad/s
PERIOD = 2 * np.pi / OMEGA  # s


def harmonic(t):
    """State (x, v) of x = cos(omega t) and its derivative, time on axis 0."""
    return np.column_stack([np.cos(OMEGA * t), -OMEGA * np.sin(OMEGA * t)])


def harmonic_rate(t):
    return np.column_stack([-OMEGA * np.sin(OMEGA * t), -OMEGA**2 * np.cos(OMEGA * t)])


@pytest.fixture
def irregular_times():
    """A non-uniform grid of about 30 samples per period over 20 periods."""
    rng = np.random.default_rng(np.random.SeedSequence(7))
    return np.sort(np.concatenate([[0.0, 20 * PERIOD], rng.uniform(0, 20 * PERIOD, 600)]))


def test_samples_of_a_periodic_response_are_constant(irregular_times):
    t = irregular_times
    t0 = 0.37 * PERIOD
    expected = harmonic(np.array([t0]))[0]
    h = np.max(np.diff(t))
    errors = {}
    for method in ("linear", "cubic", "hermite"):
        rate = harmonic_rate(t) if method == "hermite" else None
        t_k, x_k = stroboscopic(t, harmonic(t), PERIOD, t0=t0, dxdt=rate, method=method)
        assert t_k.size == 20
        np.testing.assert_allclose(np.diff(t_k), PERIOD, rtol=1e-12)
        errors[method] = np.max(np.abs(x_k - expected))
    # Interpolation error bounds h^2/8 max|x''| and h^4/384 max|x''''| (velocity: one more omega).
    assert errors["linear"] <= h**2 / 8 * OMEGA**3
    assert errors["hermite"] <= h**4 / 384 * OMEGA**5
    assert errors["hermite"] < errors["cubic"] < errors["linear"]


def test_hermite_is_the_default_when_derivatives_are_given(irregular_times):
    t = irregular_times
    _, implied = stroboscopic(t, harmonic(t), PERIOD, dxdt=harmonic_rate(t))
    _, explicit = stroboscopic(t, harmonic(t), PERIOD, dxdt=harmonic_rate(t), method="hermite")
    _, linear = stroboscopic(t, harmonic(t), PERIOD)
    np.testing.assert_array_equal(implied, explicit)
    assert not np.allclose(implied, linear, rtol=0, atol=1e-9)


def test_phase_offset_and_transient_select_the_sample_times():
    t = np.linspace(0, 10 * PERIOD, 2001)
    # Any t0 congruent to 0.25 T gives the same grid; the transient drops the first 3.5 periods.
    for t0 in (0.25 * PERIOD, -100.75 * PERIOD, 7.25 * PERIOD):
        t_k, _ = stroboscopic(t, harmonic(t), PERIOD, t0=t0, transient=3.5 * PERIOD)
        np.testing.assert_allclose(t_k, (np.arange(4, 10) + 0.25) * PERIOD, rtol=1e-12)


def test_sample_times_on_the_record_ends_are_kept():
    t = np.linspace(0, 5 * PERIOD, 501)
    t_k, x_k = stroboscopic(t, harmonic(t), PERIOD)
    assert t_k.size == 6 and t_k[0] == t[0] and t_k[-1] == t[-1]
    np.testing.assert_allclose(x_k, [[1.0, 0.0]] * 6, atol=1e-12)


def test_a_transient_longer_than_the_record_gives_no_sample():
    t = np.linspace(0, 2 * PERIOD, 101)
    t_k, x_k = stroboscopic(t, harmonic(t), PERIOD, transient=3 * PERIOD)
    assert t_k.shape == (0,) and x_k.shape == (0, 2)


def test_xarray_input_keeps_dimensions_and_coordinates(irregular_times):
    t = irregular_times
    t_k, x_k = stroboscopic(t, harmonic(t), PERIOD, t0=0.1)
    states = xr.DataArray(
        harmonic(t).T,
        dims=("component", "time"),
        coords={"time": ("time", t, {"units": "s"}), "component": ["x", "v"]},
        attrs={"units": "m, m/s"},
    )
    sampled = stroboscopic(None, states, PERIOD, t0=0.1)
    assert sampled.dims == ("component", "time") and sampled.attrs == states.attrs
    assert sampled["time"].attrs == {"units": "s"}
    assert list(sampled["component"].values) == ["x", "v"]
    np.testing.assert_array_equal(sampled["time"].values, t_k)
    np.testing.assert_allclose(sampled.values, x_k.T, rtol=1e-14)

    dataset = xr.Dataset(
        {"x": ("time", harmonic(t)[:, 0]), "v": ("time", harmonic(t)[:, 1]), "omega": OMEGA},
        coords={"time": t},
    )
    rates = xr.Dataset(
        {"x": ("time", harmonic_rate(t)[:, 0]), "v": ("time", harmonic_rate(t)[:, 1])},
        coords={"time": t},
    )
    strobed = stroboscopic(None, dataset, PERIOD, t0=0.1, dxdt=rates)
    assert float(strobed["omega"]) == OMEGA
    bound = np.max(np.diff(t)) ** 4 / 384 * OMEGA**5  # cubic Hermite error bound
    np.testing.assert_allclose(strobed["x"].values, np.cos(OMEGA * t_k), atol=bound)
    np.testing.assert_allclose(strobed["v"].values, -OMEGA * np.sin(OMEGA * t_k), atol=bound)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"t": [0.0, 2.0, 1.0, 3.0]}, "t"),
        ({"period": 0.0}, "period"),
        ({"transient": -1.0}, "transient"),
        ({"method": "hermite"}, "dxdt"),
        ({"dxdt": np.zeros((4, 2)), "method": "linear"}, "method"),
        ({"method": "quadratic"}, "method"),
        ({"x": np.zeros((3, 2))}, "x"),
    ],
)
def test_stroboscopic_rejects_bad_input(kwargs, field):
    arguments = {"t": [0.0, 1.0, 2.0, 3.0], "x": np.zeros((4, 2)), "period": 1.0, **kwargs}
    with pytest.raises(ConfigError) as error:
        stroboscopic(arguments.pop("t"), arguments.pop("x"), arguments.pop("period"), **arguments)
    assert error.value.field == field


def test_stroboscopic_needs_times_from_exactly_one_place():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ConfigError):
        stroboscopic(t, xr.DataArray(t, dims="time", coords={"time": t}), 0.5)
    with pytest.raises(ConfigError):
        stroboscopic(None, t, 0.5)
    with pytest.raises(ConfigError, match="time"):
        stroboscopic(None, xr.DataArray(t, dims="sample", coords={"sample": t}), 0.5)


def test_crossings_of_a_sine_fall_on_multiples_of_pi():
    h = 0.05
    t = np.arange(0.01, 20.0, h)
    states = np.column_stack([np.sin(t), np.cos(t)])
    expected = {1: 2 * np.pi * np.arange(1, 4), -1: np.pi * np.array([1, 3, 5])}
    expected[0] = np.sort(np.concatenate([expected[1], expected[-1]]))
    for direction, times in expected.items():
        t_c, x_c = section_crossings(t, states, lambda x: x[:, 0], direction=direction)
        # Linear interpolation error is O(h^2); h^2 bounds it with a wide margin.
        np.testing.assert_allclose(t_c, times, atol=h**2)
        np.testing.assert_allclose(x_c[:, 1], np.cos(times), atol=h**2)
        np.testing.assert_allclose(x_c[:, 0], 0.0, atol=h**2)


def test_crossings_at_a_nonzero_level():
    t = np.linspace(0, 2 * np.pi, 4001)
    t_c, _ = section_crossings(t, np.sin(t), lambda x: x, level=0.5, direction=1)
    np.testing.assert_allclose(t_c, [np.pi / 6], atol=1e-6)


@pytest.mark.parametrize(
    ("values", "direction", "count"),
    [
        ([-1.0, 0.0, 1.0], 0, 1),  # through the level at a sample: found once
        ([1.0, 0.0, -1.0], 0, 1),
        ([-1.0, 0.0, -1.0], 1, 1),  # a touch from below: up and down at the same time
        ([-1.0, 0.0, -1.0], -1, 1),
        ([1.0, 0.0, 1.0], 0, 0),  # a touch from above stays above
    ],
)
def test_samples_exactly_on_the_level(values, direction, count):
    t_c, _ = section_crossings([0.0, 1.0, 2.0], values, lambda x: x, direction=direction)
    assert t_c.size == count
    assert np.all(t_c == 1.0)


def test_section_crossings_rejects_bad_input():
    t, x = np.linspace(0, 1, 5), np.zeros((5, 2))
    with pytest.raises(ConfigError, match="direction"):
        section_crossings(t, x, lambda s: s[:, 0], direction=2)
    with pytest.raises(ConfigError, match="section"):
        section_crossings(t, x, lambda s: s)
    with pytest.raises(ConfigError, match="t"):
        section_crossings(t[::-1], x, lambda s: s[:, 0])
