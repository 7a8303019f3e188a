"""Statistics of one correlated series: a probe's force step by step, a
slab's pressure difference in the energy log (docs/model.md §8).

The paper reads figures 14 and 15 from such a series: a moving average, a
histogram with a normal fit, and an autocorrelation with an exponential fit
and its half-life. A series this correlated has an error of its mean well
above ``std / sqrt(n)``; :func:`block_error` gives it by block averaging.

* :func:`moving_average`: the mean of each ``n`` consecutive values (figure
  14: 500).
* :func:`autocorrelation`: the sample autocorrelation (statsmodels' ``acf``).
* :func:`exponential_fit`: ``exp(-lag / tau)`` fitted to an
  autocorrelation, and its half-life ``tau ln 2``, in lags and in time.
* :func:`block_error`: the error of the mean by the blocking method of
  Flyvbjerg and Petersen (J. Chem. Phys. 91, 461, 1989).
* :func:`normal_fit`: mean and spread, with D'Agostino and Pearson's test
  of normality (scipy's ``normaltest``).

Each takes a 1-D array of finite numbers and raises ValueError otherwise.

* :func:`mean_sd_se`: mean, standard deviation and standard error of
  independent replicates (seeds, packings), where ``sd / sqrt(n)`` is the
  error.
* :func:`bootstrap_interval`: a percentile bootstrap interval of a
  statistic of independent replicates, repeatable (a fixed generator).
"""
import math

import numpy as np


