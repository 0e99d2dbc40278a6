"""The bit-rock torque law against quadrature of Eq. A.1, its limits, and its identification."""

import math
from fractions import Fraction

import numpy as np
import pytest

from rigdyn.drillstring.presets import PDC_3_875_RADIUS, TABLE_3_1, load_table, table_3_3_law, table_3_3_laws
from rigdyn.drillstring.torque import (SERIES_THRESHOLD, TorqueLaw, breakaway_torque, decay_shape_values,
                                       equivalent_friction, fit_torque_law, fit_torque_law_by_wob, slip_torque,
                                       slip_torque_quadrature, slip_torque_slope, wob_groups)
from rigdyn.errors import ConfigError

RPM = math.pi / 30


@pytest.mark.parametrize("unit", ["rpm", "rad/s"])
def test_closed_form_matches_quadrature_of_eq_a1(unit):
    """Every Table 3.3 row, speeds from 0 through the series switch to 60 rpm: within 1e-8 N m."""
    speeds = np.concatenate([[0.0, 1e-9, 1e-4], np.linspace(0.01, 60 * RPM, 37)])
    for law in table_3_3_laws(unit):
        closed = slip_torque(speeds, law)
        reference = np.array([slip_torque_quadrature(w, law, PDC_3_875_RADIUS) for w in speeds])
        assert np.max(np.abs(closed - reference)) < 1e-8


def test_quadrature_does_not_depend_on_the_radius():
    law = table_3_3_law(2.19, "rpm")
    a, b = (slip_torque_quadrature(2.0, law, r) for r in (0.03, 0.2))
    assert abs(a - b) < 1e-10


def test_continuous_at_zero_and_across_the_series_switch():
    law = table_3_3_law(2.19, "rpm")
    assert abs(float(slip_torque(0.0, law)) - breakaway_torque(law)) < 1e-12
    assert abs(float(slip_torque(1e-12, law)) - breakaway_torque(law)) < 1e-10
    x = np.array([np.nextafter(SERIES_THRESHOLD, 0.0), SERIES_THRESHOLD])  # series | closed form
    g = decay_shape_values(x)
    assert abs(g[1] - g[0]) < 1e-15
    assert abs(decay_shape_values(np.array([0.0]))[0] - 1 / 3) < 1e-16


def test_series_is_accurate_where_the_closed_form_cancels():
    """Near 0 the closed form loses digits as 6 eps / x^3; the series agrees with its first terms
    to the next term, x^5 / 960, plus the rounding of two double-precision evaluations (a few ulp:
    below x ~ 0.01 the next term is smaller than one ulp of g ~ 1/3)."""
    x = np.array([1e-6, 1e-3, 0.1])
    series = decay_shape_values(x)
    truncated = 1 / 3 - x / 4 + x**2 / 10 - x**3 / 36 + x**4 / 168
    assert np.allclose(series, truncated, rtol=0, atol=x**5 / 900 + 4 * np.spacing(truncated))


def test_series_is_within_a_few_ulp_of_the_exact_sum():
    """On |x| < 1 the evaluated series of g against the same series summed exactly in rationals (40
    terms, far beyond double precision) at the floats themselves: a few ulp at most."""
    x = np.concatenate([np.linspace(-0.999, 0.999, 301), [1e-9, 1e-6, 1e-3, -1e-3]])
    terms = [Fraction((-1) ** n, math.factorial(n) * (n + 3)) for n in range(40)]
    exact = np.array([float(sum(c * Fraction(v) ** n for n, c in enumerate(terms))) for v in x])
    assert np.all(np.abs(decay_shape_values(x) - exact) <= 4 * np.spacing(exact))


def test_torque_limits_break_away_kinetic_and_stribeck():
    law = TorqueLaw(2000.0, 0.006, 0.004, 0.5, 0.0, "rad/s")
    assert breakaway_torque(law) == pytest.approx(2 / 3 * 0.006 * 2000)
    assert float(slip_torque(1e4, law)) == pytest.approx(2 / 3 * 0.004 * 2000, rel=1e-4)  # decay gone: kinetic
    stribeck = TorqueLaw(2000.0, 0.004, 0.004, 0.0, 1e-4, "rad/s")
    assert float(slip_torque(3.0, stribeck)) == pytest.approx(2 / 3 * 0.004 * 2000 + 0.5 * 2000 * 1e-4 * 3.0)


def test_the_rpm_and_rad_s_readings_differ_by_the_speed_unit_only():
    rpm, rad = table_3_3_law(2.19, "rpm"), table_3_3_law(2.19, "rad/s")
    assert float(slip_torque(10 * RPM, rpm)) == pytest.approx(float(slip_torque(10.0, rad)), rel=1e-14)


