"""The statistics of the study report, each a small function of plain arrays.

The design is paired: every condition shows the same 125 targets, so conditions are compared
target by target, never as two independent samples.

- :func:`median_ci`: the median of paired differences with a percentile bootstrap CI
  (:func:`bootstrap_ci` for another statistic, e.g. the mean).
- :func:`wilcoxon`: the Wilcoxon signed-rank test of paired differences (SciPy).
- :func:`paired_t`: the paired t-test (SciPy), used on log times.
- :func:`kaplan_meier`: the Kaplan–Meier survival curve of right-censored times.
- :func:`logrank`: the log-rank test of two groups, optionally stratified (paired: one stratum
  per target).
- :func:`mcnemar_exact`: the exact McNemar test of discordant pairs (binomial, two-sided).
- :func:`holm`: Holm's step-down adjustment of a family of p-values.

Each test returns None when it is undefined for its data; the caller says why.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "MedianCI",
    "bootstrap_ci",
    "holm",
    "kaplan_meier",
    "logrank",
    "mcnemar_exact",
    "median_ci",
    "paired_t",
    "wilcoxon",
]

#: Bootstrap resamples of :func:`median_ci` (percentile CI; the seed is fixed, so a report
#: is reproducible).
N_BOOT = 4000


@dataclass(frozen=True)
class MedianCI:
    """A median with its bootstrap confidence interval over n values."""

    median: float
    low: float
    high: float
    n: int
    level: float = 0.95


def median_ci(
    d: ArrayLike, *, level: float = 0.95, n_boot: int = N_BOOT, seed: int = 0
) -> MedianCI | None:
    """The median of ``d`` and its percentile bootstrap CI; None for no values."""
    got = bootstrap_ci(d, np.median, level=level, n_boot=n_boot, seed=seed)
    return None if got is None else MedianCI(*got, level)


def bootstrap_ci(
    d: ArrayLike,
    statistic: Callable[..., Any],
    *,
    level: float = 0.95,
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> tuple[float, float, float, int] | None:
    """``statistic`` of the finite values of ``d`` and its percentile bootstrap CI, as
    (estimate, low, high, n); None for no values. ``statistic`` takes ``axis=1``
    (``np.median``, ``np.mean``)."""
    a = np.asarray(d, dtype=np.float64)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return None
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, a.size, size=(n_boot, a.size))
    boots = statistic(a[idx], axis=1)
    tail = (1.0 - level) / 2.0
    lo, hi = np.quantile(boots, [tail, 1.0 - tail])
    return float(statistic(a)), float(lo), float(hi), int(a.size)


def wilcoxon(d: ArrayLike) -> tuple[float, float] | None:
    """Two-sided Wilcoxon signed-rank test of paired differences ``d`` against 0.

    Zero differences are dropped (Wilcoxon's method); exact p for up to 50 non-zero
    differences without ties, the normal approximation otherwise (SciPy's choice).

    Returns:
        (W, p), W the smaller rank sum; None when no difference is non-zero.
    """
    a = np.asarray(d, dtype=np.float64)
    a = a[np.isfinite(a)]
    if not np.any(a != 0.0):
        return None
    from scipy import stats  # type: ignore[import-untyped]

    res = stats.wilcoxon(a, zero_method="wilcox", alternative="two-sided")
    return float(res.statistic), float(res.pvalue)


def paired_t(a: ArrayLike, b: ArrayLike) -> tuple[float, float, float] | None:
    """Two-sided paired t-test of ``b - a``; (t, df, p), None when undefined (n < 2 or the
    differences do not vary)."""
    x = np.asarray(a, dtype=np.float64)
    y = np.asarray(b, dtype=np.float64)
    d = y - x
    if d.size < 2 or np.ptp(d) == 0.0:
        return None
    from scipy import stats  # type: ignore[import-untyped]

    res = stats.ttest_rel(y, x)
    return float(res.statistic), float(d.size - 1), float(res.pvalue)


def kaplan_meier(
    time: ArrayLike, event: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The Kaplan–Meier estimate S(t) of right-censored times.

    Args:
        time: (n,) observed times.
        event: (n,) True where the event (a first reach) happened, False where censored.

    Returns:
        ``(t, s)``: the distinct event times and S just after each (a step function that is 1
        before ``t[0]``).
    """
    t = np.asarray(time, dtype=np.float64)
    e = np.asarray(event, dtype=bool)
    times = np.unique(t[e])
    s = np.empty(times.size)
    surv = 1.0
    for i, u in enumerate(times):
        at_risk = int(np.sum(t >= u))
        deaths = int(np.sum((t == u) & e))
        surv *= 1.0 - deaths / at_risk
        s[i] = surv
    return times, s


def logrank(
    time: ArrayLike, event: ArrayLike, group: ArrayLike, strata: ArrayLike | None = None
) -> tuple[float, float] | None:
    """Two-sided log-rank test of two groups (0 and 1), stratified when ``strata`` is given.

    Returns:
        (chi², p) with 1 degree of freedom; None when there is no event, or no variance.
    """
    t = np.asarray(time, dtype=np.float64)
    e = np.asarray(event, dtype=bool)
    g = np.asarray(group).astype(int)
    st = np.zeros(t.size, dtype=int) if strata is None else np.asarray(strata)
    o_minus_e = 0.0
    var = 0.0
    for s in np.unique(st):
        m = st == s
        ts, es, gs = t[m], e[m], g[m]
        for u in np.unique(ts[es]):
            risk = ts >= u
            n = int(risk.sum())
            n1 = int((risk & (gs == 1)).sum())
            dead = (ts == u) & es
            d = int(dead.sum())
            d1 = int((dead & (gs == 1)).sum())
            o_minus_e += d1 - d * n1 / n
            if n > 1:
                var += d * (n1 / n) * (1 - n1 / n) * (n - d) / (n - 1)
    if not e.any() or var <= 0.0:
        return None
    chi2 = o_minus_e**2 / var
    from scipy import stats  # type: ignore[import-untyped]

    return float(chi2), float(stats.chi2.sf(chi2, 1))


def mcnemar_exact(b: int, c: int) -> float:
    """Exact two-sided McNemar p for ``b`` and ``c`` discordant pairs (each way): twice the
    binomial(b + c, 1/2) tail of the smaller count, at most 1; 1 when there are none."""
    n = b + c
    if n == 0:
        return 1.0
    from scipy import stats  # type: ignore[import-untyped]

    return float(min(1.0, 2.0 * stats.binom.cdf(min(b, c), n, 0.5)))


def holm(p: ArrayLike) -> NDArray[np.float64]:
    """Holm's step-down adjusted p-values (same order as ``p``), each at most 1."""
    a = np.asarray(p, dtype=np.float64)
    m = a.size
    order = np.argsort(a, kind="stable")
    adj = np.empty(m)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * a[i]))
        adj[i] = running
    return adj


def fmt_p(p: float) -> str:
    """A p-value for a table: 2 significant digits, or scientific below 1e-4."""
    if not math.isfinite(p):
        return "–"
    return f"{p:.2g}" if p >= 1e-4 else f"{p:.1e}"
