"""The tuner's Gaussian process against independent computations: the Matérn kernel by SciPy's
Bessel function, the posterior by the textbook formula with an explicit inverse, the marginal
likelihood by SciPy's multivariate normal, its gradient by finite differences, and hand-worked
expected improvement."""

import math

import numpy as np
import pytest
from scipy import special
from scipy.stats import multivariate_normal, norm

from adr.tune.gp import GP, Hyper, expected_improvement, matern52, _neg_lml


def matern_bessel(r, nu=2.5, variance=1.0):
    """The general Matérn form, 2^(1-ν)/Γ(ν) (√(2ν) r)^ν K_ν(√(2ν) r)."""
    r = np.asarray(r, dtype=float)
    z = math.sqrt(2 * nu) * r
    with np.errstate(invalid="ignore"):
        k = variance * 2 ** (1 - nu) / special.gamma(nu) * z**nu * special.kv(nu, z)
    return np.where(r == 0, variance, k)


def test_matern_hand_worked_and_by_bessel_function():
    assert matern52([[0.0]], [[1.0]], [1.0], 1.0)[0, 0] == pytest.approx(
        (1 + math.sqrt(5) + 5 / 3) * math.exp(-math.sqrt(5))
    )
    assert matern52([[0.3, 0.2]], [[0.3, 0.2]], [0.1, 7.0], 2.5)[0, 0] == pytest.approx(2.5)
    rng = np.random.default_rng(0)
    a, b = rng.random((5, 3)), rng.random((4, 3))
    ls = np.array([0.2, 0.5, 3.0])
    r = np.sqrt((((a[:, None, :] - b[None, :, :]) / ls) ** 2).sum(-1))
    assert np.allclose(matern52(a, b, ls, 1.7), matern_bessel(r, variance=1.7), rtol=1e-9)


def tiny():
    x = np.array([[0.1, 0.9], [0.4, 0.3], [0.8, 0.5], [0.55, 0.6]])
    y = np.array([1.0, -0.5, 0.3, 2.0])
    return x, y, Hyper(np.array([0.3, 0.6]), 1.4, 0.05)


def test_posterior_matches_the_textbook_formula():
    x, y, h = tiny()
    gp = GP(x, y, hyper=h)
    xs = np.array([[0.2, 0.2], [0.55, 0.6], [1.0, 1.0]])
    mu, sd = y.mean(), y.std()
    z = (y - mu) / sd
    k = matern52(x, x, h.lengthscales, h.signal) + h.noise * np.eye(4)
    ks = matern52(x, xs, h.lengthscales, h.signal)
    kinv = np.linalg.inv(k)
    mean = mu + sd * ks.T @ kinv @ z
    var = h.signal - np.einsum("ij,ik,kj->j", ks, kinv, ks)
    m, s = gp.predict(xs)
    assert np.allclose(m, mean, atol=1e-8) and np.allclose(s, sd * np.sqrt(var), atol=1e-8)


def test_marginal_likelihood_matches_scipy_and_its_gradient_finite_differences():
    x, y, h = tiny()
    gp = GP(x, y, hyper=h)
    z = (y - y.mean()) / y.std()
    cov = matern52(x, x, h.lengthscales, h.signal) + h.noise * np.eye(4)
    assert gp.log_marginal_likelihood() == pytest.approx(
        multivariate_normal(np.zeros(4), cov).logpdf(z), abs=1e-7
    )
    theta = h.vector()
    _, grad = _neg_lml(theta, x, z)
    for i in range(len(theta)):
        e = np.zeros_like(theta)
        e[i] = 1e-6
        fd = (_neg_lml(theta + e, x, z)[0] - _neg_lml(theta - e, x, z)[0]) / 2e-6
        assert grad[i] == pytest.approx(fd, rel=1e-4, abs=1e-6)


def test_interpolates_without_noise_and_reverts_to_the_mean_far_away():
    x, y, h = tiny()
    gp = GP(x, y, hyper=Hyper(h.lengthscales, 1.0, 1e-8))
    m, s = gp.predict(x)
    assert np.allclose(m, y, atol=1e-5) and np.all(s < 1e-3)
    far, sfar = gp.predict([[50.0, 50.0]])
    assert far[0] == pytest.approx(y.mean()) and sfar[0] == pytest.approx(y.std(), rel=1e-6)


def test_maximum_likelihood_finds_the_coordinate_that_matters():
    rng = np.random.default_rng(3)
    x = rng.random((40, 3))
    y = np.sin(6 * x[:, 0]) + 0.01 * rng.standard_normal(40)  # only x0 matters
    gp = GP(x, y, seed=1)
    ls = gp.lengthscales
    assert ls[0] < 0.5 and ls[1] > 3 * ls[0] and ls[2] > 3 * ls[0]
    assert gp.hyper.noise < 0.05  # nearly noiseless on the standardised scale
    # the fit is at least as likely as the default start
    start = Hyper(np.full(3, 0.5), 1.0, 0.1)
    assert gp.log_marginal_likelihood() >= GP(x, y, hyper=start).log_marginal_likelihood()


def test_condition_adds_points_with_the_same_hyperparameters():
    x, y, h = tiny()
    gp = GP(x[:3], y[:3], hyper=h).condition(x[3:], y[3:])
    ref = GP(x, y, hyper=h)
    assert gp.hyper == h
    # the same standardisation as the first three, so compare through a direct formula
    mu, sd = y[:3].mean(), y[:3].std()
    k = matern52(x, x, h.lengthscales, h.signal) + h.noise * np.eye(4)
    xs = np.array([[0.3, 0.3]])
    ks = matern52(x, xs, h.lengthscales, h.signal)
    expect = mu + sd * ks.T @ np.linalg.solve(k, (y - mu) / sd)
    assert gp.predict(xs)[0] == pytest.approx(expect)
    assert ref.predict(x[3:])[0] == pytest.approx(gp.predict(x[3:])[0], abs=0.5)


def test_expected_improvement_hand_worked():
    assert expected_improvement([1.0], [1.0], 1.0)[0] == pytest.approx(norm.pdf(0))
    assert expected_improvement([2.0, 0.0], [0.0, 0.0], 1.0).tolist() == [1.0, 0.0]
    # E[max(f - b, 0)] by quadrature for f ~ N(0.3, 0.5²), b = 0.5
    f = np.linspace(0.3 - 10 * 0.5, 0.3 + 10 * 0.5, 200001)
    quad = np.trapezoid(np.maximum(f - 0.5, 0) * norm.pdf(f, 0.3, 0.5), f)
    assert expected_improvement([0.3], [0.5], 0.5)[0] == pytest.approx(quad, rel=1e-6)


def test_bad_inputs_are_value_errors():
    with pytest.raises(ValueError, match="one target each"):
        GP(np.zeros((3, 2)), np.zeros(2))
    with pytest.raises(ValueError, match="finite"):
        GP(np.zeros((2, 2)), [0.0, np.nan])
