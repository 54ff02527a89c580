"""The option search: Bayesian optimisation over :mod:`adr.tune.space`, then repeats over seeds.

1. **Initial design**: the defaults point and ``initial - 1`` scrambled Sobol points
   (``scipy.stats.qmc``), snapped to the categorical choices.
2. **Bayesian optimisation** up to ``budget`` evaluations: a :class:`adr.tune.gp.GP` (Matérn 5/2
   ARD, hyperparameters by maximum marginal likelihood) on every result so far; the next point
   maximises expected improvement over 2048 random points and, around the five best points by
   posterior mean, 240 local perturbations (sd 0.15 and 0.05 of the cube), all snapped. The
   evaluations run in ``workers`` processes; a point proposed while others are still running
   conditions the GP on those at their posterior mean (the "kriging believer"), so two
   workers never get the same point. A map the engine cannot build scores the worst objective
   seen so far. Every search evaluation uses one seed (common random numbers), so the GP
   models the options' effect, not the seed's.
3. **Repeats**: the ``top`` best distinct points by posterior mean and the defaults, each over
   ``repeats`` fresh seeds (paired: every candidate meets the same seeds); the recommendation
   is the one with the best mean objective, the defaults if they are best.
4. **Confirmation**: the recommendation and the defaults over ``repeats`` more fresh seeds, not
   used to choose it; its predicted effect on each measure (objective, completion, time to
   first reach, raw path) is the mean paired difference over those seeds with a percentile
   bootstrap 95 % CI, so the choice's own luck does not inflate it.
5. **Which options mattered**: a one-at-a-time sensitivity analysis on the final GP: each
   option is swept over its range (every choice of a categorical one) with the others at the
   recommendation, and its importance is the spread (max - min) of the posterior mean, in
   objective units. A filter's parameter that the recommendation's filter does not use is
   listed as unused. The ARD lengthscales are reported beside it.

Seeds: the search uses ``seed``; the repeats ``seed + 1 .. seed + repeats``; the confirmation
the next ``repeats``. With one worker the whole run is reproducible; with more, the order in
which results come back can change the proposals.
"""

from __future__ import annotations

import contextlib
import functools
import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import qmc

from adr.sim.participant import ParticipantParams
from adr.tune import space
from adr.tune.block import Baseline, BlockResult, BlockSettings, evaluate
from adr.tune.gp import GP, Hyper, expected_improvement

__all__ = [
    "Effect",
    "Evaluation",
    "Importance",
    "SearchSettings",
    "TuneResult",
    "initial_design",
    "maximise",
    "tune",
]

_RANDOM = 2048
_LOCAL = ((0.15, 24), (0.05, 24))  # (sd, count) of perturbations around each good point
_GOOD = 5
_STAGES = ("search", "repeats", "confirmation")
#: The measures whose effect is reported, with the BlockResult attribute they come from.
MEASURES: tuple[tuple[str, str], ...] = (
    ("objective", "objective"),
    ("completion", "completion"),
    ("time to first reach (s)", "time_to_first_reach"),
    ("raw path", "raw_path"),
)


