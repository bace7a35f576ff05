"""Pixel MiniGrid tasks and their scripted shortest-path teacher (``minigrid`` extra).

Two gymnasium ids are registered by :mod:`sail_sb3.envs` (so after ``import sail_sb3``):

* ``PixelMiniGrid-Empty-6x6-v0`` (:func:`make_pixel_minigrid_empty`): MiniGrid's
  ``MiniGrid-Empty-Random-6x6-v0`` (random start cell and direction, goal in the bottom-right
  corner) with the actions ``left, right, forward`` (``Discrete(3)``); 48 x 48 x 3 frames at the
  default ``tile_size=8``.
* ``PixelMiniGrid-DoorKey-5x5-v0`` (:func:`make_pixel_minigrid_doorkey`): MiniGrid's
  ``MiniGrid-DoorKey-5x5-v0`` (pick up the key, open the locked door, reach the goal) with the
  actions ``left, right, forward, pickup, toggle`` (``Discrete(5)``, MiniGrid ids
  ``0, 1, 2, 3, 5``); 40 x 40 x 3 frames at ``tile_size=8``.

**Observations** are MiniGrid's fully observed RGB rendering of the grid
(:class:`minigrid.wrappers.RGBImgObsWrapper` then :class:`minigrid.wrappers.ImgObsWrapper`), a
``Box(0, 255, (height * tile_size, width * tile_size, 3), uint8)``, channel-last, and nothing
else (no direction, no mission), so a CNN policy learns from pixels only. What the frame shows:

* the agent's **direction**: the agent is a red triangle pointing where it faces, so ``left`` /
  ``right`` change the frame (the triangle turns);
* the **door**: drawn closed with a lock slot while locked and open (an outline in the wall) once
  toggled, so ``toggle`` opening the door changes the frame;
* the **carried object**: MiniGrid's full render does *not* draw it (the key only vanishes from
  the floor when picked up). With ``show_carried=True`` (the default) the carried object is
  drawn in place of the top-left corner tile (always a wall in these tasks), so the frame shows
  *what* is carried, not only that the key left the floor. Without ``drop`` in the action set
  a vanished key is always the carried one, so the state can be read from the frame either
  way; the cue makes it explicit for an inverse dynamics model.

MiniGrid's field-of-view highlight (a lighter band over the cells the agent's partial view
would cover) is off by default (``highlight=False``): the frame is then a function of the
cells' contents, the agent's cell and its direction only. A ``forward`` into a wall or a closed
door, a ``pickup`` with no key in front and a ``toggle`` with no door in front leave the state,
hence the frame, unchanged (they are no-ops in MiniGrid too).

**Rewards and episode ends** are MiniGrid's own: ``1 - 0.9 * step_count / max_steps`` on
reaching the goal, else 0; truncation after ``max_steps`` (144 for Empty-6x6, 250 for
DoorKey-5x5).

**Teacher**: :func:`minigrid_teacher` returns a :class:`MiniGridTeacher`, a privileged scripted
expert: it ignores the pixels and reads the env's state (``agent_pos``, ``agent_dir``, ``grid``,
``carrying``) and plays a shortest path, found by a breadth-first search over (cell, direction,
carried key, door states) with the restricted actions (on DoorKey: to the key, ``pickup``, to
the door, ``toggle``, to the goal, all in the fewest steps overall). Being privileged, it must
be bound to the envs it acts in (a ``gym.Env``, a list of them or an SB3 ``DummyVecEnv``), so it
cannot be handed to :func:`sail_sb3.evaluation.evaluate`, which builds its own envs; use
:func:`rollout_stats` or SB3's ``evaluate_policy`` on the bound ``DummyVecEnv`` instead.

Measured over 100 episodes (``reset(seed=s)`` for ``s = 0..99``), with
``python -m sail_sb3.envs.minigrid --episodes 100`` (identical on gymnasium 0.29.1 and 1.4.0,
minigrid 2.5.0; the random policy draws uniform actions of the restricted set, from
``numpy.random.default_rng(s)`` in episode ``s``)::

    env                           policy   success  mean return  mean length
    PixelMiniGrid-Empty-6x6-v0    teacher  1.00     0.9727       4.36
    PixelMiniGrid-Empty-6x6-v0    random   0.72     0.4779       79.05
    PixelMiniGrid-DoorKey-5x5-v0  teacher  1.00     0.9648       9.77
    PixelMiniGrid-DoorKey-5x5-v0  random   0.24     0.0974       229.60

The teacher is optimal: on each of these 200 episodes its length equals that of a shortest
successful action sequence found by a breadth-first search over deep copies of the real MiniGrid
env (``tests/test_minigrid.py`` checks a few seeds the same way). For
``P = (R - R_random) / (R_teacher - R_random)``: ``R_random = 0.4779``, ``R_teacher = 0.9727``
on Empty-6x6 and ``R_random = 0.0974``, ``R_teacher = 0.9648`` on DoorKey-5x5.

Import ``minigrid`` lazily: this module imports without it; the factories and the teacher raise
an :class:`ImportError` naming ``pip install "sail-sb3[minigrid]"``.
"""