def _series(x, least=2):
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"need a 1-D series, not shape {a.shape}")
    if a.size < least:
        raise ValueError(f"need at least {least} values, not {a.size}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"the series has {int(np.count_nonzero(~np.isfinite(a)))} values that are not finite")
    return a


def moving_average(x, n):
    """The mean of each ``n`` consecutive values, ``len(x) - n + 1`` of them
    (value k is the mean of ``x[k : k + n]``: as a trailing average it
    belongs to time ``t[k + n - 1]``)."""
    a = _series(x, 1)
    if not 1 <= n <= a.size:
        raise ValueError(f"window of {n} values for a series of {a.size}")
    c = np.concatenate(([0.0], np.cumsum(a)))
    return (c[n:] - c[:-n]) / n


def autocorrelation(x, max_lag):
    """The sample autocorrelation at lags 0 .. max_lag (statsmodels'
    ``acf``, by FFT; lag 0 is 1)."""
    from statsmodels.tsa.stattools import acf

    a = _series(x, 3)
    if not 1 <= max_lag < a.size:
        raise ValueError(f"max_lag {max_lag} for a series of {a.size}")
    if np.ptp(a) == 0:
        raise ValueError("a constant series has no autocorrelation")
    return acf(a, nlags=max_lag, fft=True)


def exponential_fit(acf, dt=1.0, floor=0.05):
    """``exp(-lag / tau)`` fitted (scipy's ``curve_fit``) to an
    autocorrelation from lag 0 up to the last lag before it first falls
    below ``floor`` (its noise beyond); at least lags 0 .. 2.

    Returns ``{"tau_lags", "half_life_lags", "half_life_time", "fit_lags",
    "reached_floor"}``: tau, its half-life ``tau ln 2`` in lags and times
    ``dt``, the number of lags fitted, and whether the autocorrelation fell
    below ``floor`` within them (if not, every lag given was fitted: give
    more)."""
    from scipy.optimize import curve_fit

    r = _series(acf, 3)
    if not dt > 0:
        raise ValueError(f"dt must be positive, not {dt}")
    below = np.flatnonzero(r < floor)
    end = max(3, int(below[0]) if below.size else r.size)
    lag = np.arange(end, dtype=float)
    guess = 1.0 / max(1e-12, -math.log(max(min(r[1], 0.999999), 1e-12)))
    (tau,), _ = curve_fit(lambda k, t: np.exp(-k / t), lag, r[:end], p0=[guess],
                          bounds=(1e-12, np.inf))
    half = tau * math.log(2.0)
    return {"tau_lags": float(tau), "half_life_lags": float(half),
            "half_life_time": float(half * dt), "fit_lags": end, "reached_floor": bool(below.size)}


def block_error(x, min_blocks=32):
    """The standard error of the mean of a correlated series by blocking:
    pairs of neighbours are averaged again and again, and at each level the
    naive error of the block means is taken; it rises while the blocks are
    shorter than the correlation and levels off beyond. The error returned
    is the largest over the levels with at least ``min_blocks`` blocks (its
    own relative uncertainty about ``1 / sqrt(2 (blocks - 1))``; on the
    plateau the largest of several is a few per cent high).

    ``levelled`` says whether the error had levelled off: the last two
    levels agree within the last one's uncertainty. If not, the correlation
    outlasts the longest blocks and the error is too small: run longer, or
    take the spread between independent runs.

    Returns ``{"mean", "se", "se_naive", "n_blocks", "block_length",
    "levelled", "levels"}``, levels being ``[(block_length, n_blocks, se), ...]``."""
    a = _series(x, 2 * min_blocks)
    if min_blocks < 2:
        raise ValueError(f"min_blocks must be at least 2, not {min_blocks}")
    mean = float(a.mean())
    levels = []
    b, length = a, 1
    while b.size >= min_blocks:
        se = float(np.std(b, ddof=1) / math.sqrt(b.size))
        levels.append((length, int(b.size), se))
        m = b.size // 2
        b = 0.5 * (b[0:2 * m:2] + b[1:2 * m:2])
        length *= 2
    best = max(levels, key=lambda lv: lv[2])
    (_, nb_last, se_last), (_, _, se_prev) = levels[-1], levels[-2]
    levelled = abs(se_last - se_prev) <= se_last / math.sqrt(2.0 * (nb_last - 1))
    return {"mean": mean, "se": best[2], "se_naive": levels[0][2], "n_blocks": best[1],
            "block_length": best[0], "levelled": bool(levelled), "levels": levels}


def normal_fit(x):
    """The normal distribution fitted to the values (scipy's ``norm.fit``:
    the mean and the maximum-likelihood spread) and D'Agostino and
    Pearson's test of normality (``normaltest``: its p-value, small where
    the skew or the tails are not normal; it needs 8 values at least).

    Returns ``{"mean", "std", "skew", "excess_kurtosis", "normality_p", "n"}``."""
    from scipy import stats

    a = _series(x, 8)
    mu, sd = stats.norm.fit(a)
    return {"mean": float(mu), "std": float(sd), "skew": float(stats.skew(a)),
            "excess_kurtosis": float(stats.kurtosis(a)),
            "normality_p": float(stats.normaltest(a).pvalue), "n": int(a.size)}


def mean_sd_se(values):
    """Mean, standard deviation (ddof 1) and standard error of the mean
    (sd / sqrt(n)) of independent values; sd and se are nan for a single
    value."""
    x = np.asarray(values, dtype=float)
    if x.size < 2:
        return float(x.mean()), math.nan, math.nan
    sd = float(np.std(x, ddof=1))
    return float(x.mean()), sd, sd / math.sqrt(x.size)


def bootstrap_interval(values, statistic=np.mean, level=0.95, resamples=4000, seed=0):
    """``(low, high)``: the percentile bootstrap interval at ``level`` of
    ``statistic`` over independent ``values`` (Efron and Tibshirani 1993,
    ch. 13), from ``resamples`` resamplings with replacement drawn by numpy's
    PCG64 seeded with ``seed``: the same values give the same interval.
    ``statistic`` maps a (resamples, n) array to one value per row
    (``axis=1`` is passed); ``(nan, nan)`` for fewer than two values, which
    no resampling can spread. A value that is not finite raises ValueError.
    """
    x = np.asarray(values, dtype=float).ravel()
    if not np.all(np.isfinite(x)):
        raise ValueError("bootstrap_interval needs finite values")
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), not {level}")
    if x.size < 2:
        return math.nan, math.nan
    rng = np.random.Generator(np.random.PCG64(seed))
    picks = x[rng.integers(0, x.size, size=(int(resamples), x.size))]
    stat = np.asarray(statistic(picks, axis=1), dtype=float)
    stat = stat[np.isfinite(stat)]
    if stat.size == 0:
        return math.nan, math.nan
    lo, hi = np.quantile(stat, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)
