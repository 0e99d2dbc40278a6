"""Monte-Carlo estimators checked against textbook values and seeded coverage simulations."""

import numpy as np
import pytest
from scipy import stats

from rigdyn.analysis import (
    histogram_density,
    kernel_density,
    mean_interval,
    proportion_interval,
    quantile_interval,
)
from rigdyn.errors import ConfigError


def rng(seed):
    return np.random.default_rng(np.random.SeedSequence(seed))


def test_mean_interval_by_hand():
    # mean 3, s = sqrt(2.5), t(0.975, 4) = 2.7764: half-width 2.7764 * sqrt(2.5 / 5) = 1.9632.
    estimate = mean_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    assert estimate.mean == 3.0 and estimate.n == 5
    assert estimate.std_error == pytest.approx(np.sqrt(0.5))
    assert (estimate.low, estimate.high) == pytest.approx((3 - 1.9632, 3 + 1.9632), abs=1e-4)
    normal = mean_interval([1.0, 2.0, 3.0, 4.0, 5.0], method="normal", confidence=0.9)
    assert normal.high - normal.mean == pytest.approx(1.6449 * np.sqrt(0.5), abs=1e-4)


def test_mean_interval_coverage():
    generator = rng(2024)
    mu, n, runs = 3.0, 10, 2000
    covered = {"t": 0, "normal": 0}
    for _ in range(runs):
        samples = generator.normal(mu, 2.0, n)
        for method in covered:
            estimate = mean_interval(samples, method=method)
            covered[method] += estimate.low <= mu <= estimate.high
    # Binomial(2000, 0.95) has a standard deviation of 0.5 %; the normal interval with n = 10
    # covers only about 92 %.
    assert 0.935 <= covered["t"] / runs <= 0.965
    assert covered["normal"] < covered["t"]


@pytest.mark.parametrize(
    ("successes", "trials", "low", "high"),
    [  # Newcombe, Stat. Med. 17 (1998), table II, Wilson score interval without correction.
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
        (0, 40, 0.0, 0.0876),
    ],
)
def test_wilson_interval_textbook_values(successes, trials, low, high):
    estimate = proportion_interval(successes, trials)
    assert estimate.proportion == successes / trials
    assert (estimate.low, estimate.high) == pytest.approx((low, high), abs=5e-5)


def test_wilson_interval_is_symmetric_in_successes_and_failures():
    upper = proportion_interval(40, 40, confidence=0.99)
    lower = proportion_interval(0, 40, confidence=0.99)
    assert upper.high == 1.0
    assert upper.low == pytest.approx(1 - lower.high, abs=1e-12)


def test_median_interval_ranks_for_one_hundred_samples():
    # Distribution-free 95 % interval for the median of 100 samples: ranks 40 and 61.
    samples = rng(5).permutation(np.arange(1.0, 101.0))
    estimate = quantile_interval(samples, 0.5)
    assert (estimate.low, estimate.high) == (40.0, 61.0)
    assert estimate.value == 50.5


def test_quantile_interval_coverage_and_small_samples():
    generator = rng(99)
    true_q90 = stats.expon.ppf(0.9)
    runs = 1000
    covered = 0
    for _ in range(runs):
        estimate = quantile_interval(generator.exponential(size=60), 0.9)
        covered += estimate.low <= true_q90 <= estimate.high
    assert covered / runs >= 0.93  # the interval is conservative: coverage >= 95 % in theory
    # Five samples cannot bound the 90 % quantile from above at 95 %.
    assert quantile_interval([1.0, 2.0, 3.0, 4.0, 5.0], 0.9).high == np.inf


def test_histogram_density_of_a_normal_sample():
    samples = rng(1).standard_normal(20000)
    result = histogram_density(samples, 30, limits=(-3.0, 3.0))
    inside = np.mean(np.abs(samples) <= 3.0)
    reference, _ = np.histogram(samples, bins=30, range=(-3.0, 3.0), density=True)
    # numpy renormalises to the samples inside the bins; rigdyn divides by all samples.
    np.testing.assert_allclose(result.density, reference * inside, rtol=1e-12)
    assert result.counts.sum() == round(inside * samples.size) and result.n == samples.size
    edges = result.edges
    bin_mean = np.diff(stats.norm.cdf(edges)) / np.diff(edges)
    contained = (result.low <= bin_mean) & (bin_mean <= result.high)
    assert contained.mean() >= 0.85  # pointwise 95 % intervals over 30 bins
    assert np.all(result.low <= result.density) and np.all(result.density <= result.high)


