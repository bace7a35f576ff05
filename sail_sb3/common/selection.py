"""Choosing which of the loop's policies to keep, from observations alone.

The LfO loop (:mod:`sail_sb3.common.lfo`) clones a new pi at every iteration, and on some
environments pi's quality swings from one iteration to the next by more than it improves
(InvertedPendulum, LunarLanderContinuous, HalfCheetah: ``benchmarks/README.md``), so the final
iterate is a lottery. ``policy_selection="energy"`` keeps instead the iterate whose own rollout
states are closest to the teacher's, in the **energy distance** (Szekely and Rizzo, 2013)
between the two samples of states. It reads no reward and no action: only what an LfO
learner has, the teacher's states and its own.

Pooled states do not show how long an episode lasted: a pi that crashes early visits only
states near the start, which every teacher trajectory also visits. ``"energy_time"`` compares
instead samples of ``(state, t)``, each state with its time step in its episode (the
time-indexed state occupancy a finite-horizon imitator should match), so an episode that ends
early leaves a mismatch in ``t``. States after the teacher's longest trajectory are left out:
the demonstrations say nothing of them (LunarLanderContinuous: good iterates' sampled
rollouts run on to the time limit, where the teacher's episodes end at rest after ~190 steps).

The energy distance of samples ``X`` and ``Y`` is ``2 E|X - Y| - E|X - X'| - E|Y - Y'|``
(Euclidean norms, independent copies): zero for identical distributions, positive otherwise,
with no bandwidth to choose. States are standardised first, by a fixed per-dimension scale
taken once per ``learn`` from the teacher's states and I^s (the random phase's states among
them), so scores of different iterations compare; the time step by the teacher's time steps'
mean and spread, and weighted by ``time_weight`` (the default, ``sqrt(d)`` for ``d`` state
dimensions, gives time as much weight in a distance as the ``d`` state dimensions together).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch as th

#: The values of the LfO loop's ``policy_selection``.
POLICY_SELECTIONS = ("last", "energy", "energy_time")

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
        teacher_times: each teacher state's time step in its episode, shape ``(n,)``; given,
            every score compares ``(state, t)`` samples and needs the times of the scored
            states. ``None``: states alone.
        time_weight: the standardised time step's weight; ``None``: ``sqrt(d)``.

    Raises:
        ValueError: ``teacher_times`` of another length than ``teacher_states``, negative, or a
            ``time_weight`` that is not positive.
    """

    def __init__(
        self,
        teacher_states: np.ndarray,
        reference_states: np.ndarray,
        teacher_times: np.ndarray | None = None,
        time_weight: float | None = None,
    ) -> None:
        teacher = np.asarray(teacher_states, dtype=np.float64).reshape(len(teacher_states), -1)
        pooled = np.concatenate(
            [teacher, np.asarray(reference_states, dtype=np.float64).reshape(-1, teacher.shape[1])]
        )
        self._mean = pooled.mean(0)
        self._scale = np.maximum(pooled.std(0), 1e-8)
        self._time: tuple[float, float, float] | None = None
        self._horizon = np.inf
        if teacher_times is not None:
            times = np.asarray(teacher_times, dtype=np.float64)
            if times.shape != (len(teacher),) or (times < 0).any():
                raise ValueError(
                    f"teacher_times must hold one non-negative time step per teacher state "
                    f"({len(teacher)}), got shape {times.shape}"
                )
            weight = np.sqrt(teacher.shape[1]) if time_weight is None else float(time_weight)
            if not weight > 0:
                raise ValueError(f"time_weight must be positive, got {time_weight!r}")
            self._time = (float(times.mean()), max(float(times.std()), 1.0), weight)
            self._horizon = float(times.max())
        self._teacher = _thin(self._features(teacher, teacher_times))
        self.best_score = float("inf")
        self.best_iteration: int | None = None
        self._best_state: dict[str, Any] | None = None

    @property
    def uses_time(self) -> bool:
        """Whether scores compare ``(state, t)`` samples (``teacher_times`` were given)."""
        return self._time is not None

    def _features(self, states: np.ndarray, times: np.ndarray | None) -> np.ndarray:
        x = np.asarray(states, dtype=np.float64).reshape(len(states), -1) - self._mean
        x = x / self._scale
        if self._time is None:
            return x
        if times is None or np.shape(times) != (len(x),):
            raise ValueError(
                f"this selector compares (state, t): need one time step per state ({len(x)}), "
                f"got {None if times is None else np.shape(times)}"
            )
        mean, spread, weight = self._time
        t = (np.asarray(times, dtype=np.float64) - mean) / spread * weight
        return np.concatenate([x, t[:, None]], axis=1)

    def score(self, states: np.ndarray, times: np.ndarray | None = None) -> float:
        """Energy distance of ``states`` (shape ``(n, d)``; with ``times``, shape ``(n,)``, when
        the selector uses time) to the teacher's, standardised.

        With time, states after the teacher's longest trajectory are left out; ``inf`` if none
        is left.
        """
        x = self._features(states, times)
        if self._time is not None:
            x = x[np.asarray(times) <= self._horizon]
            if len(x) == 0:
                return float("inf")
        return energy_distance(x, self._teacher)

    def offer(
        self,
        policy: th.nn.Module,
        iteration: int,
        states: np.ndarray,
        times: np.ndarray | None = None,
    ) -> float:
        """Score the states ``policy`` visited; keep a copy of its weights if it is the best.

        Returns:
            The score. A tie keeps the earlier policy.
        """
        value = self.score(states, times)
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
