"""Sea-state statistics: closed forms, DNV-RP-C205 fits, unit handling, and a synthesised record."""

import math

import numpy as np
import pytest
import xarray as xr
from scipy import integrate

from rigdyn.errors import ConfigError
from rigdyn.waves import (
    Jonswap,
    PiersonMoskowitz,
    SeaState,
    equal_energy,
    record_times,
    sea_state,
    sea_state_from_record,
    sea_state_periods,
    spectral_density,
    synthesise,
    wave_components,
)

TWO_PI = 2 * math.pi


def pm_closed_forms(hs, tp):
    """Two-parameter PM, S = (5/16) Hs^2 wp^4 w^-5 exp(-1.25 (wp/w)^4).

    m_n = A/4 B^((n-4)/4) Gamma(1 - n/4) with A = (5/16) Hs^2 wp^4, B = 1.25 wp^4 (x = B/w^4), so
    m0 = Hs^2/16, Te/Tp = Gamma(5/4)/1.25^(1/4), Tm01/Tp = 1/(1.25^(1/4) Gamma(3/4)),
    Tz/Tp = 1/(1.25 pi)^(1/4) and nu^2 = Gamma(1/2)/Gamma(3/4)^2 - 1.
    """
    return {"significant_height": hs, "peak_period": tp,
            "energy_period": tp * math.gamma(1.25) / 1.25**0.25,
            "mean_period": tp / (1.25**0.25 * math.gamma(0.75)),
            "zero_crossing_period": tp / (1.25 * math.pi) ** 0.25,
            "bandwidth_nu": math.sqrt(math.sqrt(math.pi) / math.gamma(0.75) ** 2 - 1)}


@pytest.mark.parametrize("spectrum", [PiersonMoskowitz.from_peak_period(1.0, 8.0),
                                      Jonswap.from_peak_period(1.0, 8.0, gamma=1.0)],
                         ids=["pm_closed_form_moments", "jonswap_gamma_1_quadrature"])
def test_two_parameter_pm_statistics_match_the_closed_forms(spectrum):
    state = sea_state(spectrum)
    for name, value in pm_closed_forms(1.0, 8.0).items():
        assert getattr(state, name) == pytest.approx(value, rel=1e-9), name
    assert state.bandwidth_epsilon == 1.0  # m4 diverges with the w^-5 tail
    # The published ratios (IEC 61400-3 Annex B, DNV-RP-C205 3.5.5), to their three digits.
    assert state.energy_period / 8.0 == pytest.approx(0.857, abs=5e-4)
    assert state.zero_crossing_period / 8.0 == pytest.approx(0.710, abs=5e-4)
    assert state.mean_period / 8.0 == pytest.approx(0.772, abs=5e-4)


def test_thesis_pm_carries_1_25_percent_more_energy_than_the_two_parameter_form():
    thesis = PiersonMoskowitz(0.95)
    assert thesis.form == "thesis"
    two = PiersonMoskowitz.from_peak_period(0.95, TWO_PI / thesis.peak_frequency)
    assert two.form == "two_parameter" and two.shape_b == pytest.approx(thesis.shape_b, rel=1e-14)
    w = np.linspace(0.5, 8.0, 40)
    np.testing.assert_allclose(thesis.density(w) / two.density(w), 8.1 / 8.0, rtol=1e-12)
    assert sea_state(thesis).significant_height / 0.95 == pytest.approx(math.sqrt(8.1 / 8.0), rel=1e-14)
    assert round(sea_state(thesis).significant_height / 0.95, 4) == 1.0062
    assert sea_state(two).significant_height == pytest.approx(0.95, rel=1e-14)


def test_two_parameter_pm_is_jonswap_with_gamma_one():
    pm = PiersonMoskowitz.from_peak_period(2.0, 9.0)
    js = Jonswap.from_peak_period(2.0, 9.0, gamma=1.0)
    w = np.linspace(0.2, 6.0, 60)
    np.testing.assert_allclose(pm.density(w), js.density(w), rtol=1e-12)
    assert pm.peak_frequency == js.peak_frequency


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0, 7.0])
@pytest.mark.parametrize("normalisation", ["dnv", "exact"])
def test_jonswap_period_ratios_match_the_dnv_fits(gamma, normalisation):
    state = sea_state(Jonswap.from_peak_period(1.0, 8.0, gamma=gamma, normalisation=normalisation))
    # DNV-RP-C205 (2010) 3.5.5.4 cubic fits for 1 <= gamma < 7. Their error at gamma = 1, where the
    # closed forms above are exact, is 0.20 % (Tz) and 0.22 % (Tm01); over [1, 7] it stays below that.
    tz = 0.6673 + 0.05037 * gamma - 0.006230 * gamma**2 + 0.0003341 * gamma**3
    tm01 = 0.7303 + 0.04936 * gamma - 0.006556 * gamma**2 + 0.0003610 * gamma**3
    assert state.zero_crossing_period / 8.0 == pytest.approx(tz, rel=2.5e-3)
    assert state.mean_period / 8.0 == pytest.approx(tm01, rel=2.5e-3)
    assert state.peak_period == pytest.approx(8.0, rel=1e-14)


