"""Collection: :func:`collect_trajectories` rolls out a teacher on seeds below the evaluation
seeds (:mod:`sail_sb3.seeds`), optionally recording one video per episode."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from sail_sb3.common.compat import resolve_env_id
from sail_sb3.demos.imitation_io import _imitation_types
from sail_sb3.demos.types import Trajectory
from sail_sb3.demos.validation import _check_space
from sail_sb3.seeds import EVAL_SEED


def _act_function(teacher: Any, deterministic: bool) -> Callable[..., tuple[Any, Any]]:
    predict = getattr(teacher, "predict", None)
    if callable(predict):

        def act(obs: np.ndarray, state: Any, episode_start: np.ndarray) -> tuple[Any, Any]:
            return predict(
                obs, state=state, episode_start=episode_start, deterministic=deterministic
            )

        return act
    if callable(teacher):

        def act_plain(obs: np.ndarray, state: Any, episode_start: np.ndarray) -> tuple[Any, Any]:
            return teacher(obs), None

        return act_plain
    raise TypeError(
        "teacher must have SB3's predict() (an SB3 model or policy) or be a callable mapping a "
        f"batch of observations to actions, got {type(teacher).__name__}"
    )


def _single_action(actions: Any, space: gym.spaces.Space) -> Any:
    arr = np.asarray(actions)
    shape = tuple(space.shape) if space.shape is not None else ()
    if arr.shape == (1, *shape):
        return arr[0]
    if arr.shape == shape:
        return arr
    raise ValueError(
        f"teacher returned actions of shape {arr.shape} for a batch of 1 observation: expected "
        f"{(1, *shape)} (action space {space})"
    )


def collect_trajectories(
    teacher: Any,
    env: str | gym.Env,
    n_trajectories: int,
    *,
    seed: int = 0,
    deterministic: bool = True,
    progress_bar: bool = False,
    video_dir: str | os.PathLike[str] | None = None,
    video_fps: float = 30,
) -> list[Any]:
    """Roll out ``n_trajectories`` complete episodes of ``teacher`` on ``env``.

    Episode ``i`` starts from ``env.reset(seed=seed + i)`` (and ``env.action_space`` is seeded
    with ``seed``), so collection is repeatable for a deterministic teacher and never touches the
    evaluation seeds (:data:`sail_sb3.evaluation.EVAL_SEED` and up). A stochastic SB3 teacher
    (``deterministic=False``) samples with torch's global generator: seed it for repeatability.
    Episodes run until the environment terminates or truncates them (use an env with a time
    limit).

    With ``video_dir``, episode ``i`` is also recorded as ``video_dir/episode_{i:03d}.mp4``
    (more digits from 1000 episodes on, so file-name order is episode order): the raw RGB
    frames, the reset frame then one per step, ``T + 1`` frames for ``T`` transitions, written
    losslessly (:func:`~sail_sb3.demos.video.write_video`). The frames are the
    ``last_frame`` of a :class:`~sail_sb3.envs.pixels.PixelObservation` env (``env`` is, or
    wraps, one: e.g. ``"PixelCartPole-v1"``), else ``env.render()`` of an env rendering
    ``rgb_array`` (an id is then made with ``render_mode="rgb_array"``).
    ``load_demonstrations(video_dir, observation_space=..., frames=...)`` reads them back
    (with a pixel env's ``frame_processing``, as the observations collected here).

    Args:
        teacher: an SB3 model, an SB3 policy, anything with SB3's
            ``predict(obs, state, episode_start, deterministic)``, or a plain callable mapping a
            batch of observations ``(1, *obs_shape)`` to a batch of actions. A teacher with a
            ``bind_env(env)`` method (e.g. :class:`~sail_sb3.envs.pixels.StateTeacher`, which
            :func:`sail_sb3.teachers.load_teacher` returns for pixel env ids: it acts on the
            env's hidden state) is first bound to the env rolled out here, and what
            ``bind_env`` returns acts.
        env: an environment id (resolved with :func:`~sail_sb3.common.compat.resolve_env_id`;
            the env is created and closed here) or a gymnasium ``Env`` (left open).
        n_trajectories: number of episodes, at least 1.
        seed: seed of the first episode, non-negative; ``seed + n_trajectories`` must not
            exceed ``EVAL_SEED``.
        deterministic: passed to ``predict`` (greedy actions by default).
        progress_bar: show a tqdm progress bar over episodes.
        video_dir: when given, the directory the episode videos are written to (created if
            needed); it must not already hold video files (a directory of videos is read as
            one episode per file, so earlier videos would mix in).
        video_fps: frames per second recorded in the videos.

    Returns:
        One trajectory per episode, with ``obs``, ``acts``, ``infos``, ``rews`` and
        ``terminal`` (``True`` if the episode terminated, ``False`` if truncated):
        ``imitation.data.types.TrajectoryWithRew`` when ``imitation`` is installed, else
        :class:`Trajectory`.

    Raises:
        ValueError: on a non-positive ``n_trajectories``, a negative ``seed``, seeds reaching
            ``EVAL_SEED``, actions of the wrong shape, a non-positive ``video_fps``, or a
            ``video_dir`` with an env that renders no RGB frames.
        DemonstrationError: if the environment's observation space is not a ``Box``.
        TypeError: if ``teacher`` or ``env`` has an unsupported type.
        FileExistsError: if ``video_dir`` already holds video files, or is a file.
        ImportError: with ``video_dir``, without the ``video`` extra.
    """
    if isinstance(n_trajectories, bool) or not isinstance(n_trajectories, int | np.integer):
        raise ValueError(f"n_trajectories must be a positive integer, got {n_trajectories!r}")
    if n_trajectories <= 0:
        raise ValueError(f"n_trajectories must be a positive integer, got {n_trajectories!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if seed + n_trajectories > EVAL_SEED:
        raise ValueError(
            f"seeds {seed}..{seed + n_trajectories - 1} reach EVAL_SEED={EVAL_SEED}: "
            "demonstrations must use seeds below the evaluation seeds"
        )
    if not isinstance(env, str | gym.Env):
        raise TypeError(f"env must be an environment id or a gymnasium.Env, got {type(env)}")
    if video_dir is not None:
        if isinstance(video_fps, bool) or not isinstance(video_fps, int | float) or video_fps <= 0:
            raise ValueError(f"video_fps must be a positive number, got {video_fps!r}")
        video_path = _check_video_dir(video_dir)
        _imageio_available()
    if isinstance(env, str):
        kwargs: dict[str, Any] = {} if video_dir is None else {"render_mode": "rgb_array"}
        environment = gym.make(resolve_env_id(env), **kwargs)
        owned = True
    else:
        environment, owned = env, False
    try:
        _check_space(environment.observation_space)
        bind = getattr(teacher, "bind_env", None)
        act = _act_function(bind(environment) if callable(bind) else teacher, deterministic)
        recorder = None
        if video_dir is not None:
            recorder = _Recorder(
                environment, video_path, width=max(3, len(str(n_trajectories - 1))), fps=video_fps
            )
        return _collect(environment, act, int(n_trajectories), int(seed), progress_bar, recorder)
    finally:
        if owned:
            environment.close()


def _check_video_dir(video_dir: str | os.PathLike[str]) -> Path:
    from sail_sb3.demos.video import video_files

    path = Path(os.fspath(video_dir))
    if path.exists() and not path.is_dir():
        raise FileExistsError(f"video_dir {str(path)!r} is a file, not a directory")
    if path.is_dir():
        existing = video_files(path)
        if existing:
            names = ", ".join(f.name for f in existing[:3]) + (", ..." if len(existing) > 3 else "")
            raise FileExistsError(
                f"video_dir {str(path)!r} already holds {len(existing)} video file(s) ({names}): "
                "a directory of videos is read as one episode per file, so use an empty or new "
                "directory"
            )
    return path


def _imageio_available() -> None:
    from sail_sb3.demos.video import _imageio

    _imageio("recording videos (video_dir=)")


class _Recorder:
    """Writes the frames of each episode to ``directory/episode_{i:0{width}d}.mp4``."""

    def __init__(self, env: gym.Env, directory: Path, *, width: int, fps: float) -> None:
        from sail_sb3.envs.pixels import find_pixel_wrapper

        try:
            pixel = find_pixel_wrapper(env)
        except ValueError:
            if env.render_mode != "rgb_array":
                raise ValueError(
                    "recording videos needs an env that renders RGB frames: a pixel env (e.g. "
                    "'PixelCartPole-v1') or one made with render_mode='rgb_array', got "
                    f"render_mode={env.render_mode!r}"
                ) from None
            self._frame: Callable[[], Any] = env.render
        else:
            self._frame = lambda: pixel.last_frame
        self.directory, self.width, self.fps = directory, width, fps
        self._writer: Any = None

    def start(self, episode: int) -> None:
        """Open the video of ``episode`` and record the reset frame."""
        from sail_sb3.demos.video import VideoWriter

        self.directory.mkdir(parents=True, exist_ok=True)
        path = self.directory / f"episode_{episode:0{self.width}d}.mp4"
        self._writer = VideoWriter(path, fps=self.fps)
        self.record()

    def record(self) -> None:
        """Record the env's current frame."""
        self._writer.append(self._frame())

    def finish(self, failed: bool = False) -> None:
        """Close the current video; delete it when the episode ``failed``."""
        if self._writer is not None:
            writer, self._writer = self._writer, None
            if failed:
                writer.abort()
            else:
                writer.close()


def _collect(
    env: gym.Env,
    act: Callable[..., tuple[Any, Any]],
    n_trajectories: int,
    seed: int,
    progress_bar: bool,
    recorder: _Recorder | None = None,
) -> list[Any]:
    types = _imitation_types()
    env.action_space.seed(seed)
    obs_dtype = env.observation_space.dtype
    iterator: Any = range(n_trajectories)
    if progress_bar:
        from tqdm import tqdm

        name = env.spec.id if env.spec is not None else type(env).__name__
        iterator = tqdm(iterator, desc=f"collecting {name}", unit="episode")
    out: list[Any] = []
    for i in iterator:
        obs, _ = env.reset(seed=seed + i)
        try:
            if recorder is not None:
                recorder.start(i)
            out.append(_episode(env, act, obs, types, obs_dtype, recorder))
        except BaseException:
            if recorder is not None:
                recorder.finish(failed=True)
            raise
        if recorder is not None:
            recorder.finish()
    return out


def _episode(
    env: gym.Env,
    act: Callable[..., tuple[Any, Any]],
    obs: Any,
    types: Any,
    obs_dtype: Any,
    recorder: _Recorder | None,
) -> Any:
    """Roll out one episode from its reset observation ``obs``."""
    observations: list[Any] = [obs]
    actions: list[Any] = []
    rewards: list[float] = []
    infos: list[dict[str, Any]] = []
    state: Any = None
    terminated = truncated = False
    while not (terminated or truncated):
        episode_start = np.array([len(actions) == 0])
        batch = np.asarray(obs)[None]
        raw, state = act(batch, state, episode_start)
        action = _single_action(raw, env.action_space)
        obs, reward, terminated, truncated, info = env.step(action)
        if recorder is not None:
            recorder.record()
        observations.append(obs)
        actions.append(action)
        rewards.append(float(reward))
        infos.append(dict(info))
    obs_arr = np.asarray(observations)
    if obs_dtype is not None and np.can_cast(obs_arr.dtype, obs_dtype, casting="same_kind"):
        obs_arr = obs_arr.astype(obs_dtype, copy=False)
    acts = np.asarray(actions)
    rews = np.asarray(rewards, dtype=np.float64)
    info_arr = np.empty(len(infos), dtype=object)
    info_arr[:] = infos
    term = bool(terminated)
    if types is not None:
        return types.TrajectoryWithRew(obs_arr, acts, info_arr, term, rews)
    return Trajectory(obs_arr, acts, info_arr, term, rews)
