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
from sail_sb3.envs.pixels import FrameProcessing


def load_demonstrations(
    source: Any,
    *,
    observation_space: gym.spaces.Space | None = None,
    action_space: gym.spaces.Space | None = None,
    frames: FrameProcessing | None = None,
) -> StateDemonstrations:
    """Validated observation-only demonstrations from any accepted source.

    Args:
        source: a :class:`StateDemonstrations`; a sequence of ``imitation`` ``Trajectory`` /
            ``TrajectoryWithRew`` or :class:`Trajectory` objects; ``imitation`` ``Transitions``
            (in trajectory order; split at ``dones``, a trailing segment without ``done`` is a
            truncated trajectory); a path (``str`` or ``PathLike``) to an ``.npz`` file (see the
            package docstring), to a directory saved by ``imitation.data.serialize.save``, to a
            video file (``.mp4``, ``.mkv``, ``.avi``, ``.mov``, ``.webm``, ``.gif``: one
            episode) or to a directory of video files (one episode per file, in file-name
            order; see :mod:`sail_sb3.demos.video`); or a sequence of per-episode observation
            arrays of shape ``(T_i + 1, *obs_shape)`` (counted as terminal episodes, as videos
            are). A bare ``np.ndarray`` is refused as ambiguous: wrap one episode as ``[obs]``.
        observation_space: when given, a ``Box`` the observations must match: same shape, and a
            numeric dtype castable to its dtype with ``same_kind`` casting (they are cast).
        action_space: when given, the source's actions are checked too, for code that uses
            them (LfO algorithms never do, and do not pass it): every trajectory must carry
            one action per transition that belongs to this space. Checked for sequences of
            trajectories and ``.npz`` files; other sources carry no actions.
        frames: for video sources only: how the video frames become observations (resize,
            grayscale, frame stack; see :func:`~sail_sb3.demos.video.video_demonstrations`),
            as the pixel env builds them (``env.frame_processing`` of a
            :class:`~sail_sb3.envs.pixels.PixelObservation`). When ``None``, it is inferred
            from ``observation_space`` where that is unambiguous: ``(H, W, 3)`` one RGB frame,
            ``(H, W, 1)`` one grayscale frame; anything else (e.g. 4 stacked frames) needs
            ``frames``. The observations stay ``uint8``.

    Returns:
        The :class:`StateDemonstrations`.

    Raises:
        DemonstrationError: on malformed data: no trajectories, a trajectory with fewer than 2
            observations, NaN or inf, mixed shapes or dtypes, a shape or dtype not matching
            ``observation_space``, a non-Box ``observation_space``, ``Transitions`` not in
            trajectory order, a file that is not a demonstrations dataset, or (with
            ``action_space``) missing actions or actions outside ``action_space``; for videos: an
            unreadable video, one with fewer than 2 frames, no ``frames`` and no
            ``observation_space``, ``frames`` that cannot be inferred, or ``frames`` giving
            observations that do not fit ``observation_space``.
        FileNotFoundError: if ``source`` is a path that does not exist.
        ImportError: if ``source`` is an ``imitation`` directory and ``imitation`` (or its
            ``datasets`` backend) cannot be imported, or a video and the ``video`` extra
            (``pip install "sail-sb3[video]"``) is missing.
        TypeError: if ``source`` (or ``observation_space``) has an unsupported type.
        ValueError: if ``frames`` is given for a source that is not a video.
    """
    space = _check_space(observation_space)
    observations: Sequence[Any]
    terminal: Sequence[Any]
    videos = _video_source(source)
    if frames is not None and videos is None:
        raise ValueError(
            "frames= only applies to video sources (a video file or a directory of videos), "
            f"got {source!r}"
        )
    if videos is not None:
        if action_space is not None:
            raise DemonstrationError(
                "action_space was given, but videos carry no actions to check: pass "
                "trajectories or an .npz file with 'acts'"
            )
        demos = _read_videos(videos, space, frames)
        observations, terminal = demos.observations, demos.terminal
    elif isinstance(source, StateDemonstrations):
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


def _video_source(source: Any) -> list[Path] | None:
    """The video files of a source that is a video file or a directory of videos, else None."""
    from sail_sb3.demos.video import is_video_path, video_files

    if not isinstance(source, str | os.PathLike):
        return None
    p = Path(os.fspath(source))
    if p.is_dir():
        return video_files(p) or None
    if is_video_path(p):
        if not p.exists():
            raise FileNotFoundError(f"demonstrations video {str(p)!r} does not exist")
        return [p]
    return None


def _read_videos(
    paths: list[Path], space: gym.spaces.Box | None, frames: FrameProcessing | None
) -> StateDemonstrations:
    from sail_sb3.demos.video import frames_for_space, video_demonstrations

    if frames is None:
        if space is None:
            raise DemonstrationError(
                f"{str(paths[0])!r} is a video: pass observation_space= (the pixel env's) "
                "and/or frames=FrameProcessing(size=(H, W), grayscale=..., n_stack=...) to say "
                "how its frames become observations"
            )
        frames = frames_for_space(space)
    return video_demonstrations(paths, frames, observation_space=space)


def _read_path(path: str | os.PathLike[str]) -> tuple[list[np.ndarray], list[Any]]:
    from sail_sb3.demos.video import READ_SUFFIXES

    p = Path(os.fspath(path))
    if not p.exists():
        raise FileNotFoundError(f"demonstrations path {str(p)!r} does not exist")
    if p.is_dir():  # without video files (see _video_source)
        no_videos = f"it holds no video files ({', '.join(READ_SUFFIXES)}) either"
        try:
            return _read_imitation_dir(p)
        except ImportError as exc:
            raise ImportError(f"{exc}; {no_videos}") from exc
        except DemonstrationError as exc:
            if (p / "dataset_info.json").exists():
                raise  # an imitation dataset with bad contents: its own message says it all
            raise DemonstrationError(f"{exc}; {no_videos}") from exc
    return _read_npz(p)