def sampled(spectrum, omega):
    """The same samples as numpy rad/s, numpy Hz, DataArray rad/s and DataArray Hz."""
    s = spectrum.density(omega)
    f = omega / TWO_PI
    hz = xr.DataArray(TWO_PI * s, dims="frequency", attrs={"units": "m2 Hz-1"},
                      coords={"frequency": ("frequency", f, {"units": "Hz"})})
    return {"numpy_rad_s": sea_state(omega, s, units="rad/s"),
            "numpy_hz": sea_state(f, TWO_PI * s, units="Hz"),
            "dataarray_rad_s": sea_state(spectral_density(spectrum, omega)),
            "dataarray_hz": sea_state(hz)}


def test_sampled_statistics_agree_across_numpy_xarray_hz_and_rad_s():
    js = Jonswap.from_peak_period(1.5, 10.0, gamma=3.3)
    states = sampled(js, np.linspace(0.0, 6 * js.peak_frequency, 3001))
    reference = states.pop("numpy_rad_s")
    fields = ["significant_height", "peak_period", "energy_period", "mean_period",
              "zero_crossing_period", "bandwidth_epsilon", "bandwidth_nu"]
    for label, state in states.items():
        for name in fields:
            # The trapezoidal rule is linear: only the 2 pi scalings round differently.
            assert getattr(state, name) == pytest.approx(getattr(reference, name), rel=1e-12), (label, name)
        for n, m in reference.moments.items():
            assert state.moments[n] == pytest.approx(m, rel=1e-12), (label, n)


def test_sampled_spectrum_gives_the_moments_of_the_truncated_spectrum():
    pm = PiersonMoskowitz.from_peak_period(1.0, 8.0)
    wp = pm.peak_frequency
    omega = np.linspace(0.0, 8 * wp, 16_001)
    state = sea_state(omega, pm.density(omega), units="rad/s")
    for n in (-1, 0, 1, 2, 4):
        exact = integrate.quad(lambda w: w**n * float(pm.density(w)), 1e-3 * wp, 8 * wp,
                               points=[wp], epsabs=0, epsrel=1e-12, limit=400)[0]
        # Trapezoidal error (Euler-Maclaurin) h^2/12 (f'(0) - f'(8 wp)) with h = wp/2000, the
        # integrand flat at 0: 2e-10 of m4 and less for the lower moments.
        assert state.moments[n] == pytest.approx(exact, rel=1e-9), n
    # Truncated at 8 wp the spectrum misses exp(-B / w^4) below 1, i.e. 1 - exp(-1.25 / 8^4) of m0.
    assert 1 - state.significant_height**2 == pytest.approx(1 - math.exp(-1.25 / 8**4), rel=1e-6)
    assert 0 < state.bandwidth_epsilon < 1


def test_parabolic_refinement_locates_the_peak_between_samples():
    js = Jonswap.from_peak_period(1.0, 8.0, gamma=3.3)
    wp = js.peak_frequency
    omega = wp * (0.3 + 0.02 * np.arange(200) + 0.0071)  # 2 % spacing, the peak off the samples
    s = js.density(omega)
    state = sea_state(omega, s, units="rad/s")
    bin_error = abs(omega[np.argmax(s)] / wp - 1)
    assert bin_error > 5e-3
    # The peak is skewed (sigma = 0.07 below wp, 0.09 above), so a symmetric parabola keeps a bias of
    # a fraction of the spacing: here 0.20 % against the largest sample's 0.71 %.
    assert abs(state.peak_frequency / wp - 1) < 0.5 * bin_error
    # On a parabola the vertex is exact, on an uneven grid too.
    f = np.array([0.05, 0.08, 0.1, 0.13, 0.14, 0.2])
    parabola = np.maximum(1 - ((f - 0.1234) / 0.05) ** 2, 0.0)
    assert sea_state(f, parabola, units="Hz").peak_period == pytest.approx(1 / 0.1234, rel=1e-12)


