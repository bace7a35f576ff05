"""Loading: :func:`load_demonstrations` and the readers of the sources it accepts that are not
``imitation``- or ``.npz``-specific (sequences of trajectories or arrays, paths)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from sail_sb3.demos.errors import ACCEPTED_SOURCES, DemonstrationError
from sail_sb3.demos.imitation_io import (
    _is_transitions_like,
    _read_imitation_dir,
    _split_transitions,
)
from sail_sb3.demos.npz import _read_npz
from sail_sb3.demos.types import StateDemonstrations
from sail_sb3.demos.validation import (
    _check_actions,
    _check_space,
    _is_trajectory_like,
    _validate,
)


def load_demonstrations(
    source: Any,
    *,
    observation_space: gym.spaces.Space | None = None,
    action_space: gym.spaces.Space | None = None,
) -> StateDemonstrations:
    """Validated observation-only demonstrations from any accepted source.

    Args:
        source: a :class:`StateDemonstrations`; a sequence of ``imitation`` ``Trajectory`` /
            ``TrajectoryWithRew`` or :class:`Trajectory` objects; ``imitation`` ``Transitions``
            (in trajectory order; split at ``dones``, a trailing segment without ``done`` is a
            truncated trajectory); a path (``str`` or ``PathLike``) to an ``.npz`` file (see the
            package docstring) or to a directory saved by ``imitation.data.serialize.save``; or a
            sequence of per-episode observation arrays of shape ``(T_i + 1, *obs_shape)``
            (counted as terminal episodes). A bare ``np.ndarray`` is refused as ambiguous: wrap
            one episode as ``[obs]``.
        observation_space: when given, a ``Box`` the observations must match: same shape, and a
            numeric dtype castable to its dtype with ``same_kind`` casting (they are cast).
        action_space: when given, the source's actions are checked too, for code that uses
            them (LfO algorithms never do, and do not pass it): every trajectory must carry
            one action per transition that belongs to this space. Checked for sequences of
            trajectories and ``.npz`` files; other sources carry no actions.

    Returns:
        The :class:`StateDemonstrations`.

    Raises:
        DemonstrationError: on malformed data: no trajectories, a trajectory with fewer than 2
            observations, NaN or inf, mixed shapes or dtypes, a shape or dtype not matching
            ``observation_space``, a non-Box ``observation_space``, ``Transitions`` not in
            trajectory order, a file that is not a demonstrations dataset, or (with
            ``action_space``) missing actions or actions outside ``action_space``.
        FileNotFoundError: if ``source`` is a path that does not exist.
        ImportError: if ``source`` is an ``imitation`` directory and ``imitation`` (or its
            ``datasets`` backend) cannot be imported.
        TypeError: if ``source`` (or ``observation_space``) has an unsupported type.
    """
    space = _check_space(observation_space)
    observations: Sequence[Any]
    terminal: Sequence[Any]
    if isinstance(source, StateDemonstrations):
        observations, terminal = source.observations, source.terminal
    elif isinstance(source, str | os.PathLike):
        observations, terminal = _read_path(source)
    elif isinstance(source, np.ndarray):
        raise TypeError(
            "a bare np.ndarray is ambiguous as demonstrations: pass [obs] for one episode of shape "
            f"(T+1, *obs_shape) or list(array) for stacked episodes. Accepted: {ACCEPTED_SOURCES}"
        )
    elif _is_transitions_like(source):
        observations, terminal = _split_transitions(source)
    elif isinstance(source, Sequence) and not isinstance(source, bytes | bytearray):
        observations, terminal = _from_sequence(source)
    else:
        raise TypeError(
            f"unsupported demonstrations source of type {type(source).__name__}. Accepted: "
            f"{ACCEPTED_SOURCES}"
        )
    arrays, flags = _validate(observations, terminal, space)
    if action_space is not None:
        _check_actions(_actions_of(source), [len(o) - 1 for o in arrays], action_space)
    return StateDemonstrations(observations=arrays, terminal=flags)


def _actions_of(source: Any) -> list[Any]:
    """Per-trajectory actions of a source (``None`` where a trajectory has none)."""
    if isinstance(source, str | os.PathLike) and Path(os.fspath(source)).is_file():
        with np.load(os.fspath(source), allow_pickle=False) as data:
            if "acts" not in data.files:
                return [None] * (len(data["lengths"]) if "lengths" in data.files else 1)
            acts = np.asarray(data["acts"])
            if "lengths" not in data.files:
                return [acts]
            bounds = np.cumsum(np.asarray(data["lengths"]) - 1)[:-1]
            return list(np.split(acts, bounds))
    if isinstance(source, Sequence) and not isinstance(source, str | bytes | bytearray):
        return [getattr(item, "acts", None) for item in source]
    raise DemonstrationError(
        f"action_space was given, but a {type(source).__name__} source carries no actions to "
        "check: pass trajectories or an .npz file with 'acts'"
    )


def _from_sequence(source: Sequence[Any]) -> tuple[list[Any], list[Any]]:
    observations: list[Any] = []
    terminal: list[Any] = []
    for i in range(len(source)):
        item = source[i]
        if _is_trajectory_like(item):
            observations.append(item.obs)
            terminal.append(item.terminal)
        else:
            observations.append(item)
            terminal.append(True)
    return observations, terminal


def _read_path(path: str | os.PathLike[str]) -> tuple[list[np.ndarray], list[Any]]:
    p = Path(os.fspath(path))
    if not p.exists():
        raise FileNotFoundError(f"demonstrations path {str(p)!r} does not exist")
    if p.is_dir():
        return _read_imitation_dir(p)
    return _read_npz(p)
