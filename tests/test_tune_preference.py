"""The preference model against hand-worked cases, a direct maximisation, and a synthetic judge."""

import numpy as np
import pytest
from scipy.optimize import brentq, minimize
from scipy.special import expit

from adr.tune.preference import PreferenceModel

# Two corners of the square: with a tiny length scale their utilities are independent a priori.
A, B, C = np.array([0.0, 0.0]), np.array([1.0, 1.0]), np.array([0.0, 1.0])


def independent(variance=1.0):
    return PreferenceModel(2, start=A, lengthscale=1e-3, variance=variance)


@pytest.mark.parametrize(("wins", "losses", "ties"), [(3, 1, 0), (1, 4, 0), (2, 1, 2), (5, 5, 1)])
def test_two_items_flat_prior_give_the_bradley_terry_mle(wins, losses, ties):
    # With a prior far wider than the data, the MAP is the MLE, which for two items is
    # log((wins + ties / 2) / (losses + ties / 2)) (ties count half a win each way).
    m = independent(variance=1e6)
    for w, n in (("a", wins), ("b", losses), ("tie", ties)):
        for _ in range(n):
            m.update(A, B, w)
    f = m.mode()
    assert f[0] - f[1] == pytest.approx(np.log((wins + ties / 2) / (losses + ties / 2)), abs=1e-4)


def test_one_answer_with_a_unit_prior_by_hand():
    # Independent N(0, s^2) utilities, one answer "A": by symmetry f_b = -f_a, and the mode
    # solves f_a = s^2 (1 - sigmoid(2 f_a)).
    s2 = 2.0
    m = independent(variance=s2)
    m.update(A, B, "a")
    fa = brentq(lambda x: x - s2 * (1.0 - expit(2.0 * x)), 0.0, 10.0)
    assert m.mode() == pytest.approx([fa, -fa], abs=1e-8)
    # The answer alone cannot tell which map is better: swapping the names swaps the mode.
    m2 = independent(variance=s2)
    m2.update(B, A, "b")
    assert m2.mode() == pytest.approx([fa, -fa], abs=1e-8)


def test_a_tie_keeps_two_items_level():
    m = independent()
    m.update(A, B, "tie")
    assert m.mode() == pytest.approx([0.0, 0.0], abs=1e-12)
    assert m.best() == pytest.approx(A)


def _log_posterior_by_scipy(model, answers):
    """The MAP of the same model, found by a general optimiser on its own formula."""
    X = model.points
    K = model.kernel(X, X) + 1e-8 * np.eye(len(X))
    Kinv = np.linalg.inv(K)
    idx = {tuple(p): i for i, p in enumerate(X)}

    def neg(f):
        total = 0.0
        for a, b, w in answers:
            d = f[idx[tuple(a)]] - f[idx[tuple(b)]]
            y = {"a": 1.0, "b": 0.0, "tie": 0.5}[w]
            total += y * np.log(expit(d)) + (1 - y) * np.log(expit(-d))
        return -total + 0.5 * f @ Kinv @ f

    return minimize(neg, np.zeros(len(X)), method="BFGS", options={"gtol": 1e-10}).x


def test_three_correlated_items_match_a_direct_maximisation():
    answers = [(A, B, "a"), (B, C, "a"), (A, C, "tie"), (C, A, "b"), (A, B, "a")]
    m = PreferenceModel(2, start=A, lengthscale=0.8, variance=1.5)
    for a, b, w in answers:
        m.update(a, b, w)
    assert m.mode() == pytest.approx(_log_posterior_by_scipy(m, answers), abs=1e-5)
    assert m.best() == pytest.approx(A)


def test_laplace_covariance_is_the_inverse_hessian_of_the_log_posterior():
    answers = [(A, B, "a"), (B, C, "b"), (A, C, "a")]
    m = PreferenceModel(2, start=A, lengthscale=0.7)
    for a, b, w in answers:
        m.update(a, b, w)
    X, f = m.points, m.mode()
    K = m.kernel(X, X) + 1e-8 * np.eye(3)
    # The log likelihood's negative Hessian, written out pair by pair.
    W = np.zeros((3, 3))
    for i, j in ((0, 1), (1, 2), (0, 2)):
        s = expit(f[i] - f[j])
        v = np.zeros(3)
        v[i], v[j] = 1.0, -1.0
        W += s * (1 - s) * np.outer(v, v)
    cov = np.linalg.inv(np.linalg.inv(K) + W)
    u = m.utility(X)
    assert u.mean == pytest.approx(f, abs=1e-7)
    assert u.sd == pytest.approx(np.sqrt(np.diag(cov)), abs=1e-6)
    # The expected improvement of C over A uses their joint posterior (checked by sampling).
    draws = np.random.default_rng(1).multivariate_normal(f, cov, size=400_000)
    ei_mc = np.mean(np.maximum(draws[:, 2] - draws[:, 0], 0.0))
    assert m.expected_improvement([C], A)[0] == pytest.approx(ei_mc, rel=0.01)
    p_mc = np.mean(draws[:, 0] > draws[:, 1])
    assert m.prob_better([A], B)[0] == pytest.approx(p_mc, abs=0.003)
    # Far from every answer the prior comes back.
    short = PreferenceModel(2, start=A, lengthscale=0.05)
    short.update(A, B, "a")
    far = short.utility([[0.5, 0.5]])
    assert far.mean == pytest.approx([0.0], abs=1e-9)
    assert far.sd == pytest.approx([1.0], abs=1e-9)


