"""A small Gaussian process for Bayesian optimisation, on NumPy and SciPy.

- **Kernel**: Matérn 5/2 with one lengthscale per coordinate (ARD),
  ``k(x, x') = s² (1 + √5 r + 5 r² / 3) exp(-√5 r)``, ``r² = Σ_i ((x_i - x'_i) / ℓ_i)²``,
  plus observation noise σ² on the diagonal. The targets are standardised (mean 0, sd 1), so
  the prior mean is the data's mean.
- **Hyperparameters** (log ℓ_i, log s², log σ²) by maximum marginal likelihood: L-BFGS-B
  (``scipy.optimize.minimize``) with the analytic gradient, from a default start and a few
  seeded random ones, within bounds that keep the problem well posed on the unit cube.
- **Expected improvement** over the incumbent, the best posterior mean at an observed point
  (observations are noisy, so the best observed value would be an optimistic incumbent).

A new :class:`GP` is fitted at once; :meth:`GP.condition` adds points with the same
hyperparameters (used to propose a batch: the pending points are believed at their mean).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import linalg, optimize
from scipy.linalg import lapack
from scipy.stats import norm

__all__ = ["GP", "Hyper", "expected_improvement", "matern52"]

_SQRT5 = math.sqrt(5.0)
# Bounds of the hyperparameters (standardised targets, inputs on the unit cube): a lengthscale
# from a thirtieth of the cube to thirty cubes (a coordinate that does not matter), a signal
# variance around the data's, and a noise variance from nearly none to twice the data's.
_LOG_LENGTH = (math.log(0.03), math.log(30.0))
_LOG_SIGNAL = (math.log(0.05), math.log(20.0))
_LOG_NOISE = (math.log(1e-6), math.log(2.0))
_JITTER = 1e-10


def matern52(
    a: ArrayLike, b: ArrayLike, lengthscales: ArrayLike, variance: float
) -> NDArray[np.float64]:
    """The Matérn 5/2 ARD kernel matrix between rows of ``a`` (n, d) and ``b`` (m, d)."""
    ls = np.asarray(lengthscales, dtype=np.float64)
    x = np.asarray(a, dtype=np.float64) / ls
    y = np.asarray(b, dtype=np.float64) / ls
    sq = np.sum(x * x, 1)[:, None] + np.sum(y * y, 1)[None, :] - 2.0 * x @ y.T
    r = np.sqrt(np.maximum(sq, 0.0))
    return variance * (1.0 + _SQRT5 * r + 5.0 / 3.0 * r * r) * np.exp(-_SQRT5 * r)


@dataclass(frozen=True)
class Hyper:
    """The kernel's hyperparameters (on the standardised scale of the targets)."""

    lengthscales: NDArray[np.float64]
    signal: float
    noise: float

    def vector(self) -> NDArray[np.float64]:
        return np.log(np.concatenate([self.lengthscales, [self.signal, self.noise]]))

    @staticmethod
    def from_vector(theta: ArrayLike) -> Hyper:
        e = np.exp(np.asarray(theta, dtype=np.float64))
        return Hyper(e[:-2], float(e[-2]), float(e[-1]))


def _neg_lml(
    theta: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64]]:
    """Minus the log marginal likelihood of standardised ``y`` and its gradient in theta."""
    h = Hyper.from_vector(theta)
    n, d = x.shape
    diff = (x[:, None, :] - x[None, :, :]) / h.lengthscales  # (n, n, d)
    r = np.sqrt(np.sum(diff * diff, axis=2))
    e = np.exp(-_SQRT5 * r)
    kf = h.signal * (1.0 + _SQRT5 * r + 5.0 / 3.0 * r * r) * e
    k = kf + (h.noise + _JITTER) * np.eye(n)
    try:
        chol = np.linalg.cholesky(k)
    except np.linalg.LinAlgError:
        return 1e25, np.zeros_like(theta)
    # K^-1 from the triangular inverse: a solve against the identity is many times slower
    # with a threaded BLAS on a busy machine.
    linv, info = lapack.dtrtri(chol, lower=1)
    if info != 0:
        return 1e25, np.zeros_like(theta)
    kinv = linv.T @ linv
    alpha = kinv @ y
    value = 0.5 * y @ alpha + np.sum(np.log(np.diag(chol))) + 0.5 * n * math.log(2 * math.pi)
    w = np.outer(alpha, alpha) - kinv  # αα^T - K^-1
    # dK/dlog ℓ_i = s² (5/3) (1 + √5 r) exp(-√5 r) (Δ_i / ℓ_i)²
    common = h.signal * 5.0 / 3.0 * (1.0 + _SQRT5 * r) * e
    grad = np.empty(d + 2)
    grad[:d] = -0.5 * np.einsum("ij,ijk->k", w * common, diff * diff)
    grad[d] = -0.5 * np.sum(w * kf)
    grad[d + 1] = -0.5 * np.trace(w) * h.noise
    return float(value), grad


