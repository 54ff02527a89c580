"""The report's tests worked out from their definitions, without SciPy: the oracles that
``adr.analysis.stats`` (which calls SciPy) is checked against.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np


def signed_ranks(d) -> tuple[np.ndarray, np.ndarray]:
    """Ranks of |d| (mid-ranks for ties, 1-based) and the signs, zeros dropped."""
    a = np.asarray(d, dtype=float)
    a = a[a != 0]
    order = np.argsort(np.abs(a), kind="stable")
    ranks = np.empty(len(a))
    mags = np.abs(a)[order]
    i = 0
    while i < len(a):
        j = i
        while j + 1 < len(a) and mags[j + 1] == mags[i]:
            j += 1
        ranks[order[i : j + 1]] = (i + j) / 2 + 1
        i = j + 1
    return ranks, np.sign(a)


def wilcoxon_by_enumeration(d) -> tuple[float, float]:
    """(W, p): W the smaller signed-rank sum; p the share of the 2^n sign flips whose smaller
    rank sum is at most W (two-sided exact p, zeros dropped)."""
    ranks, signs = signed_ranks(d)
    total = ranks.sum()
    w = min(ranks[signs > 0].sum(), ranks[signs < 0].sum())
    hits = 0
    for flip in itertools.product((False, True), repeat=len(ranks)):
        plus = sum(r for r, f in zip(ranks, flip) if f)
        hits += min(plus, total - plus) <= w + 1e-9
    return float(w), hits / 2 ** len(ranks)


def wilcoxon_normal(d) -> tuple[float, float]:
    """(W, p) by the normal approximation, zeros dropped, variance corrected for ties, no
    continuity correction: z = (W - n(n+1)/4) / sqrt(n(n+1)(2n+1)/24 - sum(t^3 - t)/48)."""
    ranks, signs = signed_ranks(d)
    n = len(ranks)
    w = min(ranks[signs > 0].sum(), ranks[signs < 0].sum())
    _, counts = np.unique(
        np.abs(np.asarray(d, dtype=float)[np.asarray(d) != 0]), return_counts=True
    )
    var = n * (n + 1) * (2 * n + 1) / 24 - float(np.sum(counts**3 - counts)) / 48
    z = (w - n * (n + 1) / 4) / math.sqrt(var)
    return float(w), math.erfc(abs(z) / math.sqrt(2))


def paired_t_by_formula(a, b) -> tuple[float, int, float]:
    """(t, df, p) of the paired t-test of b - a: t = mean(d) / (sd(d) / sqrt(n)), df = n - 1,
    p two-sided from Student's t density integrated by Simpson's rule."""
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    n = len(d)
    t = d.mean() / (d.std(ddof=1) / math.sqrt(n))
    return float(t), n - 1, student_t_two_sided(t, n - 1)


def student_t_two_sided(t: float, df: int, steps: int = 20000) -> float:
    """P(|T| >= |t|) for Student's t with ``df`` degrees of freedom: 1 - 2 * integral of the
    density from 0 to |t| (Simpson's rule)."""
    c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)
    x = np.linspace(0.0, abs(t), steps + 1)
    f = c * (1 + x * x / df) ** (-(df + 1) / 2)
    h = abs(t) / steps
    integral = h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum())
    return float(1 - 2 * integral)


def binomial_two_sided(b: int, c: int) -> float:
    """Exact McNemar p: twice the Binomial(b + c, 1/2) tail at the smaller count (exact
    fractions), at most 1."""
    n = b + c
    tail = sum(Fraction(math.comb(n, k), 2**n) for k in range(min(b, c) + 1))
    return float(min(Fraction(1), 2 * tail))