def test_histogram_interval_matches_the_wilson_interval_of_each_bin():
    samples = rng(8).uniform(0.0, 2.0, 400)
    result = histogram_density(samples, [0.0, 0.5, 2.0])
    for i, width in enumerate([0.5, 1.5]):
        wilson = proportion_interval(int(result.counts[i]), 400)
        assert result.low[i] == pytest.approx(wilson.low / width, rel=1e-12)
        assert result.high[i] == pytest.approx(wilson.high / width, rel=1e-12)


def test_kernel_density_of_a_normal_sample():
    samples = rng(4).standard_normal(2000)
    grid = np.linspace(-3.0, 3.0, 61)
    result = kernel_density(samples, grid, n_boot=400, seed=12)
    np.testing.assert_allclose(result.density, stats.gaussian_kde(samples)(grid), rtol=1e-10)
    assert np.max(np.abs(result.density - stats.norm.pdf(grid))) < 0.03
    h = result.bandwidth
    assert h == pytest.approx(samples.std(ddof=1) * 2000 ** (-1 / 5))  # Scott's rule
    # With h fixed, the band is for the normal density smoothed by the kernel, N(0, 1 + h^2).
    smoothed = stats.norm.pdf(grid, scale=np.hypot(1.0, h))
    assert np.mean((result.low <= smoothed) & (smoothed <= result.high)) >= 0.8
    # Its width is 2 * 1.96 standard deviations of the estimate; for normal samples
    # n Var = E[K_h(x - X)^2] - smoothed^2, with E[K_h^2] = N(0, 1 + h^2/2) / (2 sqrt(pi) h).
    second_moment = stats.norm.pdf(grid, scale=np.sqrt(1 + h**2 / 2)) / (2 * np.sqrt(np.pi) * h)
    width = 2 * 1.96 * np.sqrt((second_moment - smoothed**2) / samples.size)
    central = smoothed > 0.05
    np.testing.assert_allclose((result.high - result.low)[central], width[central], rtol=0.25)


def test_kernel_density_band_is_reproducible_by_seed():
    samples = rng(6).standard_normal(300)
    grid = np.linspace(-2.0, 2.0, 21)
    first = kernel_density(samples, grid, n_boot=50, seed=3)
    again = kernel_density(samples, grid, n_boot=50, seed=3)
    other = kernel_density(samples, grid, n_boot=50, seed=4)
    np.testing.assert_array_equal(first.low, again.low)
    np.testing.assert_array_equal(first.high, again.high)
    assert not np.array_equal(first.high, other.high)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: mean_interval([1.0]), "samples"),
        (lambda: mean_interval([1.0, np.nan]), "samples"),
        (lambda: mean_interval([1.0, 2.0], confidence=1.0), "confidence"),
        (lambda: mean_interval([1.0, 2.0], method="z"), "method"),
        (lambda: proportion_interval(5, 4), "successes"),
        (lambda: proportion_interval(0, 0), "trials"),
        (lambda: quantile_interval([1.0, 2.0], 1.0), "probability"),
        (lambda: histogram_density([1.0, 2.0], 0), "bins, limits"),
        (lambda: histogram_density([1.0, 2.0], limits=(2.0, 1.0)), "bins, limits"),
        (lambda: kernel_density([1.0, 1.0, 1.0], [0.0]), "samples"),
        (lambda: kernel_density([1.0, 2.0, 4.0], [0.0], bw_method=-1.0), "bw_method"),
        (lambda: kernel_density([1.0, 2.0, 4.0], [0.0], n_boot=5), "n_boot"),
    ],
)
def test_rejects_bad_input(call, field):
    with pytest.raises(ConfigError) as error:
        call()
    assert error.value.field == field


def test_kernel_density_in_blocks_equals_one_product(monkeypatch):
    """Blocks of samples (for a million members) change only the rounding of the sums."""
    import rigdyn.analysis.statistics as statistics

    samples = np.random.default_rng(5).normal(size=2_000)
    grid = np.linspace(-3.0, 3.0, 41)
    whole = statistics.kernel_density(samples, grid, n_boot=20, seed=3)
    monkeypatch.setattr(statistics, "KDE_BLOCK", 300)
    blocks = statistics.kernel_density(samples, grid, n_boot=20, seed=3)
    for name in ("density", "low", "high"):
        np.testing.assert_allclose(getattr(blocks, name), getattr(whole, name), rtol=1e-12, atol=1e-15)
