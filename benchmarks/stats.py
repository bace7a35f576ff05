"""Statistics of benchmark scores over seeds, with ``rliable`` (the ``stats`` extra).

    pip install "sail-sb3[stats]"      # rliable

    from benchmarks import stats
    s = stats.summarize(p_over_seeds)           # mean, std, IQM, 95 % bootstrap CIs
    poi = stats.improvement(p_sail, p_ablation)  # P(SAIL > ablation) and its 95 % CI
    agg = stats.aggregate({"CartPole-v1": p_cp, "LunarLander": p_ll})  # over envs

Scores are one number per run (seed); a "task" is an environment. The interquartile mean
(IQM) is the 25 % trimmed mean (``scipy.stats.trim_mean(x, 0.25)``, rliable's
``metrics.aggregate_iqm``); confidence intervals are rliable's stratified bootstrap
(``library.get_interval_estimates``, percentile method, runs resampled within each task); the
probability of improvement is rliable's ``metrics.probability_of_improvement``: the
Mann-Whitney U statistic over all run pairs, ``P(X > Y) + P(X = Y) / 2``, averaged over tasks.
Every bootstrap takes a ``seed`` so that a report renders the same numbers each time.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

#: Bootstrap replications of the confidence intervals (rliable's examples use 2,000 for the
#: probability of improvement; its own default, 50,000, is slow for hundreds of cells).
DEFAULT_REPS = 2000
#: Coverage of every confidence interval.
CONFIDENCE = 0.95


def _rliable() -> tuple[Any, Any]:
    """rliable's ``library`` and ``metrics`` modules."""
    try:
        from rliable import library as rly
        from rliable import metrics
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError(
            'benchmark statistics need rliable: pip install "sail-sb3[stats]"'
        ) from exc
    return rly, metrics


def _column(x: Sequence[float] | np.ndarray) -> np.ndarray:
    """Scores of one task as rliable's ``(num_runs, 1)`` matrix."""
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.size == 0:
        raise ValueError("no scores")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"non-finite scores: {a}")
    return a[:, None]


def iqm(x: Sequence[float] | np.ndarray) -> float:
    """Interquartile mean of all scores in ``x`` (runs x tasks flattened): the mean of the
    middle 50 %, rliable's ``metrics.aggregate_iqm`` (= ``scipy.stats.trim_mean(x, 0.25)``)."""
    _, metrics = _rliable()
    return float(metrics.aggregate_iqm(np.asarray(x, dtype=float)))


@dataclasses.dataclass(frozen=True)
class Summary:
    """Scores of one cell over seeds.

    Attributes:
        n: number of runs.
        mean: mean.
        std: sample standard deviation (``ddof=1``; ``nan`` for one run).
        iqm: interquartile mean.
        mean_ci, iqm_ci: 95 % stratified-bootstrap confidence intervals ``(low, high)``.
    """

    n: int
    mean: float
    std: float
    iqm: float
    mean_ci: tuple[float, float]
    iqm_ci: tuple[float, float]


def _interval(
    scores: np.ndarray | list[np.ndarray],
    func: Callable[..., np.ndarray],
    reps: int,
    seed: int,
) -> tuple[float, tuple[float, float]]:
    """rliable's point estimate and percentile CI of ``func`` on one score set."""
    rly, _ = _rliable()
    # rliable's StratifiedBootstrap draws its indices from numpy's global RNG (np.random.choice)
    # and ignores random_state (which its independent-samples bootstrap uses): seed both, and
    # put the global state back afterwards
    state = np.random.get_state()  # noqa: NPY002 (rliable draws from the legacy global RNG)
    np.random.seed(seed)  # noqa: NPY002
    try:
        with warnings.catch_warnings():
            # arch >= 7 deprecates random_state, which rliable passes on (same draws)
            warnings.filterwarnings("ignore", "random_state is deprecated", FutureWarning)
            point, ci = rly.get_interval_estimates(
                {"x": scores},
                func,
                reps=reps,
                confidence_interval_size=CONFIDENCE,
                random_state=np.random.RandomState(seed),
            )
    finally:
        np.random.set_state(state)  # noqa: NPY002
    low, high = np.asarray(ci["x"], dtype=float).reshape(2, -1)[:, 0]
    return float(np.asarray(point["x"]).reshape(-1)[0]), (float(low), float(high))


