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
