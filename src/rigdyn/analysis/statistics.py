"""Monte-Carlo estimators with confidence intervals.

Every estimator takes the outcomes of independent runs and reports the estimate together with an
interval at the given confidence level (a probability in (0, 1), 0.95 for 95 %).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from rigdyn.errors import ConfigError

KDE_BLOCK = 50_000  # samples per block of the kernel matrix in kernel_density


@dataclass(frozen=True)
class MeanEstimate:
    """Sample mean with a confidence interval.

    Parameters
    ----------
    mean : float
        Sample mean, in the samples' unit.
    std_error : float
        Standard error of the mean, s/sqrt(n), in the samples' unit.
    low, high : float
        Confidence interval for the expected value, in the samples' unit.
    confidence : float
        Confidence level of the interval.
    n : int
        Number of samples.
    """

    mean: float
    std_error: float
    low: float
    high: float
    confidence: float
    n: int


@dataclass(frozen=True)
class ProportionEstimate:
    """Proportion of successes with a Wilson score interval.

    Parameters
    ----------
    proportion : float
        Fraction of successes, successes / trials.
    low, high : float
        Confidence interval for the success probability, within [0, 1].
    confidence : float
        Confidence level of the interval.
    successes, trials : int
        Counts the estimate is made from.
    """

    proportion: float
    low: float
    high: float
    confidence: float
    successes: int
    trials: int


@dataclass(frozen=True)
class QuantileEstimate:
    """Sample quantile with a distribution-free confidence interval.

    Parameters
    ----------
    probability : float
        Probability level q of the quantile (0.5 for the median).
    value : float
        Sample quantile (linear interpolation between order statistics), in the samples' unit.
    low, high : float
        Confidence interval for the quantile, in the samples' unit; -inf or inf where too few
        samples lie on that side to bound it at the requested confidence.
    confidence : float
        Confidence level of the interval (the actual coverage is at least this).
    """

    probability: float
    value: float
    low: float
    high: float
    confidence: float


@dataclass(frozen=True)
class HistogramDensity:
    """Histogram scaled to a probability density, with per-bin confidence intervals.

    Parameters
    ----------
    edges : ndarray, shape (b + 1,)
        Bin edges, in the samples' unit.
    density : ndarray, shape (b,)
        Estimated density, in 1/(samples' unit): count / (n * bin width).
    low, high : ndarray, shape (b,)
        Confidence interval of the density in each bin, in 1/(samples' unit).
    counts : ndarray of int, shape (b,)
        Samples in each bin.
    n : int
        Number of samples, including those outside the bins.
    confidence : float
        Confidence level of each bin's interval (pointwise, not simultaneous).
    """

    edges: NDArray[np.float64]
    density: NDArray[np.float64]
    low: NDArray[np.float64]
    high: NDArray[np.float64]
    counts: NDArray[np.intp]
    n: int
    confidence: float


@dataclass(frozen=True)
class KernelDensity:
    """Gaussian kernel density estimate on a grid, with a bootstrap confidence band.

    Parameters
    ----------
    grid : ndarray, shape (g,)
        Evaluation points, in the samples' unit.
    density : ndarray, shape (g,)
        Kernel density estimate, in 1/(samples' unit).
    low, high : ndarray, shape (g,)
        Pointwise percentile-bootstrap band, in 1/(samples' unit).
    bandwidth : float
        Standard deviation of the Gaussian kernel, in the samples' unit.
    confidence : float
        Confidence level of the band (pointwise).
    """

    grid: NDArray[np.float64]
    density: NDArray[np.float64]
    low: NDArray[np.float64]
    high: NDArray[np.float64]
    bandwidth: float
    confidence: float


def _samples(samples: ArrayLike, minimum: int) -> NDArray[np.float64]:
    """Return Monte-Carlo outcomes as a 1-D float array after checking them."""
    values = np.asarray(samples, dtype=float)
    if values.ndim != 1 or values.size < minimum:
        allowed = f"a 1-D array of >= {minimum} samples"
        raise ConfigError("samples", f"shape {values.shape}", allowed)
    if not np.all(np.isfinite(values)):
        raise ConfigError("samples", "non-finite values", "finite samples")
    return values


def _check_confidence(confidence: float) -> None:
    """Reject a confidence level outside (0, 1)."""
    if not 0 < confidence < 1:
        raise ConfigError("confidence", confidence, "a probability in (0, 1), e.g. 0.95")


def _wilson(
    successes: NDArray[np.float64], trials: int, confidence: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Wilson score interval (vectorised over successes)."""
    z = stats.norm.ppf(0.5 + confidence / 2)
    p = successes / trials
    shrink = 1 + z**2 / trials
    centre = (p + z**2 / (2 * trials)) / shrink
    half = z / shrink * np.sqrt(p * (1 - p) / trials + z**2 / (4 * trials**2))
    # The bounds are exactly 0 at 0 successes and 1 at n; set them so rather than trust rounding.
    low = np.where(successes == 0, 0.0, centre - half)
    high = np.where(successes == trials, 1.0, centre + half)
    return low, high


def mean_interval(
    samples: ArrayLike, *, confidence: float = 0.95, method: Literal["t", "normal"] = "t"
) -> MeanEstimate:
    """Estimate an expected value with a confidence interval.

    Parameters
    ----------
    samples : array_like, shape (n,)
        Independent outcomes, n >= 2, in any unit.
    confidence : float, optional
        Confidence level in (0, 1).
    method : {'t', 'normal'}, optional
        Student-t quantile with n - 1 degrees of freedom, or the normal quantile.

    Returns
    -------
    MeanEstimate
        Mean, standard error and interval mean -/+ c * s / sqrt(n).

    Notes
    -----
    s is the sample standard deviation (n - 1 in the denominator) and c the two-sided quantile.
    The t interval is exact for normal samples; for others it relies on the central limit
    theorem, as does the normal interval, which is slightly too narrow for small n.
    """
    values = _samples(samples, 2)
    _check_confidence(confidence)
    if method == "t":
        c = stats.t.ppf(0.5 + confidence / 2, values.size - 1)
    elif method == "normal":
        c = stats.norm.ppf(0.5 + confidence / 2)
    else:
        raise ConfigError("method", method, "'t' or 'normal'")
    mean = float(values.mean())
    std_error = float(values.std(ddof=1) / np.sqrt(values.size))
    half = c * std_error
    return MeanEstimate(mean, std_error, mean - half, mean + half, confidence, values.size)


def proportion_interval(
    successes: int, trials: int, *, confidence: float = 0.95
) -> ProportionEstimate:
    """Estimate a probability from a count of successes with a Wilson score interval.

    Parameters
    ----------
    successes : int
        Number of successes, 0 <= successes <= trials.
    trials : int
        Number of independent trials, >= 1.
    confidence : float, optional
        Confidence level in (0, 1).

    Returns
    -------
    ProportionEstimate
        Proportion and its Wilson interval.

    Notes
    -----
    The Wilson score interval (Wilson, JASA 22, 1927) inverts the normal approximation of the
    score test; unlike the Wald interval it stays inside [0, 1] and has a non-zero width at 0 or n
    successes (0 of 40 gives [0, 0.0876] at 95 %), with coverage close to nominal
    (Brown, Cai & DasGupta, Stat. Sci. 16, 2001).
    """
    if not (isinstance(trials, (int, np.integer)) and trials >= 1):
        raise ConfigError("trials", trials, "an integer >= 1")
    if not (isinstance(successes, (int, np.integer)) and 0 <= successes <= trials):
        raise ConfigError("successes", successes, f"an integer in [0, {trials}]")
    _check_confidence(confidence)
    low, high = _wilson(np.float64(successes), int(trials), confidence)
    return ProportionEstimate(
        successes / trials, float(low), float(high), confidence, int(successes), int(trials)
    )


def quantile_interval(
    samples: ArrayLike, probability: float, *, confidence: float = 0.95
) -> QuantileEstimate:
    """Estimate a quantile (the median for probability 0.5) with a confidence interval.

    Parameters
    ----------
    samples : array_like, shape (n,)
        Independent outcomes, n >= 1, in any unit.
    probability : float
        Probability level q in (0, 1).
    confidence : float, optional
        Confidence level in (0, 1).

    Returns
    -------
    QuantileEstimate
        Sample quantile and the interval [x_(l), x_(u)] between order statistics.

    Notes
    -----
    Distribution-free interval from order statistics (Conover, *Practical Nonparametric
    Statistics*, 3rd ed., 1999, sec. 3.2): the number of samples below the true quantile is
    Binomial(n, q), so with l and u - 1 its alpha/2 and 1 - alpha/2 quantiles, [x_(l), x_(u)]
    covers it with probability >= confidence for continuous distributions. For n = 100 and the
    median at 95 % this gives ranks 40 and 61.
    """
    values = np.sort(_samples(samples, 1))
    if not 0 < probability < 1:
        raise ConfigError("probability", probability, "a probability level in (0, 1)")
    _check_confidence(confidence)
    n = values.size
    alpha = 1 - confidence
    lower_rank = int(stats.binom.ppf(alpha / 2, n, probability))
    upper_rank = int(stats.binom.ppf(1 - alpha / 2, n, probability)) + 1
    low = values[lower_rank - 1] if lower_rank >= 1 else -np.inf
    high = values[upper_rank - 1] if upper_rank <= n else np.inf
    value = float(np.quantile(values, probability))
    return QuantileEstimate(probability, value, float(low), float(high), confidence)


def histogram_density(
    samples: ArrayLike,
    bins: int | ArrayLike = 20,
    *,
    limits: tuple[float, float] | None = None,
    confidence: float = 0.95,
) -> HistogramDensity:
    """Estimate a probability density by a histogram, with a confidence interval per bin.

    Parameters
    ----------
    samples : array_like, shape (n,)
        Independent outcomes, n >= 1, in any unit.
    bins : int or array_like, optional
        Number of equal bins over `limits`, or increasing bin edges in the samples' unit.
    limits : (float, float), optional
        Range covered by equal bins, in the samples' unit. Default: the samples' min and max.
    confidence : float, optional
        Confidence level in (0, 1) of each bin's interval.

    Returns
    -------
    HistogramDensity
        Edges, density, per-bin interval and counts.

    Notes
    -----
    The count in a bin is Binomial(n, p) with p the probability of the bin, so its Wilson score
    interval (see :func:`proportion_interval`) divided by the bin width bounds the mean density
    over the bin. n counts every sample, including those outside the bins, so the density
    estimates the distribution's own density rather than one renormalised to the bins.
    """
    values = _samples(samples, 1)
    _check_confidence(confidence)
    try:
        edges = np.histogram_bin_edges(values, bins=bins, range=limits)
    except ValueError as error:
        allowed = "a bin count >= 1 or increasing edges, and limits (low, high) with low < high"
        raise ConfigError("bins, limits", (bins, limits), allowed) from error
    counts, _ = np.histogram(values, bins=edges)
    width = np.diff(edges)
    n = values.size
    low, high = _wilson(counts.astype(float), n, confidence)
    return HistogramDensity(
        edges, counts / (n * width), low / width, high / width, counts, n, confidence
    )


def kernel_density(
    samples: ArrayLike,
    grid: ArrayLike,
    *,
    confidence: float = 0.95,
    n_boot: int = 200,
    seed: int = 0,
    bw_method: Literal["scott", "silverman"] | float = "scott",
) -> KernelDensity:
    """Estimate a probability density with a Gaussian kernel and a bootstrap confidence band.

    Parameters
    ----------
    samples : array_like, shape (n,)
        Independent outcomes, n >= 2, not all equal, in any unit.
    grid : array_like, shape (g,)
        Points where the density is evaluated, in the samples' unit.
    confidence : float, optional
        Confidence level in (0, 1) of the band.
    n_boot : int, optional
        Number of bootstrap resamples, >= 10.
    seed : int, optional
        Seed of the resampling (``numpy.random.SeedSequence(seed)``), for reproducible bands.
    bw_method : {'scott', 'silverman'} or float, optional
        Bandwidth rule of ``scipy.stats.gaussian_kde``, or the bandwidth as a factor (> 0) of the
        sample standard deviation.

    Returns
    -------
    KernelDensity
        Density on the grid, band and kernel bandwidth.

    Notes
    -----
    The bandwidth h comes from ``scipy.stats.gaussian_kde`` (Scott, *Multivariate Density
    Estimation*, 1992) and the estimate is the mean of normal densities of standard deviation h
    centred on the samples. The band is the pointwise percentile bootstrap (Efron & Tibshirani,
    *An Introduction to the Bootstrap*, 1993): the estimate is recomputed, with h held fixed, on
    n_boot resamples drawn with replacement, and the alpha/2 and 1 - alpha/2 quantiles are taken
    at each grid point. Holding h fixed makes the band one for the smoothed density (the true
    density convolved with the kernel): the smoothing bias, O(h^2), is not included. Memory grows
    as 2 n_boot n bytes (the resample counts), plus g times a block of 50 000 samples.
    """
    values = _samples(samples, 2)
    points = np.asarray(grid, dtype=float)
    if points.ndim != 1 or points.size < 1 or not np.all(np.isfinite(points)):
        raise ConfigError("grid", f"shape {points.shape}", "a 1-D array of finite points")
    _check_confidence(confidence)
    if not (isinstance(n_boot, (int, np.integer)) and n_boot >= 10):
        raise ConfigError("n_boot", n_boot, "an integer >= 10")
    if np.ptp(values) == 0:
        raise ConfigError("samples", "all equal", "samples with a spread")
    is_factor = isinstance(bw_method, (int, float)) and np.isfinite(bw_method) and bw_method > 0
    if bw_method not in ("scott", "silverman") and not is_factor:
        raise ConfigError("bw_method", bw_method, "'scott', 'silverman' or a number > 0")
    bandwidth = float(np.sqrt(stats.gaussian_kde(values, bw_method=bw_method).covariance[0, 0]))
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    # A resample only changes how often each sample appears, so its estimate is kernel @ counts.
    # The counts are kept as 16-bit integers and the kernel is built a block of samples at a time,
    # so that a million samples need n_boot * 2 MB rather than (g + n_boot) * 8 MB; up to one block
    # the arithmetic is that of a single product.
    n = values.size
    counts = np.empty((n_boot, n), dtype=np.uint16)
    for b in range(n_boot):
        drawn = np.bincount(rng.integers(0, n, n), minlength=n)
        if drawn.max() > np.iinfo(np.uint16).max:  # never in practice: about Poisson(1) per sample
            raise ConfigError("samples", f"{n} samples", "a resample that draws no sample 65536 times")
        counts[b] = drawn
    density, resampled = np.zeros(points.size), np.zeros((n_boot, points.size))
    for a in range(0, n, KDE_BLOCK):
        kernel = stats.norm.pdf(points[:, None], loc=values[None, a:a + KDE_BLOCK], scale=bandwidth) / n
        density += kernel.sum(axis=1)
        resampled += counts[:, a:a + KDE_BLOCK].astype(np.float64) @ kernel.T
    alpha = 1 - confidence
    low, high = np.quantile(resampled, [alpha / 2, 1 - alpha / 2], axis=0)
    return KernelDensity(points, density, low, high, bandwidth, confidence)
