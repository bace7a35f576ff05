"""Bounded buffers of the LfO loop: interaction transitions (I^s) and student trajectories (RB)."""

from __future__ import annotations

import collections
import dataclasses

import numpy as np


class TransitionBuffer:
    """Ring buffer of ``(s_t, a_t, s_t+1)`` transitions: the inverse model's data I^s.

    When full, the oldest transitions are overwritten.

    Transitions may carry sampling weights (SAIL's ``filter_weighting="soft"``): once any
    batch is added with ``weights``, :meth:`sample` draws transition ``i`` with probability
    ``w_i / sum(w)`` (a zero weight is never drawn), and transitions added without weights
    count with weight 1. A buffer that never received weights samples uniformly, with the same
    random draws as before weights existed.

    Args:
        capacity: maximum number of transitions kept.
        obs_shape: shape of one observation.
        act_shape: shape of one action (``()`` for ``Discrete``).
        act_dtype: dtype of the stored actions (the action space's).
        obs_dtype: dtype of the stored observations (``uint8`` for images, never a float copy
            of them; ``float32`` for vectors).
    """

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        act_shape: tuple[int, ...] = (),
        act_dtype: np.dtype | type = np.int64,
        obs_dtype: np.dtype | type = np.float32,
    ) -> None:
        if not isinstance(capacity, int) or capacity <= 0:
            raise ValueError(f"capacity must be a positive integer, got {capacity!r}")
        self.capacity = capacity
        self.obs = np.zeros((capacity, *obs_shape), dtype=obs_dtype)
        self.next_obs = np.zeros((capacity, *obs_shape), dtype=obs_dtype)
        self.acts = np.zeros((capacity, *act_shape), dtype=act_dtype)
        self._pos = 0
        self._size = 0
        #: Per-slot sampling weights, ``None`` until a batch is added with weights.
        self.weights: np.ndarray | None = None
        self._cdf: np.ndarray | None = None  # cumulative weights of the filled slots (cache)

    def __len__(self) -> int:
        return self._size

    @property
    def weighted(self) -> bool:
        """Whether the buffer holds sampling weights (and :meth:`sample` follows them)."""
        return self.weights is not None

    def add(
        self,
        obs: np.ndarray,
        acts: np.ndarray,
        next_obs: np.ndarray,
        weights: np.ndarray | None = None,
    ) -> None:
        """Append a batch of transitions.

        Args:
            obs: states ``s_t``, shape (N, *obs_shape).
            acts: actions ``a_t``, shape (N, *act_shape).
            next_obs: states ``s_t+1``, shape (N, *obs_shape).
            weights: optional non-negative, finite sampling weights, shape (N,); ``None``:
                weight 1 once the buffer is weighted (and no weights at all before).
        """
        n = len(obs)
        if n == 0:
            return
        if weights is not None:
            weights = np.asarray(weights, dtype=np.float64).reshape(-1)
            if len(weights) != n:
                raise ValueError(f"weights has {len(weights)} entries for {n} transitions")
            if not (np.isfinite(weights).all() and (weights >= 0).all()):
                raise ValueError("weights must be finite and non-negative")
            if self.weights is None:  # what was stored so far counts with weight 1
                self.weights = np.ones(self.capacity, dtype=np.float64)
        if n > self.capacity:  # only the newest fit
            obs, acts, next_obs = (
                obs[-self.capacity :],
                acts[-self.capacity :],
                next_obs[-self.capacity :],
            )
            if weights is not None:
                weights = weights[-self.capacity :]
            n = self.capacity
        idx = (self._pos + np.arange(n)) % self.capacity
        self.obs[idx], self.acts[idx], self.next_obs[idx] = obs, acts, next_obs
        if self.weights is not None:
            self.weights[idx] = 1.0 if weights is None else weights
            self._cdf = None
        self._pos = int((self._pos + n) % self.capacity)
        self._size = min(self._size + n, self.capacity)

    def state(self, prefix: str) -> dict[str, np.ndarray]:
        """The stored transitions, oldest first, as plain arrays (for checkpoints)."""
        idx = (self._pos - self._size + np.arange(self._size)) % self.capacity
        out = {
            f"{prefix}obs": self.obs[idx],
            f"{prefix}acts": self.acts[idx],
            f"{prefix}next_obs": self.next_obs[idx],
        }
        if self.weights is not None:
            out[f"{prefix}weights"] = self.weights[idx]
        return out

    def restore(self, arrays: dict[str, np.ndarray], prefix: str) -> None:
        """Replace the content with :meth:`state`'s arrays (weights too, when saved)."""
        self._pos = self._size = 0
        self.weights = self._cdf = None
        self.add(
            arrays[f"{prefix}obs"],
            arrays[f"{prefix}acts"],
            arrays[f"{prefix}next_obs"],
            weights=arrays.get(f"{prefix}weights"),
        )

    def sample(self, batch_size: int, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
        """Sample ``batch_size`` transitions with replacement: uniformly, or in proportion to
        their weights once the buffer is weighted (zero-weight transitions are never drawn).

        Raises:
            ValueError: the buffer is weighted and every stored weight is zero.
        """
        if self.weights is None:
            idx = rng.integers(self._size, size=batch_size)
        else:
            if self._cdf is None:  # the filled slots are always 0 .. size-1
                self._cdf = np.cumsum(self.weights[: self._size])
            total = float(self._cdf[-1]) if self._size else 0.0
            if not total > 0:
                raise ValueError("every transition of the buffer has sampling weight 0")
            u = rng.random(batch_size) * total
            idx = np.minimum(np.searchsorted(self._cdf, u, side="right"), self._size - 1)
        return self.obs[idx], self.acts[idx], self.next_obs[idx]


@dataclasses.dataclass(frozen=True)
class StudentTrajectory:
    """One complete student episode.

    Attributes:
        obs: observations ``s_0 .. s_T``, shape (T+1, *obs_shape).
        acts: actions taken (env units), shape (T, *act_shape).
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

    def state(self, prefix: str) -> dict[str, np.ndarray]:
        """The stored trajectories as plain concatenated arrays (for checkpoints)."""
        trajs = list(self._trajs)
        if not trajs:
            return {}
        return {
            f"{prefix}obs": np.concatenate([t.obs for t in trajs]),
            f"{prefix}acts": np.concatenate([t.acts for t in trajs]),
            f"{prefix}lengths": np.array([len(t) for t in trajs], dtype=np.int64),
            f"{prefix}returns": np.array([t.episode_return for t in trajs], dtype=np.float64),
            f"{prefix}terminated": np.array([t.terminated for t in trajs], dtype=bool),
        }

    def restore(self, arrays: dict[str, np.ndarray], prefix: str) -> None:
        """Replace the content with :meth:`state`'s arrays."""
        self._trajs.clear()
        self._n_transitions = 0
        if f"{prefix}lengths" not in arrays:
            return
        o = a = 0
        for n, ret, term in zip(
            arrays[f"{prefix}lengths"],
            arrays[f"{prefix}returns"],
            arrays[f"{prefix}terminated"],
            strict=True,
        ):
            self.add(
                StudentTrajectory(
                    obs=arrays[f"{prefix}obs"][o : o + n + 1],
                    acts=arrays[f"{prefix}acts"][a : a + n],
                    episode_return=float(ret),
                    terminated=bool(term),
                )
            )
            o, a = o + n + 1, a + n

    def sample(self, n: int, rng: np.random.Generator) -> list[StudentTrajectory]:
        """``n`` trajectories drawn uniformly (with replacement)."""
        idx = rng.integers(len(self._trajs), size=n)
        return [self._trajs[i] for i in idx]