def test_statistics_of_a_synthesised_record():
    """Hm0 and Tp of a 6 h record from 200 equal-energy components of a JONSWAP spectrum.

    The record's Hm0 is compared with the discrete spectrum's 4 sqrt(sum a_k^2 / 2), within 4 sd of
    the estimate for a Gaussian sea of this spectrum, sd(m0) = sqrt(2 pi integral S^2 dw / T)
    (Hm0: half of it relatively; 1.2 % here). A random-phase sum with fixed amplitudes scatters less:
    over 200 seeds (12345, indices 0-199) the Hm0 error had sd 0.31 % and at most 0.88 %.
    Tp has no such closed form; over the same 200 seeds, 400 s segments gave a mean of 7.975 s and an
    sd of 0.060 s (largest error 0.20 s): the tolerance is the bias plus 4 sd, 0.27 s.
    """
    js = Jonswap.from_peak_period(1.0, 8.0, gamma=3.3, normalisation="exact")
    cutoff = 5 * js.peak_frequency
    wave = wave_components(js, equal_energy(js, 200, cutoff), amplitude_rule="band_energy")
    step, duration = 0.5, 6 * 3600.0
    record = synthesise(wave, record_times(duration, step, include_endpoint=False), seed=2024)
    state = sea_state_from_record(record["elevation"].values[0], step, segment_duration=400.0)
    square = integrate.quad(lambda w: float(js.density(w)) ** 2, 0, cutoff, points=[js.peak_frequency],
                            limit=400)[0]
    sd_hm0 = 0.5 * math.sqrt(TWO_PI * square / duration) / wave.variance
    assert state.significant_height == pytest.approx(wave.significant_height, rel=4 * sd_hm0)
    assert state.peak_period == pytest.approx(8.0, abs=0.27)


def test_sea_state_from_moments_and_peak_frequency():
    moments = {-1: 1.0, 0: 1.0, 1: 1.0, 2: 1.0, 4: 1.0}  # a single line at 1 rad/s
    state = SeaState.from_moments(moments, 1.0)
    assert state.zero_crossing_period == pytest.approx(TWO_PI)
    assert state.bandwidth_epsilon == 0.0 and state.bandwidth_nu == 0.0
    assert state.peak_frequency == pytest.approx(1.0)


def test_deprecated_periods_are_those_of_sea_state():
    js = Jonswap.from_peak_period(2.0, 8.0)
    with pytest.warns(DeprecationWarning, match="sea_state"):
        old = sea_state_periods(js)
    new = sea_state(js)
    assert (old.peak, old.energy, old.mean, old.zero_crossing) == (
        new.peak_period, new.energy_period, new.mean_period, new.zero_crossing_period)


def _dataarray(f_units, s_units, dims=("frequency",)):
    values = np.ones((3,) * len(dims))
    coords = {d: (d, [0.1, 0.2, 0.3], {} if f_units is None else {"units": f_units}) for d in dims}
    return xr.DataArray(values, dims=dims, coords=coords, attrs={} if s_units is None else {"units": s_units})


@pytest.mark.parametrize("call", [
    lambda: sea_state([0.1, 0.2, 0.3], [1.0, 2.0, 1.0]),  # no units
    lambda: sea_state([0.1, 0.2, 0.3], [1.0, 2.0, 1.0], units="rpm"),
    lambda: sea_state([0.1, 0.3, 0.2], [1.0, 2.0, 1.0], units="Hz"),  # not increasing
    lambda: sea_state([0.1, 0.2, 0.3], [1.0, -2.0, 1.0], units="Hz"),
    lambda: sea_state([0.1, 0.2], [1.0, 2.0], units="Hz"),
    lambda: sea_state(PiersonMoskowitz(1.0), [1.0], units="Hz"),
    lambda: sea_state(_dataarray(None, "m^2/Hz")),
    lambda: sea_state(_dataarray("Hz", None)),
    lambda: sea_state(_dataarray("Hz", "m^2")),
    lambda: sea_state(_dataarray("Hz", "m^2/Hz", dims=("realisation", "frequency"))),
    lambda: sea_state_from_record(np.zeros(100), -0.5),
])
def test_bad_input_is_a_config_error(call):
    with pytest.raises(ConfigError):
        call()


@pytest.mark.parametrize("f_units, s_units", [("Hz", "m^2/Hz"), ("s-1", "m**2 s"), ("rad/s", "m^2 s/rad"),
                                              ("rad s-1", "m2 s rad-1")])
def test_unit_spellings_are_read(f_units, s_units):
    assert sea_state(_dataarray(f_units, s_units)).significant_height > 0
