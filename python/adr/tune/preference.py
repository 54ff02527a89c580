"""Learning what a person prefers from pairwise answers: "A felt better than B".

The model is a Bradley–Terry model whose utilities come from a Gaussian process over the
search space's unit cube (preferential Bayesian optimisation, Chu & Ghahramani 2005; Brochu,
de Freitas & Ghosh 2007):

- a latent utility ``f`` over the cube with a zero-mean GP prior, squared-exponential kernel
  ``variance * exp(-|x - x'|^2 / (2 lengthscale^2))``;
- one answer about the pair (a, b) has the Bradley–Terry (logistic) likelihood
  ``P(a preferred) = sigmoid(f(a) - f(b))``;
- a tie ("the same") counts as half a win each way, ``0.5 log s(d) + 0.5 log s(-d)``, which
  pulls the two utilities together without saying which is better (the half-win convention of
  paired-comparison scoring; for two items the maximum-likelihood difference is then
  ``log((wins + ties/2) / (losses + ties/2))``);
- the posterior is the Laplace approximation: the mode of the log posterior by Newton's method
  (the log likelihood is concave, so the mode is unique), and the Gaussian around it with the
  likelihood's Hessian.

Why a GP rather than Bradley–Terry over a fixed pool: the maps live in a continuous cube of
several options, nearby options feel alike, and a person answers a few dozen questions at
most; the GP carries each answer to the neighbourhood of the two maps, and the next pair can be
anywhere in the cube, not only among maps chosen in advance.

The next pair (:meth:`PreferenceModel.propose`) is the current best (the tried map with the
highest posterior mean utility) against the candidate with the highest expected improvement
over it, computed from the joint posterior of the two utilities (so a candidate close to the
best, whose utility is known to move with it, is not mistaken for an uncertain one).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import expit, log_expit
from scipy.stats import norm

__all__ = ["OUTCOMES", "PreferenceModel", "Utility"]

#: What an answer can be: the first of the pair was preferred, the second, or neither.
OUTCOMES: dict[str, float] = {"a": 1.0, "b": 0.0, "tie": 0.5}

_JITTER = 1e-8


@dataclass(frozen=True)
class Utility:
    """The posterior utility at some points: mean and standard deviation (latent units: a
    difference of 1 is odds of e to 1 that the better one is preferred)."""

    mean: NDArray[np.float64]
    sd: NDArray[np.float64]


class PreferenceModel:
    """A Bradley–Terry model with a Gaussian-process utility over the unit cube ``[0, 1]^dim``.

    Args:
        dim: dimension of the cube.
        start: the first map (e.g. the defaults, encoded); :meth:`best` is this point until
            something has been compared. None: the cube's centre.
        lengthscale: the kernel's length scale in cube units; None: ``0.25 * sqrt(dim)`` (so
            a move across a quarter of every option changes the utility noticeably).
        variance: the prior variance of the utility (its sd sets how strongly a person can
            prefer one map to another: 1 means most pairs are told apart with odds up to e^2).
        pool: candidates scored for each proposal: half drawn uniformly in the cube, half near
            the current best.
        snap: maps candidate points to the points that stand for them (e.g. a choice
            coordinate to its choice's centre, :func:`adr.tune.space.snap`), so two proposals
            are never the same options under different coordinates.
        seed: seeds the candidate draws; a proposal depends only on the seed and the answers
            so far, so a loop resumed from its log asks what it would have asked.
    """

    def __init__(
        self,
        dim: int,
        *,
        start: ArrayLike | None = None,
        lengthscale: float | None = None,
        variance: float = 1.0,
        pool: int = 512,
        snap: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
        seed: int = 0,
    ) -> None:
        if isinstance(dim, bool) or not isinstance(dim, int) or dim < 1:
            raise ValueError(f"dim must be a whole number >= 1, got {dim!r}")
        self.dim = dim
        self.lengthscale = 0.25 * np.sqrt(dim) if lengthscale is None else float(lengthscale)
        self.variance = float(variance)
        for name, v in (("lengthscale", self.lengthscale), ("variance", self.variance)):
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if isinstance(pool, bool) or not isinstance(pool, int) or pool < 2:
            raise ValueError(f"pool must be a whole number >= 2, got {pool!r}")
        self.pool = pool
        self.seed = int(seed)
        self._snap = snap
        self._points: list[NDArray[np.float64]] = []
        #: The answers so far: (index of a, index of b, outcome in :data:`OUTCOMES`).
        self.comparisons: list[tuple[int, int, float]] = []
        self._fit: tuple[NDArray[np.float64], ...] | None = None
        self._start = self._index(np.full(dim, 0.5) if start is None else start)

    # -- the data ----------------------------------------------------------------------------

    def _check_point(self, x: ArrayLike, name: str = "point") -> NDArray[np.float64]:
        p = np.asarray(x, dtype=np.float64)
        if p.shape != (self.dim,):
            raise ValueError(f"{name} must have shape ({self.dim},), got {p.shape}")
        if not np.all(np.isfinite(p)) or np.any(p < 0.0) or np.any(p > 1.0):
            raise ValueError(f"{name} must lie in the unit cube [0, 1]^{self.dim}, got {p}")
        return p

    def _index(self, x: ArrayLike, name: str = "point") -> int:
        """The index of a point among the tried ones (added if new)."""
        p = self._check_point(x, name)
        for i, q in enumerate(self._points):
            if np.array_equal(p, q):
                return i
        self._points.append(p.copy())
        return len(self._points) - 1

    @property
    def points(self) -> NDArray[np.float64]:
        """Every point compared so far (and the start), shape (n, dim)."""
        return np.array(self._points)

    def update(self, a: ArrayLike, b: ArrayLike, winner: str) -> None:
        """Record one answer about the pair (a, b): ``winner`` is ``"a"``, ``"b"`` or ``"tie"``.

        Raises:
            ValueError: an unknown ``winner``, a point outside the cube, or a = b (nothing to
                learn from comparing a map with itself); the model is then unchanged.
        """
        if winner not in OUTCOMES:
            raise ValueError(f"winner must be one of {', '.join(OUTCOMES)}, got {winner!r}")
        pa, pb = self._check_point(a, "a"), self._check_point(b, "b")
        if np.array_equal(pa, pb):
            raise ValueError("a and b are the same point: compare two different maps")
        self.comparisons.append((self._index(pa), self._index(pb), OUTCOMES[winner]))
        self._fit = None

    # -- the posterior -----------------------------------------------------------------------

    def kernel(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """The prior covariance between the rows of ``x`` (n, dim) and ``y`` (m, dim)."""
        x2, y2 = np.atleast_2d(x), np.atleast_2d(y)
        d2 = np.sum((x2[:, None, :] - y2[None, :, :]) ** 2, axis=-1)
        return self.variance * np.exp(-0.5 * d2 / self.lengthscale**2)

    def _pairs(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
        c = np.array(self.comparisons, dtype=np.float64).reshape(-1, 3)
        return c[:, 0].astype(np.int64), c[:, 1].astype(np.int64), c[:, 2]

    def log_likelihood(self, f: ArrayLike) -> float:
        """The log likelihood of the answers given utilities ``f`` at :attr:`points`."""
        i, j, y = self._pairs()
        d = np.asarray(f, dtype=np.float64)[i] - np.asarray(f, dtype=np.float64)[j]
        return float(np.sum(y * log_expit(d) + (1.0 - y) * log_expit(-d)))

    def _grad_hess(self, f: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The log likelihood's gradient and its negative Hessian W (n x n, PSD)."""
        i, j, y = self._pairs()
        n = len(self._points)
        s = expit(f[i] - f[j])
        r = y - s  # d loglik / d (f_i - f_j)
        g = np.zeros(n)
        np.add.at(g, i, r)
        np.add.at(g, j, -r)
        w = s * (1.0 - s)
        W = np.zeros((n, n))
        np.add.at(W, (i, i), w)
        np.add.at(W, (j, j), w)
        np.add.at(W, (i, j), -w)
        np.add.at(W, (j, i), -w)
        return g, W

    def _posterior(self) -> tuple[NDArray[np.float64], ...]:
        """(X, mode f, gradient at the mode, W, (I + W K)^-1 W): the Laplace approximation."""
        if self._fit is not None:
            return self._fit
        X = self.points
        n = len(X)
        K = self.kernel(X, X) + _JITTER * self.variance * np.eye(n)
        f = np.zeros(n)
        objective = -self.log_likelihood(f)  # -log posterior up to a constant, at f = 0
        for _ in range(100):
            g, W = self._grad_hess(f)
            # Newton: f_new = (K^-1 + W)^-1 (W f + g) = solve(I + K W, K (W f + g)).
            f_new = np.linalg.solve(np.eye(n) + K @ W, K @ (W @ f + g))
            step = f_new - f
            # Halve the step until the log posterior rises (Newton on a concave objective
            # rarely needs it, but a far start can overshoot).
            for _ in range(30):
                cand = f + step
                obj = -self.log_likelihood(cand) + 0.5 * float(cand @ np.linalg.solve(K, cand))
                if obj <= objective + 1e-12:
                    break
                step = step / 2.0
            done = np.max(np.abs(cand - f)) < 1e-10
            f, objective = cand, obj
            if done:
                break
        g, W = self._grad_hess(f)
        # (K + W^-1)^-1, written so that a singular W (a point in no answer) is fine.
        B: NDArray[np.float64] = np.linalg.solve(np.eye(n) + W @ K, W).astype(np.float64)
        self._fit = (X, f, g, W, B)
        return self._fit

    def mode(self) -> NDArray[np.float64]:
        """The posterior mode of the utility at :attr:`points` (the MAP estimate)."""
        return self._posterior()[1].copy()

    def utility(self, x: ArrayLike) -> Utility:
        """The posterior utility at the rows of ``x`` (m, dim): its mean and sd."""
        mean, var, _ = self._marginals(np.atleast_2d(np.asarray(x, dtype=np.float64)))
        return Utility(mean, np.sqrt(var))

    def _marginals(
        self, x: NDArray[np.float64], ref: NDArray[np.float64] | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
        """Posterior mean and variance at the rows of ``x``, and their covariance with the
        utility at ``ref`` (when given)."""
        X, _, g, _, B = self._posterior()
        ks = self.kernel(X, x)  # (n, m)
        # At the mode K^-1 f = g, so the mean is k*^T g; the covariance is
        # k(x, x') - k*^T (K + W^-1)^-1 k*'.
        Bks = B @ ks
        var = np.maximum(self.variance - np.sum(ks * Bks, axis=0), 0.0)
        cov = None
        if ref is not None:
            kr = self.kernel(X, ref[None, :])[:, 0]
            cov = self.kernel(ref[None, :], x)[0] - kr @ Bks
        return ks.T @ g, var, cov

    def best(self) -> NDArray[np.float64]:
        """The tried point with the highest posterior mean utility (the start until something
        has been compared): only a map the person has felt is recommended."""
        if not self.comparisons:
            return self._points[self._start].copy()
        return self._points[int(np.argmax(self.mode()))].copy()

    # -- the next question -------------------------------------------------------------------

    def candidates(self) -> NDArray[np.float64]:
        """Fresh candidates for a proposal: uniform in the cube, near the best, the tried."""
        rng = np.random.default_rng([self.seed, len(self.comparisons)])
        half = self.pool // 2
        near = self.best() + rng.normal(0.0, self.lengthscale / 2.0, (self.pool - half, self.dim))
        fresh = rng.uniform(0.0, 1.0, (half, self.dim))
        cand = np.vstack([fresh, np.clip(near, 0.0, 1.0)])
        if self._snap is not None:
            cand = np.asarray(self._snap(cand), dtype=np.float64)
        return np.vstack([cand, self.points])

    def difference(
        self, x: ArrayLike, over: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The posterior mean and sd of f(x) - f(over), for each row of ``x``."""
        xs = np.atleast_2d(np.asarray(x, dtype=np.float64))
        ref = self._check_point(over, "over")
        mean, var, cov = self._marginals(xs, ref)
        ref_mean, ref_var, _ = self._marginals(ref[None, :])
        assert cov is not None
        sd = np.sqrt(np.maximum(var + ref_var[0] - 2.0 * cov, 0.0))
        return mean - ref_mean[0], sd

    def prob_better(self, x: ArrayLike, over: ArrayLike) -> NDArray[np.float64]:
        """P(f(x) > f(over)) under the (Gaussian) posterior, for each row of ``x``."""
        mu, sd = self.difference(x, over)
        z = np.divide(mu, sd, out=np.zeros_like(mu), where=sd > 0)
        return np.where(sd > 1e-12, norm.cdf(z), (mu > 0).astype(np.float64))

    def expected_improvement(self, x: ArrayLike, over: ArrayLike) -> NDArray[np.float64]:
        """E[max(f(x) - f(over), 0)] under the joint posterior, for each row of ``x``."""
        mu, sd = self.difference(x, over)
        z = np.divide(mu, sd, out=np.zeros_like(mu), where=sd > 0)
        ei = mu * norm.cdf(z) + sd * norm.pdf(z)
        return np.where(sd > 1e-12, ei, np.maximum(mu, 0.0))

    def propose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The next pair (a, b): the current best against the candidate with the highest
        expected improvement over it."""
        a = self.best()
        cand = self.candidates()
        cand = cand[np.any(cand != a, axis=1)]
        ei = self.expected_improvement(cand, a)
        return a, cand[int(np.argmax(ei))].copy()