def test_zero_rows_kinetic_and_literal_readings():
    kinetic = {round(law.wob): law for law in table_3_3_laws("rad/s", "kinetic")}
    literal = {round(law.wob): law for law in table_3_3_laws("rad/s", "literal")}
    for wob, expected in ((940, 2.820), (850, 2.493)):
        assert np.allclose(slip_torque([0.0, 1.0, 10.0], kinetic[wob]), expected, atol=5e-4)
        assert np.allclose(slip_torque([0.0, 1.0, 10.0], literal[wob]), 0.0, atol=1e-15)


def test_equivalent_friction_starts_at_mu_s():
    law = table_3_3_law(2.19, "rpm")
    mu = equivalent_friction([0.0], law, PDC_3_875_RADIUS)[0]
    assert mu == pytest.approx(law.lambda_s / PDC_3_875_RADIUS, rel=1e-12)


def test_slope_matches_finite_differences():
    law = table_3_3_law(1.88, "rad/s")
    w = np.array([1e-4, 0.3, 1.0, 3.0, 20.0])
    h = 1e-6
    numeric = (slip_torque(w + h, law) - slip_torque(w - h, law)) / (2 * h)
    assert np.allclose(slip_torque_slope(w, law), numeric, rtol=1e-6, atol=1e-8)


def test_bad_input_raises_config_error():
    with pytest.raises(ConfigError, match="speed_unit"):
        TorqueLaw(1.0, 0.1, 0.1, 0.1, 0.0, "rev/min")
    with pytest.raises(ConfigError, match="lambda_k"):
        TorqueLaw(1.0, 0.1, -0.1, 0.1, 0.0)
    with pytest.raises(ConfigError, match="speed"):
        slip_torque([-1.0], table_3_3_law(2.19))
    with pytest.raises(ConfigError, match="wob_kn"):
        table_3_3_law(3.0)


def _synthetic_table(law: TorqueLaw, noise: float, seed: int):
    rng = np.random.default_rng(seed)
    speed = np.linspace(0.5, 60.0, 40) * RPM
    wob = law.wob + rng.normal(0.0, 15.0, speed.size)
    tob = np.array([float(slip_torque(w, law.with_wob(W))) for w, W in zip(speed, wob)])
    return speed, tob + rng.normal(0.0, noise, speed.size), wob


def test_fit_recovers_known_parameters_within_their_uncertainties():
    truth = table_3_3_law(2.19, "rpm")
    speed, tob, wob = _synthetic_table(truth, noise=0.05, seed=7)
    fit = fit_torque_law(speed, tob, wob, law_speed_unit="rpm")
    for name in ("lambda_s", "lambda_k", "lambda_d", "lambda_str"):
        assert abs(fit.fit[name] - getattr(truth, name)) <= 3 * fit.fit.error(name), name
    assert 0.5 * 0.05 < fit.rms_nm < 1.5 * 0.05  # the residual scatter is the noise put in


def test_fit_with_known_noise_gives_absolute_uncertainties():
    truth = table_3_3_law(1.57, "rpm")
    speed, tob, wob = _synthetic_table(truth, noise=0.02, seed=3)
    fit = fit_torque_law(speed, tob, wob, law_speed_unit="rpm", sigma=0.02)
    assert abs(fit.law.lambda_k - truth.lambda_k) <= 3 * fit.fit.error("lambda_k")
    assert np.all(fit.fit.values >= 0)  # bounds


def test_constant_friction_fit_is_the_mean_ratio():
    wob = np.array([900.0, 950.0, 980.0])
    tob = 2 / 3 * 0.0045 * wob
    fit = fit_torque_law(np.array([1.0, 2.0, 3.0]), tob, wob, law_speed_unit="rad/s", constant_friction=True)
    assert fit.law.lambda_k == pytest.approx(0.0045, rel=1e-10)
    assert fit.law.lambda_s == fit.law.lambda_k and fit.law.lambda_d == 0.0


def test_raw_table_splits_into_its_wob_levels():
    t = load_table(TABLE_3_1)
    groups = wob_groups(1000 * t["wob_kn"])
    assert [g.size for g in groups] == [6, 6]
    fits = fit_torque_law_by_wob(t["bit_speed_rpm"] * RPM, t["tob_nm"], 1000 * t["wob_kn"], law_speed_unit="rpm")
    assert len(fits) == 2 and all(f.rms_nm < 0.5 for f in fits)