def test_the_prior_has_no_preference():
    m = PreferenceModel(3)
    u = m.utility(np.random.default_rng(0).uniform(size=(5, 3)))
    assert u.mean == pytest.approx(np.zeros(5))
    assert u.sd == pytest.approx(np.ones(5))
    assert m.best() == pytest.approx([0.5, 0.5, 0.5])


def test_proposals_depend_only_on_the_answers():
    def run():
        m = PreferenceModel(3, seed=4)
        pairs = []
        for k in range(4):
            a, b = m.propose()
            assert not np.array_equal(a, b)
            assert np.all((b >= 0) & (b <= 1))
            pairs.append((a, b))
            m.update(a, b, "ab"[k % 2])
        return pairs

    first, second = run(), run()
    for (a1, b1), (a2, b2) in zip(first, second):
        assert np.array_equal(a1, a2) and np.array_equal(b1, b2)
    # The first question is the start against the model's proposal.
    assert first[0][0] == pytest.approx([0.5, 0.5, 0.5])


def test_the_next_pair_starts_from_the_best():
    m = independent()
    m.update(A, B, "b")
    a, _ = m.propose()
    assert a == pytest.approx(B)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((A, B, "A"), "winner must be one of"),
        ((A, A, "a"), "the same point"),
        ((A, [0.5, 1.5], "a"), "unit cube"),
        ((A, [0.5, np.nan], "a"), "unit cube"),
        ((A, [0.5, 0.5, 0.5], "a"), r"shape \(2,\)"),
    ],
)
def test_a_bad_answer_is_refused_and_changes_nothing(args, message):
    m = independent()
    m.update(A, B, "a")
    before = (m.points.copy(), list(m.comparisons), m.mode())
    with pytest.raises(ValueError, match=message):
        m.update(*args)
    assert np.array_equal(m.points, before[0])
    assert m.comparisons == before[1]
    assert m.mode() == pytest.approx(before[2])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dim": 0}, "dim"),
        ({"dim": 2, "lengthscale": 0.0}, "lengthscale"),
        ({"dim": 2, "variance": np.inf}, "variance"),
        ({"dim": 2, "pool": 1}, "pool"),
        ({"dim": 2, "start": [0.5, 2.0]}, "unit cube"),
    ],
)
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PreferenceModel(**kwargs)


def _judge_run(dim, rounds, seed, noise=0.1):
    """A synthetic judge: utility -4 |x - x*|^2, felt with Gaussian noise per map."""
    rng = np.random.default_rng(seed)
    opt = rng.uniform(0.15, 0.85, dim)

    def u(x):
        return -4.0 * float(np.sum((np.asarray(x) - opt) ** 2))

    m = PreferenceModel(dim, seed=seed)
    for _ in range(rounds):
        a, b = m.propose()
        m.update(a, b, "a" if u(a) + rng.normal(0, noise) > u(b) + rng.normal(0, noise) else "b")
    return u(m.best()), u(np.full(dim, 0.5)), float(np.linalg.norm(m.best() - opt))


@pytest.mark.parametrize(("dim", "rounds"), [(2, 25), (4, 40)])
def test_it_converges_on_a_known_utility(dim, rounds):
    results = [_judge_run(dim, rounds, seed) for seed in range(5)]
    gains = [best - start for best, start, _ in results]
    dists = [d for *_, d in results]
    # The best found is better than the start on every seed, and near the true best.
    assert min(gains) > 0.0
    assert np.median(dists) < 0.12 * np.sqrt(dim)
    assert np.median([-best for best, _, _ in results]) < 4.0 * (0.12 * np.sqrt(dim)) ** 2
