"""Choosing which of the loop's policies to keep, from observations alone.

The LfO loop (:mod:`sail_sb3.common.lfo`) clones a new pi at every iteration, and on some
environments pi's quality swings from one iteration to the next by more than it improves
(InvertedPendulum, LunarLanderContinuous, HalfCheetah: ``benchmarks/README.md``), so the final
iterate is a lottery. ``policy_selection="energy"`` keeps instead the iterate whose own rollout
states are closest to the teacher's, in the **energy distance** (Szekely and Rizzo, 2013)
between the two samples of states. It reads no reward and no action: only what an LfO
learner has, the teacher's states and its own.

The energy distance of samples ``X`` and ``Y`` is ``2 E|X - Y| - E|X - X'| - E|Y - Y'|``
(Euclidean norms, independent copies): zero for identical distributions, positive otherwise,
with no bandwidth to choose. States are standardised first, by a fixed per-dimension scale
taken once per ``learn`` from the teacher's states and I^s (the random phase's states among
them), so scores of different iterations compare.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch as th

#: At most this many states of each sample enter a distance (an even stride through the
#: sample: deterministic, no random draw).
MAX_POINTS = 1000


def _thin(x: np.ndarray, n: int = MAX_POINTS) -> np.ndarray:
    if len(x) <= n:
        return x
    return x[np.linspace(0, len(x) - 1, n).round().astype(np.int64)]


def _mean_pairwise(a: np.ndarray, b: np.ndarray) -> float:
    sq = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    return float(np.sqrt(np.maximum(sq, 0.0)).mean())


def energy_distance(x: np.ndarray, y: np.ndarray) -> float:
    """The (V-statistic) energy distance between two samples of vectors.

    Args:
        x: shape ``(n, d)``.
        y: shape ``(m, d)``.

    Returns:
        ``2 E|x - y| - E|x - x'| - E|y - y'|``, at least 0; each sample thinned to
        :data:`MAX_POINTS` rows by an even stride.

    Raises:
        ValueError: a sample is empty, not 2-D, or the widths differ.
    """
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != y.shape[1]:
        raise ValueError(f"need two (n, d) samples of the same width, got {x.shape}, {y.shape}")
    if len(x) == 0 or len(y) == 0:
        raise ValueError("energy distance of an empty sample")
    x, y = _thin(x), _thin(y)
    value = 2.0 * _mean_pairwise(x, y) - _mean_pairwise(x, x) - _mean_pairwise(y, y)
    return max(value, 0.0)


class PolicySelector:
    """Keeps the policy whose rollout states score the lowest energy distance to the teacher's.

    Args:
        teacher_states: the teacher's states, shape ``(n, d)``.
        reference_states: states that set the scale with the teacher's (e.g. I^s's); may be
            empty.
    """

    def __init__(self, teacher_states: np.ndarray, reference_states: np.ndarray) -> None:
        teacher = np.asarray(teacher_states, dtype=np.float64).reshape(len(teacher_states), -1)
        pooled = np.concatenate(
            [teacher, np.asarray(reference_states, dtype=np.float64).reshape(-1, teacher.shape[1])]
        )
        self._mean = pooled.mean(0)
        self._scale = np.maximum(pooled.std(0), 1e-8)
        self._teacher = _thin(self._standardise(teacher))
        self.best_score = float("inf")
        self.best_iteration: int | None = None
        self._best_state: dict[str, Any] | None = None

    def _standardise(self, x: np.ndarray) -> np.ndarray:
        return (x - self._mean) / self._scale

    def score(self, states: np.ndarray) -> float:
        """Energy distance of ``states`` (shape ``(n, d)``) to the teacher's, standardised."""
        states = np.asarray(states, dtype=np.float64).reshape(len(states), -1)
        return energy_distance(self._standardise(states), self._teacher)

    def offer(self, policy: th.nn.Module, iteration: int, states: np.ndarray) -> float:
        """Score the states ``policy`` visited; keep a copy of its weights if it is the best.

        Returns:
            The score. A tie keeps the earlier policy.
        """
        value = self.score(states)
        if value < self.best_score:
            self.best_score, self.best_iteration = value, iteration
            self._best_state = copy.deepcopy(policy.state_dict())
        return value

    def restore(self, policy: th.nn.Module) -> bool:
        """Load the best policy's weights into ``policy``; ``False`` if none was offered."""
        if self._best_state is None:
            return False
        policy.load_state_dict(self._best_state)
        return True