from __future__ import annotations

import argparse
import importlib
import os
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

__all__ = [
    "DOORKEY_ACTIONS",
    "EMPTY_ACTIONS",
    "MINIGRID_ACTION_IDS",
    "MiniGridTeacher",
    "PixelMiniGrid",
    "RolloutStats",
    "make_pixel_minigrid",
    "make_pixel_minigrid_doorkey",
    "make_pixel_minigrid_empty",
    "minigrid_teacher",
    "rollout_stats",
]

#: MiniGrid's action ids (``minigrid.core.actions.Actions``), by name.
MINIGRID_ACTION_IDS: dict[str, int] = {
    "left": 0,
    "right": 1,
    "forward": 2,
    "pickup": 3,
    "drop": 4,
    "toggle": 5,
    "done": 6,
}

#: Actions of ``PixelMiniGrid-Empty-6x6-v0``: index ``i`` of ``Discrete(3)`` is this name.
EMPTY_ACTIONS: tuple[str, ...] = ("left", "right", "forward")

#: Actions of ``PixelMiniGrid-DoorKey-5x5-v0``: index ``i`` of ``Discrete(5)`` is this name.
DOORKEY_ACTIONS: tuple[str, ...] = ("left", "right", "forward", "pickup", "toggle")

#: MiniGrid's ``DIR_TO_VEC``: direction 0 faces +x (east), 1 +y (south), 2 -x, 3 -y.
_DIR_TO_VEC: tuple[tuple[int, int], ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))

#: The actions the teacher's planner models (any other one of the set is never chosen).
_PLANNED_ACTIONS = frozenset({"left", "right", "forward", "pickup", "toggle"})

_INSTALL_HINT = 'pip install "sail-sb3[minigrid]"'


