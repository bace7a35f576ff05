"""``MovingDot-v0``: steer a dot onto a target on a small grayscale image.

The smallest image task with a known optimal policy, for tests and the "Learning from video"
tutorial: a ``grid x grid`` board of ``cell``-pixel cells (default 5 x 5 of 8 px: a 40 x 40
frame; SB3's ``NatureCNN`` needs at least 36 x 36), the target drawn at intensity 128 and the dot
at 255 on black, as a channel-last ``uint8`` frame ``(H, W, 1)``; the target sits in the
centre cell unless ``random_target``. Each action moves the dot one
cell (``Discrete(5)``: stay, up, down, left, right; ``continuous=True``: a ``Box(-1, 1, (2,))``
move of up to one cell per axis, rounded to whole cells), so every action's effect is visible
between two consecutive frames, as an inverse dynamics model needs. The reward is -1 per step;
reaching the target ends the episode (terminated); :func:`moving_dot_controller` is the
optimal teacher, and it reads only the pixels.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

#: Discrete actions: (row, column) moves.
MOVES = np.array([[0, 0], [-1, 0], [1, 0], [0, -1], [0, 1]], dtype=np.int64)
DOT, TARGET = 255, 128


class MovingDotEnv(gym.Env):
    """A dot to steer onto a target, observed as a ``uint8`` frame.

    Args:
        grid: cells per side.
        cell: pixels per cell side.
        continuous: ``Box(-1, 1, (2,))`` actions (row and column move, rounded) instead of
            ``Discrete(5)``.
        random_target: draw the target's cell at every reset (``False``: the centre cell, so
            the task is a map from the dot's position to a move).
        render_mode: ``"rgb_array"`` (the frame as RGB) or ``None``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        grid: int = 5,
        cell: int = 8,
        continuous: bool = False,
        random_target: bool = False,
        render_mode: str | None = None,
    ) -> None:
        if not isinstance(grid, int) or grid < 2:
            raise ValueError(f"grid must be an integer >= 2, got {grid!r}")
        if not isinstance(cell, int) or cell < 1:
            raise ValueError(f"cell must be a positive integer, got {cell!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.grid, self.cell, self.continuous = grid, cell, bool(continuous)
        self.random_target = bool(random_target)
        self.render_mode = render_mode
        size = grid * cell
        self._shape = (size, size, 1)
        self.observation_space = gym.spaces.Box(0, 255, (size, size, 1), dtype=np.uint8)
        self.action_space: gym.spaces.Space = (
            gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
            if self.continuous
            else gym.spaces.Discrete(len(MOVES))
        )
        self._dot = np.zeros(2, dtype=np.int64)
        self._target = np.zeros(2, dtype=np.int64)

    def _frame(self) -> np.ndarray:
        frame = np.zeros(self._shape, dtype=np.uint8)
        for pos, value in ((self._target, TARGET), (self._dot, DOT)):
            r, c = pos * self.cell
            frame[r : r + self.cell, c : c + self.cell, 0] = value
        return frame

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if self.random_target:
            self._target = self.np_random.integers(self.grid, size=2)
        else:
            self._target = np.full(2, self.grid // 2, dtype=np.int64)
        while True:
            self._dot = self.np_random.integers(self.grid, size=2)
            if not np.array_equal(self._dot, self._target):
                break
        return self._frame(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.continuous:
            move = np.clip(np.rint(np.asarray(action, dtype=np.float64).reshape(2)), -1, 1)
        else:
            move = MOVES[int(action)]
        self._dot = np.clip(self._dot + move.astype(np.int64), 0, self.grid - 1)
        terminated = bool(np.array_equal(self._dot, self._target))
        return self._frame(), -1.0, terminated, False, {}

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        return np.repeat(self._frame(), 3, axis=-1)


def _positions(frame: np.ndarray, cell: int) -> tuple[np.ndarray, np.ndarray | None]:
    """(dot, target) cells read from one frame (any of (H, W), (H, W, C), (C, H, W)); the
    target is ``None`` when the dot covers it."""
    img = np.asarray(frame)
    if img.ndim == 3:
        img = img[..., -1] if img.shape[-1] <= 4 else img[-1]  # newest channel
    dot = np.argwhere(img == DOT)
    target = np.argwhere(img == TARGET)
    if len(dot) == 0:
        raise ValueError("no dot (value 255) in the frame: not a MovingDot observation")
    return dot.min(axis=0) // cell, (target.min(axis=0) // cell if len(target) else None)


def moving_dot_controller(obs: np.ndarray, cell: int = 8, continuous: bool = False) -> Any:
    """The optimal MovingDot action for one frame: move along the row axis first, then the
    column axis, towards the target. Reads only the pixels.

    Args:
        obs: one observation frame.
        cell: the env's pixels per cell.
        continuous: return a ``Box`` action ``[d_row, d_col]`` instead of a ``Discrete`` one.
    """
    dot, target = _positions(obs, cell)
    delta = np.zeros(2, dtype=np.int64) if target is None else np.sign(target - dot)
    if delta[0] != 0:
        delta[1] = 0
    if continuous:
        return delta.astype(np.float32)
    return int(np.flatnonzero((MOVES == delta).all(axis=1))[0])