class GP:
    """A Gaussian process regression of ``y`` on ``x`` (points of the unit cube).

    Args:
        x: (n, d) inputs, n >= 1.
        y: (n,) finite targets.
        hyper: fixed hyperparameters; None fits them by maximum marginal likelihood.
        restarts: random starts of the fit besides the default one (and ``start``).
        seed: seeds the random starts.
        start: hyperparameters to start the fit from as well (e.g. the last fit's).

    Raises:
        ValueError: shapes that do not match, no points, or targets that are not finite.
    """

    def __init__(
        self,
        x: ArrayLike,
        y: ArrayLike,
        *,
        hyper: Hyper | None = None,
        restarts: int = 2,
        seed: int = 0,
        start: Hyper | None = None,
    ) -> None:
        xa = np.atleast_2d(np.asarray(x, dtype=np.float64))
        ya = np.asarray(y, dtype=np.float64).ravel()
        if xa.shape[0] != ya.shape[0] or ya.size == 0:
            raise ValueError(
                f"need n >= 1 points with one target each, got x {xa.shape}, y {ya.shape}"
            )
        if not (np.all(np.isfinite(xa)) and np.all(np.isfinite(ya))):
            raise ValueError("the GP's inputs and targets must be finite")
        self.x = xa
        self.y = ya
        self._mean = float(ya.mean())
        sd = float(ya.std())
        self._scale = sd if sd > 1e-12 else 1.0
        self._z = (ya - self._mean) / self._scale
        self.hyper = hyper if hyper is not None else self._fit(restarts, seed, start)
        k = matern52(xa, xa, self.hyper.lengthscales, self.hyper.signal)
        k[np.diag_indices_from(k)] += self.hyper.noise + _JITTER
        self._chol = linalg.cho_factor(k, lower=True)
        self._alpha = linalg.cho_solve(self._chol, self._z)

    def _fit(self, restarts: int, seed: int, start: Hyper | None) -> Hyper:
        d = self.x.shape[1]
        bounds = [_LOG_LENGTH] * d + [_LOG_SIGNAL, _LOG_NOISE]
        rng = np.random.default_rng(seed)
        starts = [np.array([math.log(0.5)] * d + [0.0, math.log(0.1)])]
        lo, hi = np.array(bounds).T
        # asarray only for the type checker: with array bounds, uniform already returns an array.
        starts += [np.asarray(rng.uniform(lo, hi), dtype=np.float64) for _ in range(restarts)]
        if start is not None and len(start.lengthscales) == d:
            starts.append(np.clip(start.vector(), lo, hi))
        best: tuple[float, NDArray[np.float64]] | None = None
        for s in starts:
            res = optimize.minimize(
                _neg_lml, s, args=(self.x, self._z), jac=True, method="L-BFGS-B", bounds=bounds
            )
            if np.isfinite(res.fun) and (best is None or res.fun < best[0]):
                best = (float(res.fun), res.x)
        assert best is not None  # the default start is always finite for distinct points
        return Hyper.from_vector(best[1])

    def log_marginal_likelihood(self) -> float:
        """The log marginal likelihood of the standardised targets at the fitted hyperparameters."""
        return -_neg_lml(self.hyper.vector(), self.x, self._z)[0]

    def predict(self, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Posterior mean and standard deviation of the latent function at points (m, d), in
        the targets' units (the noise is not included)."""
        xs = np.atleast_2d(np.asarray(x, dtype=np.float64))
        ks = matern52(self.x, xs, self.hyper.lengthscales, self.hyper.signal)
        mean = ks.T @ self._alpha
        v = linalg.solve_triangular(self._chol[0], ks, lower=True)
        var = np.maximum(self.hyper.signal - np.sum(v * v, axis=0), 0.0)
        return self._mean + self._scale * mean, self._scale * np.sqrt(var)

    def condition(self, x: ArrayLike, y: ArrayLike) -> GP:
        """A GP with these points added, keeping this one's hyperparameters and its
        standardisation of the targets (no refit)."""
        xa = np.vstack([self.x, np.atleast_2d(np.asarray(x, dtype=np.float64))])
        ya = np.concatenate([self.y, np.asarray(y, dtype=np.float64).ravel()])
        out = GP.__new__(GP)
        out.x, out.y, out._mean, out._scale = xa, ya, self._mean, self._scale
        out._z = (ya - self._mean) / self._scale
        out.hyper = self.hyper
        k = matern52(xa, xa, self.hyper.lengthscales, self.hyper.signal)
        k[np.diag_indices_from(k)] += self.hyper.noise + _JITTER
        out._chol = linalg.cho_factor(k, lower=True)
        out._alpha = linalg.cho_solve(out._chol, out._z)
        return out

    @property
    def lengthscales(self) -> NDArray[np.float64]:
        """The fitted ARD lengthscales (unit-cube units): short means the coordinate matters."""
        return self.hyper.lengthscales.copy()


def expected_improvement(
    mean: ArrayLike, sd: ArrayLike, best: float, xi: float = 0.0
) -> NDArray[np.float64]:
    """EI of maximisation over ``best``: ``E[max(f - best - xi, 0)]`` for f ~ N(mean, sd²);
    ``max(mean - best - xi, 0)`` where sd is 0."""
    m = np.asarray(mean, dtype=np.float64)
    s = np.asarray(sd, dtype=np.float64)
    gain = m - best - xi
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(s > 0, gain / s, 0.0)
    ei = gain * norm.cdf(z) + s * norm.pdf(z)
    return np.where(s > 0, np.maximum(ei, 0.0), np.maximum(gain, 0.0))
