"""Small real environments for fast tests."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class WalkEnv(gym.Env):
    """A 1-D walk: actions 0/1/2 move the agent by -1/0/+1; reaching x=10 ends the episode.

    The teacher walks right; its state-only demonstrations reveal its action (x_t+1 - x_t), so
    an LfO learner has everything it needs: the LfO analogue of SB3's identity envs.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, max_steps: int = 30) -> None:
        self.observation_space = spaces.Box(-20.0, 20.0, shape=(1,), dtype=np.float32)
        self.action_space = spaces.Discrete(3)
        self.max_steps = max_steps
        self._x = 0.0
        self._t = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._x = float(self.np_random.integers(-5, 5))
        self._t = 0
        return np.array([self._x], dtype=np.float32), {}

    def step(self, action):
        self._x = float(np.clip(self._x + int(action) - 1, -20, 20))
        self._t += 1
        terminated = self._x >= 10
        truncated = self._t >= self.max_steps
        reward = 1.0 if terminated else -0.1
        return np.array([self._x], dtype=np.float32), reward, terminated, truncated, {}


def walk_teacher(obs: np.ndarray) -> np.ndarray:
    """Always step right."""
    return np.full(len(obs), 2, dtype=np.int64)


class BoxWalkEnv(gym.Env):
    """A 2-D walk with continuous actions: ``x += 0.5 * a``, the teacher steers ``x`` to 0.

    The action bounds are asymmetric (``[-1, 1] x [-3, 1]``), so a learner that ignores the
    rescaling to the bounds shows it. The state change reveals the action exactly, so an LfO
    learner has everything it needs: the continuous counterpart of :class:`WalkEnv`. Reward
    ``-|x|_1`` per step; every episode lasts ``max_steps``.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, max_steps: int = 20) -> None:
        self.observation_space = spaces.Box(-10.0, 10.0, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Box(
            low=np.array([-1.0, -3.0], dtype=np.float32),
            high=np.array([1.0, 1.0], dtype=np.float32),
            dtype=np.float32,
        )
        self.max_steps = max_steps
        self._x = np.zeros(2, dtype=np.float32)
        self._t = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._x = self.np_random.uniform(-4.0, 4.0, size=2).astype(np.float32)
        self._t = 0
        return self._x.copy(), {}

    def step(self, action):
        action = np.asarray(action, dtype=np.float32)
        assert self.action_space.contains(action), f"action {action} outside the space"
        self._x = np.clip(self._x + 0.5 * action, -10.0, 10.0).astype(np.float32)
        self._t += 1
        reward = -float(np.abs(self._x).sum())
        return self._x.copy(), reward, False, self._t >= self.max_steps, {}


def box_walk_teacher(obs: np.ndarray) -> np.ndarray:
    """Steer towards the origin: ``a = clip(-x, low, high)``."""
    return np.clip(-np.asarray(obs), [-1.0, -3.0], [1.0, 1.0]).astype(np.float32)


class OffsetWalkEnv(WalkEnv):
    """:class:`WalkEnv` with actions ``Discrete(3, start=-1)``: the action is the move itself.

    The env refuses any action outside its space, so a learner that ignores ``start`` fails.
    """

    def __init__(self, max_steps: int = 30) -> None:
        super().__init__(max_steps)
        self.action_space = spaces.Discrete(3, start=-1)

    def step(self, action):
        assert self.action_space.contains(int(action)), f"action {action} outside the space"
        return super().step(int(action) + 1)


def offset_walk_teacher(obs: np.ndarray) -> np.ndarray:
    """Always step right (action +1)."""
    return np.ones(len(obs), dtype=np.int64)
