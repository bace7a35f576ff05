"""Checks of demonstrations: observations, terminal flags and actions, against the spaces.

Every check raises :class:`~sail_sb3.demos.errors.DemonstrationError` naming the trajectory and
the problem; the only conversion is the ``same_kind`` cast of the observations to
``observation_space.dtype`` in :func:`_validate`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from sail_sb3.demos.errors import DemonstrationError


def _is_real_numeric(dtype: np.dtype) -> bool:
    return bool(np.issubdtype(dtype, np.integer) or np.issubdtype(dtype, np.floating))


def _is_dict_obs(obs: Any) -> bool:
    return isinstance(obs, Mapping) or (hasattr(obs, "unwrap") and hasattr(obs, "dict_len"))


def _is_trajectory_like(obj: Any) -> bool:
    return hasattr(obj, "obs") and hasattr(obj, "terminal")


def _check_space(observation_space: Any) -> gym.spaces.Box | None:
    if observation_space is None:
        return None
    if not isinstance(observation_space, gym.spaces.Space):
        raise TypeError(
            "observation_space must be a gymnasium.spaces.Space or None, got "
            f"{type(observation_space).__name__}"
        )
    if not isinstance(observation_space, gym.spaces.Box):
        raise DemonstrationError(
            f"observation_space is {observation_space!r}: only Box observations are supported"
        )
    return observation_space


def _as_array(obs: Any, index: int) -> np.ndarray:
    if _is_dict_obs(obs):
        raise DemonstrationError(
            f"trajectory {index} has dict observations: only Box observations are supported"
        )
    try:
        return np.asarray(obs)
    except (ValueError, TypeError) as exc:
        raise DemonstrationError(
            f"trajectory {index}: its observations do not form one array of shape "
            f"(T+1, *obs_shape) ({exc})"
        ) from exc


def _as_terminal(value: Any, index: int) -> bool:
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if not isinstance(value, bool | np.bool_):
        raise DemonstrationError(
            f"terminal flag of trajectory {index} must be a bool, got {value!r} "
            f"({type(value).__name__})"
        )
    return bool(value)


def _validate(
    observations: Sequence[Any],
    terminal: Sequence[Any],
    space: gym.spaces.Box | None,
) -> tuple[tuple[np.ndarray, ...], tuple[bool, ...]]:
    """Check per-trajectory observation arrays; cast to ``space.dtype`` when a space is given."""
    if len(observations) == 0:
        raise DemonstrationError("no trajectories: the demonstrations are empty")
    if isinstance(terminal, np.ndarray):
        terminal = list(terminal)
    if len(terminal) != len(observations):
        raise DemonstrationError(
            f"terminal must have one flag per trajectory: expected {len(observations)}, got "
            f"{len(terminal)}"
        )
    flags = tuple(_as_terminal(t, i) for i, t in enumerate(terminal))
    arrays: list[np.ndarray] = []
    ref_shape: tuple[int, ...] | None = None
    ref_dtype: np.dtype | None = None
    for i, raw in enumerate(observations):
        arr = _as_array(raw, i)
        if not _is_real_numeric(arr.dtype):
            raise DemonstrationError(
                f"trajectory {i} has observations of dtype {arr.dtype}: expected a real numeric "
                "(integer or floating) dtype"
            )
        if arr.ndim == 0:
            raise DemonstrationError(
                f"trajectory {i} is a 0-d array: expected shape (T+1, *obs_shape)"
            )
        if len(arr) < 2:
            raise DemonstrationError(
                f"trajectory {i} has {len(arr)} observation(s): at least 2 are needed "
                "(one transition)"
            )
        shape = tuple(arr.shape[1:])
        if 0 in shape:
            raise DemonstrationError(
                f"trajectory {i} has empty observations of shape {shape}: every observation "
                "needs at least one value"
            )
        if ref_shape is None:
            ref_shape, ref_dtype = shape, arr.dtype
        elif shape != ref_shape:
            raise DemonstrationError(
                f"trajectory {i} has observation shape {shape}, expected {ref_shape} "
                "(the shape of trajectory 0)"
            )
        if space is not None:
            if shape != tuple(space.shape):
                raise DemonstrationError(
                    f"trajectory {i} has observation shape {shape}, but observation_space.shape "
                    f"is {tuple(space.shape)}"
                )
            if not np.can_cast(arr.dtype, space.dtype, casting="same_kind"):
                raise DemonstrationError(
                    f"trajectory {i} has observations of dtype {arr.dtype}, which cannot be cast "
                    f"to observation_space.dtype {space.dtype} (same_kind casting)"
                )
            with np.errstate(all="ignore"):
                arr = arr.astype(space.dtype, copy=False)
        elif arr.dtype != ref_dtype:
            raise DemonstrationError(
                f"trajectory {i} has observations of dtype {arr.dtype}, expected {ref_dtype} "
                "(the dtype of trajectory 0); pass observation_space to cast them to its dtype"
            )
        if np.issubdtype(arr.dtype, np.inexact):
            bad = ~np.isfinite(arr)
            if bad.any():
                t = int(np.argwhere(bad)[0][0])
                value = arr.reshape(len(arr), -1)[t][bad.reshape(len(arr), -1)[t]][0]
                cast_note = "" if space is None else f" (after casting to {space.dtype})"
                raise DemonstrationError(
                    f"trajectory {i} contains a non-finite value ({value}) at time step {t}"
                    f"{cast_note}"
                )
        arrays.append(arr)
    return tuple(arrays), flags


def _check_actions(actions: list[Any], n_transitions: list[int], space: gym.spaces.Space) -> None:
    for i, (acts, n) in enumerate(zip(actions, n_transitions, strict=True)):
        if acts is None:
            raise DemonstrationError(f"trajectory {i} has no actions, but action_space was given")
        arr = np.asarray(acts)
        if np.issubdtype(arr.dtype, np.floating) and arr.size and np.isnan(arr).all():
            raise DemonstrationError(
                f"trajectory {i} has only NaN placeholder actions (observation-only data), but "
                "action_space was given"
            )
        expected = (n, *(space.shape or ()))
        if arr.shape != expected:
            raise DemonstrationError(
                f"trajectory {i}: actions of shape {arr.shape}, expected {expected} (one action "
                f"of shape {space.shape} per transition, for action_space {space})"
            )
        t = _first_outside(arr, space)
        if t is not None:
            raise DemonstrationError(
                f"trajectory {i}, step {t}: action {arr[t]!r} is not in action_space {space}"
            )


def _first_outside(actions: np.ndarray, space: gym.spaces.Space) -> int | None:
    """Index of the first action not in ``space``, or ``None``."""
    if isinstance(space, gym.spaces.Discrete):
        if not np.issubdtype(actions.dtype, np.number) or np.issubdtype(
            actions.dtype, np.complexfloating
        ):
            return 0 if len(actions) else None
        a = actions.astype(np.float64)
        ok = np.isfinite(a) & (a == np.round(a)) & (a >= space.start) & (a < space.start + space.n)
        bad = np.flatnonzero(~ok)
        return int(bad[0]) if len(bad) else None
    for t, action in enumerate(actions):
        try:
            inside = space.contains(
                np.asarray(action, dtype=space.dtype) if space.dtype else action
            )
        except (TypeError, ValueError):
            inside = False
        if not inside:
            return t
    return None
