"""Bounded buffers of the LfO loop: interaction transitions (I^s) and student trajectories (RB)."""

from __future__ import annotations

import collections
import dataclasses

import numpy as np


class TransitionBuffer:
    """Ring buffer of ``(s_t, a_t, s_t+1)`` transitions: the inverse model's data I^s.

    When full, the oldest transitions are overwritten.

    Args:
        capacity: maximum number of transitions kept.
        obs_shape: shape of one observation.
    """

    def __init__(self, capacity: int, obs_shape: tuple[int, ...]) -> None:
        if not isinstance(capacity, int) or capacity <= 0:
            raise ValueError(f"capacity must be a positive integer, got {capacity!r}")
        self.capacity = capacity
        self.obs = np.zeros((capacity, *obs_shape), dtype=np.float32)
        self.next_obs = np.zeros((capacity, *obs_shape), dtype=np.float32)
        self.acts = np.zeros(capacity, dtype=np.int64)
        self._pos = 0
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def add(self, obs: np.ndarray, acts: np.ndarray, next_obs: np.ndarray) -> None:
        """Append a batch of transitions."""
        n = len(obs)
        if n == 0:
            return
        if n > self.capacity:  # only the newest fit
            obs, acts, next_obs = (
                obs[-self.capacity :],
                acts[-self.capacity :],
                next_obs[-self.capacity :],
            )
            n = self.capacity
        idx = (self._pos + np.arange(n)) % self.capacity
        self.obs[idx], self.acts[idx], self.next_obs[idx] = obs, acts, next_obs
        self._pos = int((self._pos + n) % self.capacity)
        self._size = min(self._size + n, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
        """Uniformly sample ``batch_size`` transitions (with replacement)."""
        idx = rng.integers(self._size, size=batch_size)
        return self.obs[idx], self.acts[idx], self.next_obs[idx]


@dataclasses.dataclass(frozen=True)
class StudentTrajectory:
    """One complete student episode.

    Attributes:
        obs: observations ``s_0 .. s_T``, shape (T+1, *obs_shape).
        acts: actions taken, shape (T,).
        episode_return: undiscounted return.
        terminated: the episode ended in a terminal state (``False``: truncated).
    """

    obs: np.ndarray
    acts: np.ndarray
    episode_return: float
    terminated: bool = False

    def __len__(self) -> int:
        return len(self.acts)


class TrajectoryBuffer:
    """FIFO replay buffer RB of complete student trajectories, bounded in transitions.

    It persists across iterations; when adding would exceed ``capacity`` transitions, the
    oldest trajectories are dropped.

    Args:
        capacity: maximum number of transitions kept over all trajectories.
    """

    def __init__(self, capacity: int) -> None:
        if not isinstance(capacity, int) or capacity <= 0:
            raise ValueError(f"capacity must be a positive integer, got {capacity!r}")
        self.capacity = capacity
        self._trajs: collections.deque[StudentTrajectory] = collections.deque()
        self._n_transitions = 0

    def __len__(self) -> int:
        return len(self._trajs)

    @property
    def n_transitions(self) -> int:
        """Transitions currently stored."""
        return self._n_transitions

    def add(self, traj: StudentTrajectory) -> None:
        """Store a trajectory, dropping the oldest ones beyond capacity."""
        self._trajs.append(traj)
        self._n_transitions += len(traj)
        while self._n_transitions > self.capacity and len(self._trajs) > 1:
            self._n_transitions -= len(self._trajs.popleft())

    def sample(self, n: int, rng: np.random.Generator) -> list[StudentTrajectory]:
        """``n`` trajectories drawn uniformly (with replacement)."""
        idx = rng.integers(len(self._trajs), size=n)
        return [self._trajs[i] for i in idx]
