"""The statistics of a correlated series (dem2d_analysis.stats) against the
first-order autoregressive process, whose answers are known exactly:
x_t = phi x_(t-1) + e_t with unit normal e_t has the autocorrelation
phi^k, the correlation time tau = -1 / ln(phi), and its mean of N values
the variance (Priestley 1981, eq. 5.3.23)

    var = s^2 / N [(1 + phi) / (1 - phi) - 2 phi (1 - phi^N) / (N (1 - phi)^2)],
    s^2 = 1 / (1 - phi^2).

Every series is drawn from a fixed seed: the checks repeat exactly.
"""
import math

import numpy as np
import pytest
from scipy.signal import lfilter

from dem2d_analysis import stats


def ar1(phi, n, rng, count=None):
    """count (or one) AR(1) series of n values, started in the stationary
    distribution."""
    shape = (count or 1, n)
    e = rng.standard_normal(shape)
    e[:, 0] /= math.sqrt(1.0 - phi * phi)  # x_0 from the stationary law
    x = lfilter([1.0], [1.0, -phi], e, axis=1)
    return x if count else x[0]


def se_of_mean(phi, n):
    s2 = 1.0 / (1.0 - phi * phi)
    return math.sqrt(s2 / n * ((1 + phi) / (1 - phi) - 2 * phi * (1 - phi ** n) / (n * (1 - phi) ** 2)))


def test_moving_average_of_a_ramp_is_the_ramp_at_the_window_centre():
    k = np.arange(2000, dtype=float)
    x = 3.0 + 0.25 * k
    m = stats.moving_average(x, 500)
    assert m.shape == (1501,)
    np.testing.assert_allclose(m, 3.0 + 0.25 * (k[:1501] + 249.5), rtol=1e-12)
    np.testing.assert_allclose(stats.moving_average(np.full(10, 0.039), 4), 0.039, rtol=1e-15)


def test_autocorrelation_of_ar1_is_phi_to_the_lag():
    phi, n = 0.8, 1 << 18
    r = stats.autocorrelation(ar1(phi, n, np.random.default_rng(1)), 12)
    assert r[0] == pytest.approx(1.0)
    for k in range(1, 13):
        # Bartlett's variance of the sample autocorrelation of an AR(1) at lag k
        var = ((1 + phi ** 2) * (1 - phi ** (2 * k)) / (1 - phi ** 2) - 2 * k * phi ** (2 * k)) / n
        assert abs(r[k] - phi ** k) < 5 * math.sqrt(var), (k, r[k], phi ** k)


@pytest.mark.parametrize("phi", [0.5, 0.9, 0.97])
def test_exponential_fit_gives_the_ar1_half_life(phi):
    x = ar1(phi, 1 << 18, np.random.default_rng(2))
    tau = -1.0 / math.log(phi)
    r = stats.autocorrelation(x, int(20 * tau) + 3)
    fit = stats.exponential_fit(r, dt=0.25)
    assert fit["tau_lags"] == pytest.approx(tau, rel=0.05)
    assert fit["half_life_lags"] == pytest.approx(tau * math.log(2), rel=0.05)
    assert fit["half_life_time"] == pytest.approx(0.25 * fit["half_life_lags"], rel=1e-12)
    # the fit takes the lags before the autocorrelation first falls below
    # 0.05 (about ln(20) tau; sooner, the sample's noise and its bias down)
    first = int(np.flatnonzero(r < 0.05)[0])
    assert fit["fit_lags"] == max(3, first)
    assert 0.7 * math.log(20) * tau < first <= math.log(20) * tau + 2


def test_block_error_is_the_ar1_error_of_the_mean_and_the_naive_one_is_not():
    phi, n, count = 0.9, 1 << 14, 64
    xs = ar1(phi, n, np.random.default_rng(3), count)
    exact = se_of_mean(phi, n)
    res = [stats.block_error(x) for x in xs]
    se = np.array([r["se"] for r in res])
    naive = np.array([r["se_naive"] for r in res])
    means = np.array([r["mean"] for r in res])
    # each estimate scatters by about 1 / sqrt(2 (32 - 1)) = 13 %, and the
    # largest of the levels on the plateau is biased up by a few per cent:
    # their average is within 10 % of the exact error
    assert np.mean(se) == pytest.approx(exact, rel=0.10), (np.mean(se), exact)
    # and the means of the 64 series scatter by it (std of a std: 9 %)
    assert np.std(means, ddof=1) == pytest.approx(exact, rel=0.25)
    # the naive error misses the correlation by sqrt((1 - phi) / (1 + phi)) = 0.23
    assert np.mean(naive) == pytest.approx(exact * math.sqrt((1 - phi) / (1 + phi)), rel=0.05)
    # the chosen blocks are longer than the correlation time (9.5 steps)
    assert min(r["block_length"] for r in res) >= 16
    assert all(r["n_blocks"] >= 32 for r in res)
    # and the error has levelled off in most series (0.88 of them here)
    assert np.mean([r["levelled"] for r in res]) > 0.7


def test_block_error_says_when_the_correlation_outlasts_the_blocks():
    # tau = 1000 steps against blocks of at most 512: the error is too
    # small, and said to be in every series
    phi, n = 0.999, 1 << 14
    res = [stats.block_error(x) for x in ar1(phi, n, np.random.default_rng(6), 16)]
    assert not any(r["levelled"] for r in res)
    assert np.mean([r["se"] for r in res]) < 0.7 * se_of_mean(phi, n)


def test_block_error_of_independent_values_is_the_naive_one():
    x = np.random.default_rng(4).standard_normal(1 << 15)
    r = stats.block_error(x)
    assert r["se"] == pytest.approx(1 / math.sqrt(x.size), rel=0.3)
    assert r["se_naive"] == pytest.approx(np.std(x, ddof=1) / math.sqrt(x.size), rel=1e-12)


def test_normal_fit_finds_the_normal_and_rejects_the_skewed():
    rng = np.random.default_rng(5)
    n = 5000
    x = rng.normal(0.039, 0.01, n)
    f = stats.normal_fit(x)
    assert abs(f["mean"] - 0.039) < 3 * 0.01 / math.sqrt(n)
    assert abs(f["std"] - 0.01) < 3 * 0.01 / math.sqrt(2 * n)
    assert f["normality_p"] > 0.01 and f["n"] == n
    # a static, one-sided reading (exponential) is flagged: skew 2, excess kurtosis 6
    g = stats.normal_fit(rng.exponential(0.039, n))
    assert g["normality_p"] < 1e-6
    assert g["skew"] == pytest.approx(2.0, abs=0.3)


@pytest.mark.parametrize("call", [
    lambda: stats.moving_average([1.0, float("nan"), 2.0], 2),
    lambda: stats.moving_average([1.0, 2.0], 3),
    lambda: stats.autocorrelation(np.zeros(100), 5),
    lambda: stats.autocorrelation(np.ones((10, 10)), 3),
    lambda: stats.block_error(np.arange(10.0)),
    lambda: stats.normal_fit([1.0, 2.0, float("inf")] * 5),
    lambda: stats.exponential_fit([1.0, 0.5, 0.25], dt=0.0),
])
def test_bad_series_are_refused_with_a_reason(call):
    with pytest.raises(ValueError):
        call()