def summarize(
    x: Sequence[float] | np.ndarray, *, reps: int = DEFAULT_REPS, seed: int = 0
) -> Summary:
    """Mean, std, IQM and their 95 % bootstrap CIs of one cell's scores over seeds."""
    _, metrics = _rliable()
    col = _column(x)
    mean, mean_ci = _interval(col, lambda s: np.array([metrics.aggregate_mean(s)]), reps, seed)
    center, iqm_ci = _interval(col, lambda s: np.array([metrics.aggregate_iqm(s)]), reps, seed)
    std = float(np.std(col, ddof=1)) if len(col) > 1 else float("nan")
    return Summary(len(col), mean, std, center, mean_ci, iqm_ci)


@dataclasses.dataclass(frozen=True)
class Improvement:
    """Probability that a run of X scores higher than a run of Y (ties count half).

    Attributes:
        p: the point estimate, averaged over tasks.
        ci: its 95 % stratified-bootstrap confidence interval ``(low, high)``.
        n_x, n_y: runs per task of X and Y.
    """

    p: float
    ci: tuple[float, float]
    n_x: int
    n_y: int


def _matrix(x: np.ndarray | Sequence[float]) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    return _column(a) if a.ndim <= 1 else a


def improvement(
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    *,
    reps: int = DEFAULT_REPS,
    seed: int = 0,
) -> Improvement:
    """Probability of improvement of X over Y (rliable), with its bootstrap CI.

    ``x`` and ``y`` are one task's scores (1-D) or ``(runs, tasks)`` matrices with the same
    tasks (columns); X's and Y's runs are resampled independently.
    """
    _, metrics = _rliable()
    mx, my = _matrix(x), _matrix(y)
    if mx.shape[1] != my.shape[1]:
        raise ValueError(f"X has {mx.shape[1]} tasks, Y {my.shape[1]}")
    p, ci = _interval(
        [mx, my], lambda a, b: np.array([metrics.probability_of_improvement(a, b)]), reps, seed
    )
    return Improvement(p, ci, mx.shape[0], my.shape[0])


def aligned(scores: Mapping[str, Mapping[int, float]]) -> tuple[list[int], np.ndarray]:
    """The seeds present in every task, and the ``(runs, tasks)`` matrix of their scores.

    ``scores`` maps a task to ``{seed: score}``; the tasks' order is the mapping's.
    """
    if not scores:
        return [], np.zeros((0, 0))
    common = sorted(set.intersection(*(set(s) for s in scores.values())))
    matrix = np.array([[scores[t][seed] for t in scores] for seed in common], dtype=float)
    return common, matrix.reshape(len(common), len(scores))


def aggregate(
    scores: Mapping[str, Mapping[int, float]], *, reps: int = DEFAULT_REPS, seed: int = 0
) -> Summary:
    """Mean and IQM over every (seed, task) score, with stratified-bootstrap CIs (seeds
    resampled within each task), on the seeds that every task has (see :func:`aligned`)."""
    _, metrics = _rliable()
    _, matrix = aligned(scores)
    if matrix.size == 0:
        raise ValueError("no seed is present in every task")
    mean, mean_ci = _interval(matrix, lambda s: np.array([metrics.aggregate_mean(s)]), reps, seed)
    center, iqm_ci = _interval(matrix, lambda s: np.array([metrics.aggregate_iqm(s)]), reps, seed)
    std = float(np.std(matrix, ddof=1)) if matrix.size > 1 else float("nan")
    return Summary(matrix.shape[0], mean, std, center, mean_ci, iqm_ci)
