"""Spectra against closed forms and independent quadrature."""

import math

import numpy as np
import pytest
from scipy import integrate

from rigdyn.errors import ConfigError
from rigdyn.waves import Jonswap, PiersonMoskowitz, sea_state, spectral_density

G = 9.81


def quad_moment(spectrum, n, low=0.0, high=np.inf):
    """Independent quadrature of w^n S(w), split at the peak."""
    wp = spectrum.peak_frequency
    f = lambda w: w**n * float(spectrum.density(w))  # noqa: E731
    pieces = [(low, min(wp, high)), (max(wp, low), high)]
    return sum(integrate.quad(f, a, b, epsabs=0, epsrel=1e-12, limit=400)[0] for a, b in pieces if b > a)


@pytest.mark.parametrize("hs", [1e-3, 0.95, 4.0])
def test_pm_peak_is_where_the_density_is_largest(hs):
    pm = PiersonMoskowitz(hs)
    assert pm.peak_frequency == pytest.approx(0.4 * math.sqrt(G / hs), rel=1e-12)
    w = np.linspace(0.5, 2.0, 200_001) * pm.peak_frequency
    assert w[np.argmax(pm.density(w))] == pytest.approx(pm.peak_frequency, rel=2e-5)


@pytest.mark.parametrize("n", [-1, 0, 1, 2, 3])
def test_pm_closed_form_moments_match_quadrature(n):
    pm = PiersonMoskowitz(0.95)
    assert pm.moment(n) == pytest.approx(quad_moment(pm, n), rel=1e-9)


def test_pm_m0_is_hs_squared_over_15_8():
    pm = PiersonMoskowitz(2.0)
    assert pm.m0 == pytest.approx(8.1e-3 / (4 * 0.032) * 2.0**2, rel=1e-14)
    assert pm.m0 == pytest.approx(2.0**2 / 15.8, rel=2e-4)  # 15.8 is the rounded 15.802


@pytest.mark.parametrize("w", [0.8, 1.2854, 2.0, 7.0])
def test_pm_cumulative_closed_form_matches_quadrature(w):
    pm = PiersonMoskowitz(0.95)
    assert float(pm.cumulative(w)) == pytest.approx(quad_moment(pm, 0, high=w), rel=1e-10)


@pytest.mark.parametrize("sigma", [(0.07, 0.09), (0.01, 0.02)])
def test_jonswap_cumulative_panels_match_adaptive_quadrature(sigma):
    js = Jonswap(1.2, 0.9, gamma=5.0, sigma_low=sigma[0], sigma_high=sigma[1])
    w = js.peak_frequency * np.array([0.45, 0.8, 0.97, 1.0, 1.004, 1.1, 1.6, 3.0, 12.0, 80.0])
    reference = [quad_moment(js, 0, high=x) for x in w]
    np.testing.assert_allclose(js.cumulative(w), reference, rtol=1e-12)
    # One call: every frequency is a panel edge, so differences are band integrals.
    np.testing.assert_allclose(js.cumulative(w[[3, 5]]), js.cumulative(w)[[3, 5]], rtol=1e-14)


def test_pm_periods_from_closed_form_moments():
    pm = PiersonMoskowitz(0.95)
    periods = sea_state(pm)
    b = pm.shape_b
    # Te = 2 pi m_-1/m0 = 2 pi B^-1/4 Gamma(5/4); Tz = 2 pi sqrt(m0/m2) = 2 pi B^-1/4 / sqrt(Gamma(1/2))
    assert periods.energy_period == pytest.approx(2 * math.pi * b**-0.25 * math.gamma(1.25), rel=1e-12)
    tz = 2 * math.pi * b**-0.25 / math.sqrt(math.sqrt(math.pi))
    assert periods.zero_crossing_period == pytest.approx(tz, rel=1e-12)
    assert (periods.zero_crossing_period < periods.mean_period < periods.energy_period
            < periods.peak_period)


def test_jonswap_with_gamma_one_is_the_two_parameter_pm():
    pm = PiersonMoskowitz(0.95)
    js = Jonswap(0.95, pm.peak_frequency, gamma=1.0)
    w = np.linspace(0.3, 10, 50)
    # Eq. 6.11 has alpha = 8.1e-3; the two-parameter form (5/16) Hs^2 wp^4 gives 8.0e-3.
    # rtol: exp(-x) with x up to 415 at w = 0.3 carries a relative rounding error of about x eps.
    np.testing.assert_allclose(js.density(w) * 8.1 / 8.0, pm.density(w), rtol=1e-12)


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
def test_jonswap_exact_normalisation_gives_hs(gamma):
    js = Jonswap(1.5, 0.7, gamma=gamma, normalisation="exact")
    assert 4 * math.sqrt(quad_moment(js, 0)) == pytest.approx(1.5, rel=1e-9)
    dnv = Jonswap(1.5, 0.7, gamma=gamma)
    assert dnv.spectral_significant_height == pytest.approx(1.5, rel=0.02)  # DNV's A_gamma is approximate


def test_jonswap_peak_enhancement_and_tp_constructor():
    js = Jonswap.from_peak_period(2.0, 8.0, gamma=3.3)
    wp = 2 * math.pi / 8.0
    w = np.linspace(0.5, 1.5, 100_001) * wp
    assert w[np.argmax(js.density(w))] == pytest.approx(wp, rel=1e-3)
    base = Jonswap(2.0, wp, gamma=1.0)
    ratio = float(js.density(wp) / base.density(wp))
    assert ratio == pytest.approx(3.3 * (1 - 0.287 * math.log(3.3)), rel=1e-12)
    assert sea_state(js).peak_period == pytest.approx(8.0, rel=1e-14)


def test_spectral_density_dataarray_has_units():
    da = spectral_density(PiersonMoskowitz(1.0), np.linspace(0, 5, 11))
    assert da.attrs["units"] == "m^2 s/rad" and da["omega"].attrs["units"] == "rad/s"
    assert float(da[0]) == 0.0


@pytest.mark.parametrize("make", [lambda: PiersonMoskowitz(-1.0), lambda: Jonswap(1.0, 0.5, gamma=0.5),
                                  lambda: Jonswap(1.0, 0.5, normalisation="x"),
                                  lambda: PiersonMoskowitz(1.0).moment(4),
                                  lambda: PiersonMoskowitz(1.0).density([-1.0])])
def test_bad_input_is_a_config_error(make):
    with pytest.raises(ConfigError):
        make()