@dataclass(frozen=True)
class SearchSettings:
    """How much searching to do (see the module docstring).

    Attributes:
        budget: search evaluations, the initial design included.
        initial: points of the initial design, the defaults included.
        workers: processes that evaluate at the same time.
        seed: the search's seed; the repeats and the confirmation take the next ones.
        repeats: fresh seeds per candidate in the repeats, and again in the confirmation.
        top: best search points re-evaluated besides the defaults.
        block: the block each evaluation runs.
    """

    budget: int = 40
    initial: int = 12
    workers: int = 2
    seed: int = 0
    repeats: int = 6
    top: int = 3
    block: BlockSettings = field(default_factory=BlockSettings)

    def __post_init__(self) -> None:
        for name, lo in (("budget", 1), ("initial", 2), ("workers", 1), ("repeats", 2), ("top", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ValueError(f"{name} must be a whole number >= {lo}, got {v!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative whole number, got {self.seed!r}")
        if self.budget < self.initial:
            raise ValueError(
                f"budget ({self.budget}) must be at least the initial design ({self.initial} "
                "points, the defaults included)"
            )

    @property
    def evaluations(self) -> int:
        """Evaluations of a whole run at most: the search, the repeats, the confirmation."""
        return self.budget + (self.top + 1) * self.repeats + 2 * self.repeats


@dataclass(frozen=True)
class Evaluation:
    """One evaluation: its stage, point, seed and block."""

    index: int
    stage: str
    point: NDArray[np.float64]
    seed: int
    result: BlockResult

    @property
    def objective(self) -> float:
        return self.result.objective


@dataclass(frozen=True)
class Effect:
    """The predicted effect of the recommendation on one measure, against the defaults.

    ``difference`` is the mean paired difference (recommended - defaults) over ``n`` seeds,
    with its bootstrap CI [low, high]; ``defaults`` and ``recommended`` are the two means.
    """

    measure: str
    defaults: float
    recommended: float
    difference: float
    low: float
    high: float
    n: int


@dataclass(frozen=True)
class Importance:
    """How much one option mattered: the spread of the GP's mean when it alone is swept
    (NaN when the recommendation does not use it), and its ARD lengthscale."""

    name: str
    spread: float
    lengthscale: float
    used: bool


@dataclass
class TuneResult:
    """A whole run: every evaluation, the recommendation and its predicted effect.

    Attributes:
        evaluations: in the order they finished.
        recommended: the recommendation's point; ``candidate`` its options.
        defaults_kept: the defaults were best in the repeats.
        effects: per measure (see :data:`MEASURES`); from the confirmation, or when the
            defaults were kept, of the best other candidate in the repeats.
        compared: what ``effects`` compares with the defaults (its options' label).
        importance: per option, most important first.
        gp: the GP fitted on the search.
        seconds: wall time.
    """

    evaluations: list[Evaluation]
    recommended: NDArray[np.float64]
    candidate: space.Candidate
    defaults_kept: bool
    effects: list[Effect]
    compared: str
    importance: list[Importance]
    gp: GP
    seconds: float

    def stage(self, name: str) -> list[Evaluation]:
        return [e for e in self.evaluations if e.stage == name]


# -- the generic optimiser -----------------------------------------------------------------


class _Inline(Executor):
    """Runs each submitted call at once in this process (one worker: no processes)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        f: Future[Any] = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as e:  # handed back to the caller through the future
            f.set_exception(e)
        return f


def _one_blas_thread() -> contextlib.AbstractContextManager[Any]:
    """Limits BLAS to one thread (threadpoolctl, a dependency; without it only slower)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")  # type: ignore[no-any-return]


def _executor(workers: int) -> Executor:
    return ProcessPoolExecutor(max_workers=workers) if workers > 1 else _Inline()


def initial_design(
    dim: int, n: int, seed: int, first: ArrayLike | None = None
) -> NDArray[np.float64]:
    """``n`` points of [0, 1]^dim: ``first`` (if given) and scrambled Sobol points."""
    k = n - (first is not None)
    sobol = qmc.Sobol(dim, scramble=True, seed=seed)
    pts = sobol.random(2 ** max(math.ceil(math.log2(max(k, 1))), 0))[:k]
    if first is not None:
        pts = np.vstack([np.asarray(first, dtype=np.float64)[None, :], pts])
    return pts


def _targets(values: ArrayLike) -> NDArray[np.float64]:
    """The GP's targets: a failed evaluation (NaN) scores the worst value seen."""
    y = np.asarray(values, dtype=np.float64)
    ok = np.isfinite(y)
    return np.where(ok, y, y[ok].min() if ok.any() else 0.0)


def propose(
    x: NDArray[np.float64],
    y: Sequence[float],
    pending: Sequence[NDArray[np.float64]],
    rng: np.random.Generator,
    snap: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    seed: int = 0,
    start: Hyper | None = None,
) -> tuple[NDArray[np.float64], Hyper]:
    """The next point: maximum expected improvement of a GP on (x, y), believing the pending
    points at its mean; random and local candidates, snapped; never a point already taken.
    Returns it with the GP's hyperparameters (``start`` for the next fit)."""
    gp = GP(x, _targets(y), seed=seed, start=start)
    hyper = gp.hyper
    if pending:
        p = np.array(pending)
        gp = gp.condition(p, gp.predict(p)[0])
    d = x.shape[1]
    mean_seen = gp.predict(gp.x)[0]
    best = float(mean_seen.max())
    good = gp.x[np.argsort(-mean_seen)[:_GOOD]]
    cands = [rng.random((_RANDOM, d))]
    for sd, count in _LOCAL:
        for g in good:
            cands.append(g + sd * rng.standard_normal((count, d)))
    c = snap(np.clip(np.vstack(cands), 0.0, 1.0))
    taken = np.min(np.linalg.norm(c[:, None, :] - gp.x[None, :, :], axis=2), axis=1) < 1e-9
    c = c[~taken]
    if len(c) == 0:
        return snap(rng.random((d,))), hyper
    m, s = gp.predict(c)
    ei = expected_improvement(m, s, best)
    return (c[int(np.argmax(ei))] if ei.max() > 0 else c[int(np.argmax(s))]), hyper


def maximise(
    fn: Callable[[NDArray[np.float64]], Any],
    first: NDArray[np.float64],
    *,
    budget: int,
    executor: Executor,
    workers: int,
    seed: int = 0,
    value: Callable[[Any], float] = float,
    snap: Callable[[NDArray[np.float64]], NDArray[np.float64]] = lambda u: u,
    done: Callable[[NDArray[np.float64], Any], None] | None = None,
) -> list[tuple[NDArray[np.float64], Any]]:
    """Bayesian optimisation of ``fn`` on the unit cube: the points ``first`` (the initial
    design), then proposals (:func:`propose`) up to ``budget`` evaluations, ``workers`` at a
    time on ``executor``.

    Args:
        fn: a point (d,) -> a result; ``value(result)`` is the number to maximise (NaN for a
            failed evaluation). It must be picklable for a process executor.
        done: called with each (point, result) as it finishes.

    Returns:
        every (point, result) in the order they finished.
    """
    rng = np.random.default_rng(seed)
    queue = [snap(p) for p in first]
    results: list[tuple[NDArray[np.float64], Any]] = []
    running: dict[Future[Any], NDArray[np.float64]] = {}
    hyper: Hyper | None = None
    while len(results) < budget:
        while len(running) < workers and len(results) + len(running) < budget:
            if queue:
                p = queue.pop(0)
            else:
                x = np.array([r[0] for r in results])
                p, hyper = propose(
                    x,
                    [value(r[1]) for r in results],
                    list(running.values()),
                    rng,
                    snap,
                    seed=seed + len(results),
                    start=hyper,
                )
            running[executor.submit(fn, p)] = p
        finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
        for f in finished:
            p = running.pop(f)
            results.append((p, f.result()))
            if done is not None:
                done(p, results[-1][1])
    return results


# -- the tuner -----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Context:
    person: ParticipantParams
    baseline: Baseline
    block: BlockSettings


def _evaluate(ctx: _Context, seed: int, point: NDArray[np.float64]) -> BlockResult:
    return evaluate(ctx.person, ctx.baseline, space.decode(point), seed, ctx.block)


def _block_objective(r: BlockResult) -> float:
    return r.objective


def _value(r: BlockResult, attr: str) -> float:
    if r.measures is None:
        return math.nan
    return r.objective if attr == "objective" else float(getattr(r.measures, attr))


def _effects(rec: Sequence[BlockResult], base: Sequence[BlockResult]) -> list[Effect]:
    """Paired by seed: mean difference and bootstrap CI per measure."""
    from adr.analysis.stats import bootstrap_ci

    out = []
    for label, attr in MEASURES:
        a = np.array([_value(r, attr) for r in rec])
        b = np.array([_value(r, attr) for r in base])
        ok = np.isfinite(a) & np.isfinite(b)
        ci = bootstrap_ci(a[ok] - b[ok], np.mean)
        est, lo, hi, n = ci if ci is not None else (math.nan, math.nan, math.nan, 0)
        mean_a = float(a[ok].mean()) if ok.any() else math.nan
        mean_b = float(b[ok].mean()) if ok.any() else math.nan
        out.append(Effect(label, mean_b, mean_a, est, lo, hi, n))
    return out


def importance(gp: GP, at: NDArray[np.float64], n: int = 25) -> list[Importance]:
    """One-at-a-time sensitivity of the GP's mean around ``at`` (see the module docstring),
    most important first."""
    cand = space.decode(at)
    used_runtime = set(cand.runtime_options)
    out = []
    for j, d in enumerate(space.DIMS):
        grid = np.array([d.coordinate(c) for c in d.choices]) if d.choices else np.linspace(0, 1, n)
        pts = np.repeat(at[None, :], len(grid), axis=0)
        pts[:, j] = grid
        used = d.kind == "build" or d.name == "smoothing" or d.name in used_runtime
        m = gp.predict(pts)[0]
        out.append(
            Importance(
                d.name,
                float(m.max() - m.min()) if used else math.nan,
                float(gp.lengthscales[j]),
                used,
            )
        )
    return sorted(out, key=lambda i: (not i.used, -(i.spread if i.used else 0.0)))


def tune(
    person: ParticipantParams,
    baseline: Baseline,
    settings: SearchSettings | None = None,
    *,
    progress: Callable[[int, int, int, float], None] | None = None,
) -> TuneResult:
    """Search the options for ``person`` (see the module docstring).

    Args:
        person: the simulated person to tune for (for ``adr tune``, fitted to the study).
        baseline: the person's recorded baseline ``(xyz, t)``; every map is built from it.
        settings: the budget, workers, seeds and block (default :class:`SearchSettings`).
        progress: called after every evaluation with (evaluations done, at most in all,
            stage 0 search / 1 repeats / 2 confirmation, seconds so far).

    Raises:
        ValueError: bad settings, or the defaults' own map cannot be built from the baseline.
    """
    s = settings or SearchSettings()
    start = time.perf_counter()
    ctx = _Context(person, baseline, s.block)
    base = space.snap(space.defaults_point())
    evaluations: list[Evaluation] = []

    def record(stage: str, point: NDArray[np.float64], seed: int, r: BlockResult) -> None:
        evaluations.append(Evaluation(len(evaluations), stage, point, seed, r))
        if progress is not None:
            k = 0 if stage in ("initial", "search") else _STAGES.index(stage)
            progress(len(evaluations), s.evaluations, k, time.perf_counter() - start)

    first = initial_design(len(space.DIMS), s.initial, s.seed, base)
    design = [space.snap(p) for p in first]
    # One BLAS thread: the GP's matrices are tiny, and a threaded BLAS competing with the
    # workers for the same cores made each fit several times slower.
    with _one_blas_thread(), _executor(s.workers) as ex:
        found = maximise(
            functools.partial(_evaluate, ctx, s.seed),
            first,
            budget=s.budget,
            executor=ex,
            workers=s.workers,
            seed=s.seed,
            value=_block_objective,
            snap=space.snap,
            # Results come back in any order with several workers: a point is "initial" by
            # where it came from, not by when it finished.
            done=lambda p, r: record(
                "initial" if any(np.array_equal(p, q) for q in design) else "search", p, s.seed, r
            ),
        )
        x = np.array([p for p, _ in found])
        y = np.array([r.objective for _, r in found])
        gp = GP(x, _targets(y), seed=s.seed)
        candidates = [base, *_best_points(gp, x, y, base, s.top)]
        seeds = [s.seed + 1 + i for i in range(s.repeats)]
        blocks = _run_pairs(ex, ctx, candidates, seeds, functools.partial(record, "repeats"))
        means = [float(np.mean([b.objective for b in row])) for row in blocks]
        if not np.isfinite(means[0]):
            raise ValueError(
                f"the defaults' map cannot be built from this baseline: {blocks[0][0].error}"
            )
        ranked = [m if np.isfinite(m) else -math.inf for m in means]
        win = int(np.argmax(ranked))
        if win == 0:  # the defaults stay: show how the best other candidate compared
            other = 1 + int(np.argmax(ranked[1:])) if len(ranked) > 1 else 0
            effects = _effects(blocks[other], blocks[0])
            compared = space.decode(candidates[other]).label()
        else:
            fresh = [s.seed + 1 + s.repeats + i for i in range(s.repeats)]
            pair = _run_pairs(
                ex, ctx, [base, candidates[win]], fresh, functools.partial(record, "confirmation")
            )
            effects = _effects(pair[1], pair[0])
            compared = space.decode(candidates[win]).label()
    rec = candidates[win]
    return TuneResult(
        evaluations=evaluations,
        recommended=rec,
        candidate=space.decode(rec),
        defaults_kept=win == 0,
        effects=effects,
        compared=compared,
        importance=importance(gp, rec),
        gp=gp,
        seconds=time.perf_counter() - start,
    )


def _best_points(
    gp: GP, x: NDArray[np.float64], y: NDArray[np.float64], base: NDArray[np.float64], k: int
) -> list[NDArray[np.float64]]:
    """Up to ``k`` distinct evaluated points, not the defaults and not failed, best by the
    GP's posterior mean."""
    out: list[NDArray[np.float64]] = []
    for i in np.argsort(-gp.predict(x)[0]):
        if len(out) == k:
            break
        if np.isfinite(y[i]) and not any(np.allclose(x[i], q) for q in (base, *out)):
            out.append(x[i])
    return out


def _run_pairs(
    ex: Executor,
    ctx: _Context,
    points: Sequence[NDArray[np.float64]],
    seeds: Sequence[int],
    done: Callable[[NDArray[np.float64], int, BlockResult], None],
) -> list[list[BlockResult]]:
    """Every point at every seed (``done(point, seed, result)`` as each finishes); the
    result ``[i][j]`` is point i at seed j."""
    futures = {
        ex.submit(_evaluate, ctx, sd, p): (i, j)
        for i, p in enumerate(points)
        for j, sd in enumerate(seeds)
    }
    out: list[list[BlockResult | None]] = [[None] * len(seeds) for _ in points]
    pending = set(futures)
    while pending:
        finished, pending = wait(pending, return_when=FIRST_COMPLETED)
        for f in finished:
            i, j = futures[f]
            out[i][j] = f.result()
            done(points[i], seeds[j], f.result())
    return [[r for r in row if r is not None] for row in out]