def _import_minigrid() -> Any:
    """Import ``minigrid`` (registering its envs) or raise an ImportError with the install hint."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")  # minigrid imports pygame
    try:
        import minigrid
        import minigrid.wrappers  # noqa: F401
    except ImportError as err:
        raise ImportError(
            f"the pixel MiniGrid envs need the optional 'minigrid' package: {_INSTALL_HINT}"
        ) from err
    return minigrid


# --------------------------------------------------------------------------------------------
# Environments
# --------------------------------------------------------------------------------------------


def _check_tile_size(tile_size: Any) -> int:
    """``tile_size`` as an int, or a TypeError / ValueError if it is not a positive integer."""
    if isinstance(tile_size, bool) or not isinstance(tile_size, (int, np.integer)):
        raise TypeError(f"tile_size must be a positive integer, got {tile_size!r}")
    if int(tile_size) < 1:
        raise ValueError(f"tile_size must be a positive integer, got {tile_size!r}")
    return int(tile_size)


def _action_index(action: Any, n: int) -> int:
    """The integer index of ``action`` in ``Discrete(n)``, or a ValueError saying why not."""
    arr = np.asarray(action)
    if arr.size != 1:
        raise ValueError(f"expected one action of Discrete({n}), got an array of shape {arr.shape}")
    value = arr.reshape(()).item()
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected an integer action of Discrete({n}), got {action!r}")
    if isinstance(value, float) and not value.is_integer():
        raise ValueError(f"expected an integer action of Discrete({n}), got {action!r}")
    index = int(value)
    if not 0 <= index < n:
        raise ValueError(f"action {index} is outside Discrete({n}) (valid: 0..{n - 1})")
    return index


class PixelMiniGrid(gym.Wrapper[np.ndarray, np.int64, np.ndarray, Any]):
    """A MiniGrid env seen as RGB frames only, with a restricted ``Discrete`` action set.

    Wraps a MiniGrid env whose observations are already the fully observed RGB frame
    (``ImgObsWrapper(RGBImgObsWrapper(env, tile_size))``, as :func:`make_pixel_minigrid` builds
    it). Actions ``0..k-1`` map to the MiniGrid actions named in ``actions``; with
    ``show_carried`` the carried object is drawn in place of the top-left corner tile (see the
    module docstring). Rewards, termination and truncation are MiniGrid's.

    Args:
        env: the MiniGrid env returning ``(H, W, 3)`` uint8 frames.
        actions: names of the MiniGrid actions (keys of :data:`MINIGRID_ACTION_IDS`) that
            actions ``0, 1, ...`` stand for; distinct and non-empty.
        tile_size: pixels per grid cell of the frames (the ``RGBImgObsWrapper``'s).
        show_carried: draw the carried object in the top-left corner tile.

    Attributes:
        action_names: ``actions`` as a tuple.
        minigrid_actions: the MiniGrid action id of each action index.
        tile_size: pixels per grid cell.
        show_carried: whether the carried object is drawn.

    Raises:
        ValueError: on an empty, repeated or unknown action name, or frames whose shape does
            not match the grid and ``tile_size``.
    """

    def __init__(
        self,
        env: gym.Env[np.ndarray, Any],
        actions: Sequence[str],
        *,
        tile_size: int = 8,
        show_carried: bool = True,
    ) -> None:
        super().__init__(env)
        names = tuple(actions)
        if not names:
            raise ValueError("actions must name at least one MiniGrid action")
        unknown = [a for a in names if a not in MINIGRID_ACTION_IDS]
        if unknown:
            raise ValueError(
                f"unknown MiniGrid action(s) {unknown}; valid: {list(MINIGRID_ACTION_IDS)}"
            )
        if len(set(names)) != len(names):
            raise ValueError(f"actions must be distinct, got {list(names)}")
        self.tile_size = _check_tile_size(tile_size)
        self.show_carried = bool(show_carried)
        self.action_names = names
        self.minigrid_actions = tuple(MINIGRID_ACTION_IDS[a] for a in names)
        base: Any = self.env.unwrapped
        shape = (int(base.height) * self.tile_size, int(base.width) * self.tile_size, 3)
        inner = getattr(self.env.observation_space, "shape", None)
        if inner is not None and tuple(inner) != shape:
            raise ValueError(
                f"the wrapped env's frames have shape {tuple(inner)}, expected {shape} for a "
                f"{base.width}x{base.height} grid at tile_size={self.tile_size}"
            )
        self.observation_space = gym.spaces.Box(0, 255, shape, np.uint8)
        self.action_space = gym.spaces.Discrete(len(names))

    def _frame(self, obs: np.ndarray) -> np.ndarray:
        """The uint8 frame ``obs``, with the carried object drawn in the corner if enabled."""
        frame = np.ascontiguousarray(obs, dtype=np.uint8)
        base: Any = self.env.unwrapped
        carrying = getattr(base, "carrying", None)
        if self.show_carried and carrying is not None:
            ts = self.tile_size
            frame = frame.copy()
            frame[:ts, :ts] = base.grid.render_tile(carrying, tile_size=ts)
        return frame

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the MiniGrid env (``seed`` fixes the layout and the start).

        Args:
            seed: seed of MiniGrid's random layout / start; ``None`` continues the env's RNG.
            options: passed to MiniGrid's ``reset``.

        Returns:
            ``(frame, info)``.
        """
        obs, info = self.env.reset(seed=seed, options=options)
        return self._frame(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Take restricted action ``action`` (an index of ``Discrete(k)``).

        Args:
            action: an integer (Python, numpy, or a one-element array) in ``0..k-1``.

        Returns:
            ``(frame, reward, terminated, truncated, info)``, MiniGrid's reward and ends.

        Raises:
            ValueError: if ``action`` is not one integer of the action space.
        """
        index = _action_index(action, len(self.minigrid_actions))
        inner: Any = self.env  # MiniGrid takes its own (integer) action ids
        obs, reward, terminated, truncated, info = inner.step(self.minigrid_actions[index])
        return self._frame(obs), reward, terminated, truncated, info


def make_pixel_minigrid(
    env_id: str,
    actions: Sequence[str],
    *,
    tile_size: int = 8,
    highlight: bool = False,
    show_carried: bool = True,
    render_mode: str | None = None,
    **minigrid_kwargs: Any,
) -> PixelMiniGrid:
    """A MiniGrid env as fully observed RGB frames with a restricted action set.

    Builds ``PixelMiniGrid(ImgObsWrapper(RGBImgObsWrapper(env, tile_size)))`` around the MiniGrid
    env class registered as ``env_id`` (instantiated with the id's registered kwargs updated
    by ``minigrid_kwargs``, not through ``gym.make``).

    Args:
        env_id: a MiniGrid id (e.g. ``"MiniGrid-DoorKey-5x5-v0"``).
        actions: names of the MiniGrid actions of the action space, in index order.
        tile_size: pixels per grid cell (frames are ``(height * tile_size, width * tile_size,
            3)``).
        highlight: draw MiniGrid's field-of-view highlight in the frames (and renders).
        show_carried: draw the carried object in the top-left corner tile.
        render_mode: MiniGrid's render mode (``None``, ``"rgb_array"`` or ``"human"``).
        **minigrid_kwargs: passed to the MiniGrid env's constructor (e.g. ``max_steps``).

    Returns:
        The :class:`PixelMiniGrid` env.

    Raises:
        ImportError: if ``minigrid`` is not installed.
        ValueError: on an unknown ``env_id``, a bad ``tile_size`` / ``render_mode`` or bad
            ``actions``.
        TypeError: on a non-integer ``tile_size``.
    """
    _import_minigrid()
    from minigrid.wrappers import ImgObsWrapper, RGBImgObsWrapper

    tile = _check_tile_size(tile_size)
    if render_mode not in (None, "rgb_array", "human"):
        raise ValueError(f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
    spec = gym.registry.get(env_id)
    if spec is None or not env_id.startswith("MiniGrid-") or not isinstance(spec.entry_point, str):
        raise ValueError(f"{env_id!r} is not a registered MiniGrid id (MiniGrid-...)")
    # The env class itself, not gym.make: no second env checker, and ``spec`` is then that of
    # the PixelMiniGrid id when gym.make builds it (None when the factory is called directly).
    module_name, _, class_name = spec.entry_point.partition(":")
    env_class = getattr(importlib.import_module(module_name), class_name)
    kwargs = {**spec.kwargs, **minigrid_kwargs}
    base = env_class(render_mode=render_mode, highlight=bool(highlight), **kwargs)
    frames = ImgObsWrapper(RGBImgObsWrapper(base, tile_size=tile))
    return PixelMiniGrid(frames, actions, tile_size=tile, show_carried=show_carried)


def make_pixel_minigrid_empty(**kwargs: Any) -> PixelMiniGrid:
    """``PixelMiniGrid-Empty-6x6-v0``: ``MiniGrid-Empty-Random-6x6-v0`` as frames, 3 actions.

    Actions: 0 ``left``, 1 ``right``, 2 ``forward`` (:data:`EMPTY_ACTIONS`).

    Args:
        **kwargs: keyword arguments of :func:`make_pixel_minigrid` (``tile_size``,
            ``highlight``, ``show_carried``, ``render_mode``, MiniGrid's ``max_steps``, ...).

    Returns:
        The :class:`PixelMiniGrid` env (``(48, 48, 3)`` frames at ``tile_size=8``).
    """
    return make_pixel_minigrid("MiniGrid-Empty-Random-6x6-v0", EMPTY_ACTIONS, **kwargs)


def make_pixel_minigrid_doorkey(**kwargs: Any) -> PixelMiniGrid:
    """``PixelMiniGrid-DoorKey-5x5-v0``: ``MiniGrid-DoorKey-5x5-v0`` as frames, 5 actions.

    Actions: 0 ``left``, 1 ``right``, 2 ``forward``, 3 ``pickup``, 4 ``toggle``
    (:data:`DOORKEY_ACTIONS`; MiniGrid ids 0, 1, 2, 3, 5).

    Args:
        **kwargs: keyword arguments of :func:`make_pixel_minigrid` (``tile_size``,
            ``highlight``, ``show_carried``, ``render_mode``, MiniGrid's ``max_steps``, ...).

    Returns:
        The :class:`PixelMiniGrid` env (``(40, 40, 3)`` frames at ``tile_size=8``).
    """
    return make_pixel_minigrid("MiniGrid-DoorKey-5x5-v0", DOORKEY_ACTIONS, **kwargs)


# --------------------------------------------------------------------------------------------
# Shortest-path teacher
# --------------------------------------------------------------------------------------------

#: Door states of the planner.
_LOCKED, _CLOSED, _OPEN = 0, 1, 2

#: Planner state: (x, y, direction, carried key index or -1, door states).
_State = tuple[int, int, int, int, tuple[int, ...]]


def _plan_first_action(base: Any, names: Sequence[str]) -> int:
    """Index (into ``names``) of the first action of a shortest path to the goal.

    A breadth-first search over (cell, direction, carried key, door states) with MiniGrid's
    semantics of the named actions: ``forward`` enters empty cells, open doors and the goal
    (the goal ends the search), ``pickup`` takes a key in front while carrying nothing,
    ``toggle`` opens a locked door in front with a key of its colour and opens / closes an
    unlocked one. Walls, keys on the floor, closed doors and every other object block; lava
    is never entered.

    Args:
        base: the unwrapped MiniGrid env.
        names: the action names of the restricted action set, in index order.

    Returns:
        The index of the first action.

    Raises:
        RuntimeError: if no sequence of the actions reaches the goal.
    """
    grid = base.grid
    width, height = int(grid.width), int(grid.height)
    keys: list[tuple[int, int, str]] = []
    doors: list[tuple[int, int, str]] = []
    door_start: list[int] = []
    for j in range(height):
        for i in range(width):
            cell = grid.get(i, j)
            if cell is None:
                continue
            if cell.type == "key":
                keys.append((i, j, str(cell.color)))
            elif cell.type == "door":
                doors.append((i, j, str(cell.color)))
                door_start.append(_OPEN if cell.is_open else _LOCKED if cell.is_locked else _CLOSED)
    key_at = {(x, y): k for k, (x, y, _) in enumerate(keys)}
    door_at = {(x, y): d for d, (x, y, _) in enumerate(doors)}
    carried = base.carrying
    # -2: carrying something that was never on this grid (no pickup possible); -1: nothing.
    carry_start = -1 if carried is None else -2
    carried_color = None if carried is None or carried.type != "key" else str(carried.color)

    x0, y0 = (int(v) for v in base.agent_pos)
    start: _State = (x0, y0, int(base.agent_dir), carry_start, tuple(door_start))
    moves = [(index, name) for index, name in enumerate(names) if name in _PLANNED_ACTIONS]

    def successor(state: _State, name: str) -> _State | None | bool:
        """Next state, ``True`` on reaching the goal, ``None`` when the action is useless."""
        x, y, d, carry, door_states = state
        if name == "left":
            return (x, y, (d - 1) % 4, carry, door_states)
        if name == "right":
            return (x, y, (d + 1) % 4, carry, door_states)
        fx, fy = x + _DIR_TO_VEC[d][0], y + _DIR_TO_VEC[d][1]
        if not (0 <= fx < width and 0 <= fy < height):
            return None
        front = (fx, fy)
        key_here = front in key_at and carry != key_at[front]
        door = door_at.get(front)
        if name == "pickup":
            if key_here and carry == -1:
                return (x, y, d, key_at[front], door_states)
            return None
        if name == "toggle":
            if door is None:
                return None
            status = door_states[door]
            if status == _LOCKED:
                color = keys[carry][2] if carry >= 0 else carried_color if carry == -2 else None
                if color != doors[door][2]:
                    return None
                status = _OPEN
            else:
                status = _CLOSED if status == _OPEN else _OPEN
            changed = door_states[:door] + (status,) + door_states[door + 1 :]
            return (x, y, d, carry, changed)
        # forward
        if key_here:
            return None
        if door is not None:
            return (fx, fy, d, carry, door_states) if door_states[door] == _OPEN else None
        cell = grid.get(fx, fy)
        if cell is None or front in key_at:  # a key that was picked up left an empty cell
            return (fx, fy, d, carry, door_states)
        if cell.type == "goal":
            return True
        if cell.type != "lava" and cell.can_overlap():
            return (fx, fy, d, carry, door_states)
        return None

    first: dict[_State, int] = {start: -1}
    queue: deque[_State] = deque([start])
    while queue:
        state = queue.popleft()
        for index, name in moves:
            nxt = successor(state, name)
            if nxt is None:
                continue
            action = index if first[state] < 0 else first[state]
            if nxt is True:
                return action
            assert not isinstance(nxt, bool)
            if nxt not in first:
                first[nxt] = action
                queue.append(nxt)
    raise RuntimeError(
        f"no sequence of the actions {list(names)} reaches the goal from agent position "
        f"{(x0, y0)}, direction {start[2]}"
    )


def _find_pixel_wrapper(env: Any) -> PixelMiniGrid | None:
    """The :class:`PixelMiniGrid` in ``env``'s wrapper chain, or ``None``."""
    seen = 0
    while env is not None and seen < 64:
        if isinstance(env, PixelMiniGrid):
            return env
        env = getattr(env, "env", None)
        seen += 1
    return None


def _vec_envs(venv: Any) -> list[Any] | None:
    """The sub-envs of an SB3 ``DummyVecEnv`` (through ``VecEnvWrapper``s), else ``None``."""
    seen = 0
    while venv is not None and seen < 64:
        envs = getattr(venv, "envs", None)
        if isinstance(envs, list):
            return envs
        venv = getattr(venv, "venv", None)
        seen += 1
    return None


class MiniGridTeacher:
    """Privileged shortest-path expert for pixel MiniGrid envs, with SB3's ``predict``.

    It ignores the observations it is given: for each env it reads the MiniGrid state
    (``agent_pos``, ``agent_dir``, ``grid``, ``carrying`` of ``env.unwrapped``) at call time and
    returns the first action of a shortest path to the goal (breadth-first search over cell,
    direction, carried key and door states with the env's restricted actions). Replanning at
    every step keeps the episode on a shortest path. It therefore has to be bound to the very
    envs being stepped (:func:`minigrid_teacher`), in the same order as the observation batch.

    Args:
        envs: the envs (each with a :class:`PixelMiniGrid` in its wrapper chain), one per row of
            an observation batch.
        observation_space: the observation space the observations passed to :meth:`predict`
            come from (the env's, or the ``VecEnv``'s, e.g. transposed by
            ``VecTransposeImage``).

    Attributes:
        envs: the bound envs.
        observation_space: see above.
        action_space: the restricted ``Discrete(k)`` action space.
        action_names: the action names of each index.

    Raises:
        ValueError: if ``envs`` is empty, an env has no :class:`PixelMiniGrid` wrapper, or the
            envs' action sets differ.
    """

    def __init__(self, envs: Sequence[Any], observation_space: gym.spaces.Space) -> None:
        envs = list(envs)
        if not envs:
            raise ValueError("the teacher needs at least one env")
        wrappers = [_find_pixel_wrapper(env) for env in envs]
        missing = [i for i, w in enumerate(wrappers) if w is None]
        if missing:
            raise ValueError(
                f"env(s) {missing} are not pixel MiniGrid envs (no PixelMiniGrid wrapper): "
                "make them with make_pixel_minigrid_* or gym.make('PixelMiniGrid-...')"
            )
        names = {w.action_names for w in wrappers if w is not None}
        if len(names) != 1:
            raise ValueError(f"the envs have different action sets: {sorted(names)}")
        self.envs = envs
        self.action_names: tuple[str, ...] = names.pop()
        self.observation_space = observation_space
        self.action_space = gym.spaces.Discrete(len(self.action_names))

    def act(self, index: int = 0) -> int:
        """The teacher's action for env ``index`` in its current state.

        Args:
            index: position of the env in :attr:`envs`.

        Returns:
            An action index of :attr:`action_space`.
        """
        return _plan_first_action(self.envs[index].unwrapped, self.action_names)

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Actions for one observation or a batch (the pixels are only checked for shape).

        Args:
            observation: one observation of shape ``observation_space.shape`` (one bound env)
                or a batch ``(n, *observation_space.shape)`` with ``n`` the number of bound
                envs, row ``i`` from env ``i``.
            state: ignored (the teacher is memoryless); kept for SB3 compatibility.
            episode_start: ignored; kept for SB3 compatibility.
            deterministic: ignored (the teacher is deterministic); kept for SB3 compatibility.

        Returns:
            ``(actions, None)``: a 0-d ``int64`` array for a single observation, an ``(n,)``
            one for a batch.

        Raises:
            ValueError: if the observation's shape is neither a single observation (with one
                bound env) nor a batch of one per bound env.
        """
        obs = np.asarray(observation)
        shape = tuple(self.observation_space.shape or ())
        n = len(self.envs)
        if obs.shape == shape and n == 1:
            return np.asarray(self.act(0), dtype=np.int64), None
        if obs.shape == (n, *shape):
            return np.array([self.act(i) for i in range(n)], dtype=np.int64), None
        raise ValueError(
            f"observation of shape {obs.shape} is neither one observation {shape} (with one "
            f"bound env) nor a batch {(n, *shape)} of one per bound env ({n})"
        )

    def __call__(
        self,
        observations: np.ndarray | dict[str, np.ndarray],
        states: tuple[np.ndarray, ...] | None = None,
        episode_starts: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """``imitation``'s policy-callable interface: same as :meth:`predict`.

        Args:
            observations: a batch of observations.
            states: ignored.
            episode_starts: ignored.

        Returns:
            ``(actions, None)``.
        """
        return self.predict(observations, states, episode_starts)

    def __repr__(self) -> str:
        return f"MiniGridTeacher(n_envs={len(self.envs)}, actions={list(self.action_names)})"


def minigrid_teacher(env: Any) -> MiniGridTeacher:
    """The shortest-path teacher bound to ``env`` (see :class:`MiniGridTeacher`).

    Args:
        env: a pixel MiniGrid env (from :func:`make_pixel_minigrid_empty`,
            :func:`make_pixel_minigrid_doorkey` or ``gym.make("PixelMiniGrid-...")``), a
            sequence of them (one per batch row), or an SB3 ``DummyVecEnv`` of them (possibly
            inside ``VecEnvWrapper``s such as ``VecTransposeImage``). A ``SubprocVecEnv`` cannot
            be read from this process.

    Returns:
        The :class:`MiniGridTeacher`.

    Raises:
        ImportError: if ``minigrid`` is not installed.
        ValueError: if ``env`` is not (made of) pixel MiniGrid envs.
    """
    _import_minigrid()
    if isinstance(env, gym.Env):
        return MiniGridTeacher([env], env.observation_space)
    envs = _vec_envs(env)
    if envs is not None:
        return MiniGridTeacher(envs, env.observation_space)
    if hasattr(env, "num_envs") and hasattr(env, "step_async"):
        raise ValueError(
            f"cannot read the sub-envs of {type(env).__name__}: the teacher reads each env's "
            "state, so use a DummyVecEnv (or pass the envs themselves)"
        )
    if isinstance(env, Sequence) and not isinstance(env, (str, bytes)):
        envs = list(env)
        if not envs or not all(isinstance(e, gym.Env) for e in envs):
            raise ValueError("a sequence passed to minigrid_teacher must hold gymnasium envs")
        return MiniGridTeacher(envs, envs[0].observation_space)
    raise ValueError(
        f"minigrid_teacher needs a pixel MiniGrid env, a sequence of them or a DummyVecEnv, "
        f"got {type(env).__name__}"
    )


# --------------------------------------------------------------------------------------------
# Measurements
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RolloutStats:
    """Success rate, return and length of a policy over seeded episodes.

    Args:
        success_rate: fraction of episodes that reached the goal.
        mean_return: mean undiscounted episode return.
        mean_length: mean number of steps per episode.
        returns: each episode's return.
        lengths: each episode's length.
    """

    success_rate: float
    mean_return: float
    mean_length: float
    returns: tuple[float, ...]
    lengths: tuple[int, ...]


def rollout_stats(
    make_env: Callable[[], PixelMiniGrid],
    policy: str = "teacher",
    seeds: Iterable[int] = range(100),
) -> RolloutStats:
    """Play one episode per seed (``reset(seed=s)``) with the teacher or a random policy.

    Args:
        make_env: builds the env (e.g. :func:`make_pixel_minigrid_doorkey`).
        policy: ``"teacher"`` (:func:`minigrid_teacher`) or ``"random"`` (uniform actions of
            the restricted set from ``numpy.random.default_rng(s)`` in episode ``s``).
        seeds: the episodes' reset seeds.

    Returns:
        The :class:`RolloutStats`.

    Raises:
        ValueError: on an unknown ``policy`` or no seeds.
    """
    if policy not in ("teacher", "random"):
        raise ValueError(f"policy must be 'teacher' or 'random', got {policy!r}")
    seed_list = [int(s) for s in seeds]
    if not seed_list:
        raise ValueError("seeds must hold at least one seed")
    env = make_env()
    teacher = minigrid_teacher(env) if policy == "teacher" else None
    n_actions = len(env.minigrid_actions)
    returns: list[float] = []
    lengths: list[int] = []
    successes = 0
    try:
        for seed in seed_list:
            rng = np.random.default_rng(seed)
            obs, _ = env.reset(seed=seed)
            total, steps, done = 0.0, 0, False
            while not done:
                action = (
                    int(teacher.predict(obs)[0]) if teacher is not None else rng.integers(n_actions)
                )
                obs, reward, terminated, truncated, _ = env.step(action)
                total += float(reward)
                steps += 1
                done = terminated or truncated
            successes += int(terminated and total > 0.0)
            returns.append(total)
            lengths.append(steps)
    finally:
        env.close()
    return RolloutStats(
        success_rate=successes / len(seed_list),
        mean_return=float(np.mean(returns)),
        mean_length=float(np.mean(lengths)),
        returns=tuple(returns),
        lengths=tuple(lengths),
    )


def main(argv: Sequence[str] | None = None) -> None:
    """Print the teacher's and a random policy's success, return and length on both envs.

    Args:
        argv: command-line arguments (``--episodes N``: seeds ``0..N-1``); ``sys.argv`` when
            omitted.
    """
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--episodes", type=int, default=100, help="episodes (seeds 0..N-1)")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be positive")
    factories = {
        "PixelMiniGrid-Empty-6x6-v0": make_pixel_minigrid_empty,
        "PixelMiniGrid-DoorKey-5x5-v0": make_pixel_minigrid_doorkey,
    }
    print(f"{'env':30s}{'policy':9s}{'success':9s}{'mean return':13s}mean length")
    for name, factory in factories.items():
        for policy in ("teacher", "random"):
            stats = rollout_stats(factory, policy, range(args.episodes))
            print(
                f"{name:30s}{policy:9s}{stats.success_rate:<9.2f}{stats.mean_return:<13.4f}"
                f"{stats.mean_length:.2f}"
            )


if __name__ == "__main__":
    main()


class UnboundMiniGridTeacher:
    """The shortest-path teacher before it is bound to an env: what
    :func:`sail_sb3.teachers.load_teacher` returns for the ``PixelMiniGrid-*`` ids.
    :func:`~sail_sb3.demos.collect_trajectories` and :func:`sail_sb3.evaluation.evaluate`
    bind it (:meth:`bind_env`) to the env they roll out, as they do a
    :class:`~sail_sb3.envs.pixels.StateTeacher`.

    Args:
        name: a short description (for messages).
    """

    def __init__(self, name: str = "shortest path (BFS) on the MiniGrid state") -> None:
        self.name = name

    def bind_env(self, env: Any) -> MiniGridTeacher:
        """:func:`minigrid_teacher` bound to ``env``."""
        return minigrid_teacher(env)

    def predict(self, *args: Any, **kwargs: Any) -> tuple[np.ndarray, Any]:
        """Refused: the teacher reads an env's state, so it must be bound first."""
        raise ValueError(
            "the MiniGrid teacher is not bound to an environment: it reads the env's state "
            "(bind_env(env), or collect_trajectories / evaluate, which bind it)"
        )

    def __repr__(self) -> str:
        return f"UnboundMiniGridTeacher({self.name})"
