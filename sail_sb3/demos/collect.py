"""Collection: :func:`collect_trajectories` rolls out a teacher on seeds below the evaluation
seeds (:mod:`sail_sb3.seeds`)."""

from __future__ import annotations

from collections.abc import Callable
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
) -> list[Any]:
    """Roll out ``n_trajectories`` complete episodes of ``teacher`` on ``env``.

    Episode ``i`` starts from ``env.reset(seed=seed + i)`` (and ``env.action_space`` is seeded
    with ``seed``), so collection is repeatable for a deterministic teacher and never touches the
    evaluation seeds (:data:`sail_sb3.evaluation.EVAL_SEED` and up). A stochastic SB3 teacher
    (``deterministic=False``) samples with torch's global generator: seed it for repeatability.
    Episodes run until the environment terminates or truncates them (use an env with a time
    limit).

    Args:
        teacher: an SB3 model, an SB3 policy, anything with SB3's
            ``predict(obs, state, episode_start, deterministic)``, or a plain callable mapping a
            batch of observations ``(1, *obs_shape)`` to a batch of actions.
        env: an environment id (resolved with :func:`~sail_sb3.common.compat.resolve_env_id`;
            the env is created and closed here) or a gymnasium ``Env`` (left open).
        n_trajectories: number of episodes, at least 1.
        seed: seed of the first episode, non-negative; ``seed + n_trajectories`` must not
            exceed ``EVAL_SEED``.
        deterministic: passed to ``predict`` (greedy actions by default).
        progress_bar: show a tqdm progress bar over episodes.

    Returns:
        One trajectory per episode, with ``obs``, ``acts``, ``infos``, ``rews`` and
        ``terminal`` (``True`` if the episode terminated, ``False`` if truncated):
        ``imitation.data.types.TrajectoryWithRew`` when ``imitation`` is installed, else
        :class:`Trajectory`.

    Raises:
        ValueError: on a non-positive ``n_trajectories``, a negative ``seed``, seeds reaching
            ``EVAL_SEED``, or actions of the wrong shape.
        DemonstrationError: if the environment's observation space is not a ``Box``.
        TypeError: if ``teacher`` or ``env`` has an unsupported type.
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
    act = _act_function(teacher, deterministic)
    if isinstance(env, str):
        environment = gym.make(resolve_env_id(env))
        owned = True
    elif isinstance(env, gym.Env):
        environment, owned = env, False
    else:
        raise TypeError(f"env must be an environment id or a gymnasium.Env, got {type(env)}")
    try:
        _check_space(environment.observation_space)
        return _collect(environment, act, int(n_trajectories), int(seed), progress_bar)
    finally:
        if owned:
            environment.close()


def _collect(
    env: gym.Env,
    act: Callable[..., tuple[Any, Any]],
    n_trajectories: int,
    seed: int,
    progress_bar: bool,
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
            out.append(types.TrajectoryWithRew(obs_arr, acts, info_arr, term, rews))
        else:
            out.append(Trajectory(obs_arr, acts, info_arr, term, rews))
    return out
