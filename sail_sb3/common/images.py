"""Image observations: how frames recorded channel-last meet SB3's channel-first CNN inputs.

SB3 wraps a VecEnv whose observations are channel-last images ``(H, W, C)`` in
``VecTransposeImage``, so its models see ``(C, H, W)``. Demonstrations are recorded as the env
renders them (channel-last: videos, :func:`~sail_sb3.demos.collect_trajectories` on the raw
env), so the algorithms accept both layouts and transpose channel-last frames the same way.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.preprocessing import is_image_space, is_image_space_channels_first

from sail_sb3.demos import StateDemonstrations, load_demonstrations
from sail_sb3.demos.video import is_video_path, video_files
from sail_sb3.envs.pixels import FrameProcessing, PixelObservation


def is_video_source(source: Any) -> bool:
    """Whether ``source`` is a video file or a directory holding video files."""
    if not isinstance(source, str | os.PathLike):
        return False
    path = Path(os.fspath(source))
    if path.is_dir():
        return bool(video_files(path))
    return is_video_path(path)


def env_frame_processing(env: Any) -> FrameProcessing | None:
    """The :class:`~sail_sb3.envs.pixels.FrameProcessing` of a (vectorised) pixel env, so its
    videos become observations the way its frames do; ``None`` when it has none (or its
    sub-envs live in other processes)."""
    while hasattr(env, "venv"):  # VecEnvWrapper chain (VecTransposeImage, ...)
        env = env.venv
    envs = getattr(env, "envs", None)
    current = envs[0] if envs else env
    while current is not None:
        if isinstance(current, PixelObservation):
            return current.frame_processing
        current = getattr(current, "env", None)
    return None


def channel_last(space: spaces.Box) -> spaces.Box:
    """The channel-last ``(H, W, C)`` twin of a channel-first image space ``(C, H, W)``."""
    c, h, w = space.shape
    return spaces.Box(0, 255, (h, w, c), dtype=np.uint8)


def load_for_space(
    source: Any, space: spaces.Space, *, frames: FrameProcessing | None = None
) -> StateDemonstrations:
    """Demonstrations validated against ``space``; for a channel-first image space,
    channel-last frames are validated against :func:`channel_last` and then transposed, as
    ``VecTransposeImage`` transposes the env's observations.

    Args:
        source: anything :func:`~sail_sb3.demos.load_demonstrations` accepts.
        space: the model's observation space.
        frames: for video sources: how frames become observations (e.g. the env's
            :func:`env_frame_processing`); ``None``: inferred from the space where possible.
    """
    if is_video_source(source):  # videos hold channel-last frames
        chw = is_image_space(space, check_channels=False) and is_image_space_channels_first(
            space  # type: ignore[arg-type]
        )
        target = channel_last(space) if chw else space  # type: ignore[arg-type]
        demos = load_demonstrations(source, observation_space=target, frames=frames)
        return _transposed(demos) if chw else demos
    if not (
        is_image_space(space, check_channels=False) and is_image_space_channels_first(space)  # type: ignore[arg-type]
    ):
        return load_demonstrations(source, observation_space=space)
    last = channel_last(space)  # type: ignore[arg-type]
    demos = load_demonstrations(source)
    if demos.observations[0].shape[1:] != last.shape:
        return load_demonstrations(demos, observation_space=space)
    return _transposed(load_demonstrations(demos, observation_space=last))


def _transposed(demos: StateDemonstrations) -> StateDemonstrations:
    """Channel-last frames ``(T, H, W, C)`` as channel-first ``(T, C, H, W)``."""
    return StateDemonstrations(
        observations=tuple(
            np.ascontiguousarray(o.transpose(0, 3, 1, 2)) for o in demos.observations
        ),
        terminal=tuple(demos.terminal),
    )
