"""Least squares with covariance against the closed-form linear regression and by coverage."""

import numpy as np
import pytest

from rigdyn.errors import ConfigError
from rigdyn.identify import fit_least_squares


def line(x, a, b):
    return a + b * x


def test_straight_line_matches_ordinary_least_squares_formulas():
    rng = np.random.default_rng(2)
    x = np.linspace(0, 10, 50)
    y = 1.5 + 0.3 * x + rng.normal(0, 0.2, x.size)
    fit = fit_least_squares(line, x, y, [0.0, 0.0], names=("a", "b"), units=("m", "m/s"))
    design = np.stack([np.ones_like(x), x], axis=1)
    coef, rss = np.linalg.lstsq(design, y, rcond=None)[:2]
    cov = rss[0] / (x.size - 2) * np.linalg.inv(design.T @ design)
    assert np.allclose(fit.values, coef, rtol=1e-10)
    assert np.allclose(fit.covariance, cov, rtol=1e-8)
    assert fit["b"] == fit.params["b"] and fit.error("a") == fit.stderr[0] and fit.units == ("m", "m/s")
    assert np.allclose(fit.residuals, y - design @ coef, atol=1e-12) and fit.dof == 48 and fit.success
    assert np.allclose(np.diag(fit.correlation), 1.0)


def test_standard_errors_cover_the_truth_at_the_nominal_rate():
    """Over 200 noisy exponential decays the 1-sigma intervals hold the truth about 68 % of the time."""
    rng = np.random.default_rng(7)
    t = np.linspace(0, 3, 60)
    hits = []
    for _ in range(200):
        y = 2.0 * np.exp(-1.3 * t) + rng.normal(0, 0.05, t.size)
        fit = fit_least_squares(lambda t, a, k: a * np.exp(-k * t), t, y, [1.0, 1.0], names=("a", "k"))
        hits.append(abs(fit["k"] - 1.3) <= fit.error("k"))
    # binomial(200, 0.683): mean 137, sd 6.6; four sd either way
    assert 110 <= sum(hits) <= 163


def test_absolute_sigma_keeps_the_given_noise_level():
    x = np.linspace(0, 1, 20)
    y = line(x, 1.0, 2.0) + 0.01 * np.sin(37 * x)
    fixed = fit_least_squares(line, x, y, [0, 0], names=("a", "b"), sigma=0.5, absolute_sigma=True)
    design = np.stack([np.ones_like(x), x], axis=1)
    assert np.allclose(fixed.covariance, 0.25 * np.linalg.inv(design.T @ design), rtol=1e-8)


@pytest.mark.parametrize("kwargs, field", [
    (dict(x=[0, 1, 2], y=[0, 1], p0=[0, 0], names=("a", "b")), "y"),
    (dict(x=[0, 1, 2], y=[0, 1, np.nan], p0=[0, 0], names=("a", "b")), "y"),
    (dict(x=[0, 1, 2], y=[0, 1, 2], p0=[0, 0], names=("a",)), "names"),
    (dict(x=[0, 1], y=[0, 1], p0=[0, 0], names=("a", "b")), "y"),
    (dict(x=[0, 1, 2], y=[0, 1, 2], p0=[0, 0], names=("a", "b"), sigma=0.0), "sigma"),
])
def test_bad_input_raises_config_error(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        fit_least_squares(line, **kwargs)
