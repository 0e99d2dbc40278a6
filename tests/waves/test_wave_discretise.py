"""Equal-energy (Eq. 6.12) and uniform discretisations: check values and energy partitions."""

import numpy as np
import pytest
from scipy import integrate, optimize

from rigdyn.errors import ConfigError
from rigdyn.waves import Jonswap, PiersonMoskowitz, equal_energy, uniform


def test_eq_6_12_check_case():
    bands = equal_energy(PiersonMoskowitz(0.95), 5, 5.0)
    np.testing.assert_allclose(bands.frequency, [1.2057, 1.3871, 1.6034, 1.9656, 5.0], atol=5e-5)
    assert bands.edges[0] == 0.0 and bands.frequency[-1] == 5.0
    np.testing.assert_allclose(bands.width, np.diff(np.r_[0, bands.frequency]))
    assert len(set(np.round(bands.width, 12))) == 5  # Eq. 6.14: the increments differ


@pytest.mark.parametrize("hs, r, cutoff", [(0.95, 5, 5.0), (1.0, 10, 2.5), (0.2, 30, 40.0)])
def test_each_band_holds_k_over_r_of_the_energy_below_cutoff(hs, r, cutoff):
    pm = PiersonMoskowitz(hs)
    bands = equal_energy(pm, r, cutoff)
    k = np.arange(1, r + 1)
    # closed-form cumulative energy
    np.testing.assert_allclose(pm.cumulative(bands.frequency) / pm.cumulative(cutoff), k / r,
                               rtol=1e-12, atol=0)
    # independent quadrature of S over each band
    f = lambda w: float(pm.density(w))  # noqa: E731
    band = [integrate.quad(f, a, b, epsabs=0, epsrel=1e-13, limit=200)[0]
            for a, b in zip(bands.edges[:-1], bands.edges[1:])]
    np.testing.assert_allclose(np.array(band) / sum(band), 1 / r, rtol=1e-12)


def test_numeric_inversion_reproduces_the_closed_form():
    pm = PiersonMoskowitz(0.95)
    closed = equal_energy(pm, 12, 6.0, method="closed_form")
    numeric = equal_energy(pm, 12, 6.0, method="numeric")
    np.testing.assert_allclose(numeric.edges, closed.edges, rtol=1e-12)


def test_equal_energy_for_jonswap():
    js = Jonswap(1.0, 0.8, gamma=3.3)
    bands = equal_energy(js, 8, 4.0)
    share = np.diff(js.cumulative(bands.edges)) / float(js.cumulative(4.0))
    np.testing.assert_allclose(share, 1 / 8, rtol=1e-10)


def test_100_jonswap_bands_match_a_band_by_band_quadrature_inversion():
    js = Jonswap(1.0, 0.8, gamma=3.3)
    r, cutoff, wp = 100, 4.0, js.peak_frequency
    f = lambda w: float(js.density(w))  # noqa: E731

    def quad(a, b):
        points = [wp] if a < wp < b else None
        return integrate.quad(f, a, b, points=points, epsabs=0, epsrel=1e-12, limit=200)[0]

    # Reference: adaptive quadrature of each band from the previous edge, Newton on its energy.
    share = quad(0.0, cutoff) / r
    edges = [optimize.brentq(lambda w: quad(0.0, w) - share, 0.1, cutoff, xtol=1e-14, rtol=1e-15)]
    for _ in range(r - 2):
        low = edges[-1]
        edges.append(optimize.newton(lambda w: quad(low, w) - share, low + share / f(low), fprime=f,
                                     tol=1e-15, maxiter=50))
    bands = equal_energy(js, r, cutoff)
    # Observed agreement 8e-15; quad's 1e-12 per band would allow about 1e-12 at the last edges.
    np.testing.assert_allclose(bands.frequency[:-1], edges, rtol=1e-12)
    assert bands.frequency[-1] == cutoff


def test_uniform_bands():
    bands = uniform(4, 2.0, lowest=0.4)
    np.testing.assert_allclose(bands.edges, [0.4, 0.8, 1.2, 1.6, 2.0], rtol=1e-15)
    np.testing.assert_allclose(bands.width, 0.4, rtol=1e-14)
    assert bands.method == "uniform" and bands.components == 4


@pytest.mark.parametrize("call", [lambda: equal_energy(PiersonMoskowitz(1.0), 0, 5.0),
                                  lambda: equal_energy(PiersonMoskowitz(1.0), 5, -1.0),
                                  lambda: equal_energy(Jonswap(1.0, 0.8), 5, 5.0, method="closed_form"),
                                  lambda: uniform(3, 1.0, lowest=2.0)])
def test_bad_input(call):
    with pytest.raises(ConfigError):
        call()
