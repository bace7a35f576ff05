"""The evaluation protocol every number of ``sail_sb3`` uses.

* **AER**: mean (and std) of the episodic return over ``n_episodes`` episodes (100 by default),
  computed with Stable-Baselines3's :func:`~stable_baselines3.common.evaluation.evaluate_policy`.
* **P** (Performance, the paper's Eq. 3): ``(AER - random) / (teacher - random)``, where the
  random policy's and the teacher's returns are measured with this same protocol. ``P = 1`` is
  the teacher, ``P = 0`` a uniform-random policy; ``P > 1`` beats the teacher.

Evaluation episodes are seeded from :data:`EVAL_SEED` upwards. Training code in this package
(demonstration collection, random exploration, rollouts) uses seeds below
:data:`EVAL_SEED`, so evaluation always happens on seeds never seen in training.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from sail_sb3.common.compat import resolve_env_id, versions
from sail_sb3.seeds import EVAL_SEED as EVAL_SEED  # re-exported: defined with the seed ranges

#: Default number of evaluation episodes.
N_EVAL_EPISODES = 100


@dataclasses.dataclass(frozen=True)
class EvaluationResult:
    """Outcome of :func:`evaluate`.

    Attributes:
        env_id: the gymnasium id the episodes ran on.
        mean_return: AER, the mean episodic return.
        std_return: standard deviation of the episodic returns.
        returns: every episode's return, in completion order.
        lengths: every episode's length.
        seed: the first evaluation seed.
        deterministic: whether actions were taken greedily.
        versions: package versions in effect (see :func:`sail_sb3.common.compat.versions`).
    """

    env_id: str
    mean_return: float
    std_return: float
    returns: tuple[float, ...]
    lengths: tuple[int, ...]
    seed: int
    deterministic: bool
    versions: dict[str, str]

    @property
    def n_episodes(self) -> int:
        """Number of evaluated episodes."""
        return len(self.returns)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable view."""
        return dataclasses.asdict(self)


class RandomPolicy:
    """Uniform-random actions, seeded; the ``P = 0`` reference.

    Args:
        action_space: the environment's action space.
        seed: seed of the sampling generator.
    """

    def __init__(self, action_space: gym.spaces.Space, seed: int = EVAL_SEED) -> None:
        self.action_space = action_space
        self.action_space.seed(seed)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, None]:
        """Sample one action per observation in the batch."""
        n = len(observation)
        return np.array([self.action_space.sample() for _ in range(n)]), None


class EpisodeSeeds(gym.Wrapper):
    """Reset episode ``k`` of this env with seed ``first + k * stride``, whatever reset is given.

    Args:
        env: the environment.
        first: seed of the first episode.
        stride: seed increment between consecutive episodes.
    """

    def __init__(self, env: gym.Env, first: int, stride: int = 1) -> None:
        super().__init__(env)
        self._next, self._stride = first, stride

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        seed, self._next = self._next, self._next + self._stride
        self.env.action_space.seed(seed)
        return self.env.reset(seed=seed, options=options)


def make_eval_env(env_id: str, n_envs: int = 1, seed: int = EVAL_SEED) -> VecEnv:
    """A ``DummyVecEnv`` whose sub-env ``j`` resets with seeds ``seed + j``, ``seed + j + n_envs``,
    ... so with one env, episode ``i`` is seeded ``seed + i``.

    Each sub-env is wrapped in SB3's ``Monitor`` (outermost), so ``evaluate_policy`` and
    ``EvalCallback`` read the true episode returns and lengths."""
    from stable_baselines3.common.monitor import Monitor

    env_id = resolve_env_id(env_id)

    def make(j: int) -> Any:
        return lambda: Monitor(EpisodeSeeds(gym.make(env_id), seed + j, n_envs))

    return DummyVecEnv([make(j) for j in range(n_envs)])


def evaluate(
    model: Any,
    env_id: str,
    *,
    n_episodes: int = N_EVAL_EPISODES,
    seed: int = EVAL_SEED,
    deterministic: bool = True,
    n_envs: int = 1,
) -> EvaluationResult:
    """AER of ``model`` on ``env_id`` over ``n_episodes`` held-out episodes.

    Args:
        model: anything with SB3's ``predict(obs, state, episode_start, deterministic)``: an SB3
            or ``sail_sb3`` model, a policy, a teacher, :class:`RandomPolicy`. A teacher with a
            ``bind_env(env)`` method (the privileged teachers of the pixel envs, which act on
            the env's hidden state) is bound to the evaluation env first.
        env_id: environment id (resolved with :func:`~sail_sb3.common.compat.resolve_env_id`).
        n_episodes: number of evaluation episodes.
        seed: first evaluation seed; must be at least :data:`EVAL_SEED`.
        deterministic: greedy actions (the default) or sampled ones.
        n_envs: number of parallel evaluation environments.

    Returns:
        An :class:`EvaluationResult`.

    Raises:
        ValueError: on a non-positive ``n_episodes`` or ``n_envs``, or a ``seed`` below
            :data:`EVAL_SEED` (it could overlap training seeds).
    """
    if not isinstance(n_episodes, int) or n_episodes <= 0:
        raise ValueError(f"n_episodes must be a positive integer, got {n_episodes!r}")
    if not isinstance(n_envs, int) or n_envs <= 0:
        raise ValueError(f"n_envs must be a positive integer, got {n_envs!r}")
    if seed < EVAL_SEED:
        raise ValueError(
            f"evaluation seed {seed} is below EVAL_SEED={EVAL_SEED}: it may overlap the seeds "
            "used in training"
        )
    venv = make_eval_env(env_id, n_envs=n_envs, seed=seed)
    if callable(getattr(model, "bind_env", None)):  # a privileged teacher (pixel envs)
        if n_envs != 1:
            venv.close()
            raise ValueError(f"{model!r} acts on its env's hidden state: evaluate it with n_envs=1")
        model = model.bind_env(venv.envs[0])  # type: ignore[attr-defined]
    try:
        returns, lengths = evaluate_policy(
            model,
            venv,
            n_eval_episodes=n_episodes,
            deterministic=deterministic,
            return_episode_rewards=True,
            warn=False,
        )
    finally:
        venv.close()
    rets = np.asarray(returns, dtype=np.float64)
    return EvaluationResult(
        env_id=resolve_env_id(env_id),
        mean_return=float(rets.mean()),
        std_return=float(rets.std()),
        returns=tuple(float(r) for r in rets),
        lengths=tuple(int(n) for n in lengths),  # type: ignore[union-attr]
        seed=seed,
        deterministic=deterministic,
        versions=versions(),
    )


def performance(aer: float, random_return: float, teacher_return: float) -> float:
    """The paper's Performance P = (AER - random) / (teacher - random).

    Raises:
        ValueError: if ``teacher_return == random_return`` (P is undefined) or an input is not
            finite.
    """
    values = np.array([aer, random_return, teacher_return], dtype=np.float64)
    if not np.all(np.isfinite(values)):
        raise ValueError(
            f"returns must be finite, got aer={aer}, random={random_return}, "
            f"teacher={teacher_return}"
        )
    if teacher_return == random_return:
        raise ValueError(f"P is undefined: teacher return equals random return ({aer})")
    return float((aer - random_return) / (teacher_return - random_return))


@dataclasses.dataclass(frozen=True)
class PerformanceResult:
    """AER and P of a model, with the references they were computed from.

    Attributes:
        model: evaluation of the model.
        random: evaluation of the uniform-random policy, same protocol.
        teacher: evaluation of the teacher, same protocol.
        performance: P.
    """

    model: EvaluationResult
    random: EvaluationResult
    teacher: EvaluationResult
    performance: float

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable view."""
        return dataclasses.asdict(self)


def random_return(
    env_id: str, *, n_episodes: int = N_EVAL_EPISODES, seed: int = EVAL_SEED
) -> EvaluationResult:
    """Evaluate the uniform-random policy on ``env_id`` with the standard protocol."""
    space = gym.make(resolve_env_id(env_id)).action_space
    return evaluate(
        RandomPolicy(space, seed=seed),
        env_id,
        n_episodes=n_episodes,
        seed=seed,
        deterministic=False,
    )


def evaluate_performance(
    model: Any,
    env_id: str,
    teacher: Any,
    *,
    n_episodes: int = N_EVAL_EPISODES,
    seed: int = EVAL_SEED,
    deterministic: bool = True,
    references: tuple[EvaluationResult, EvaluationResult] | None = None,
) -> PerformanceResult:
    """AER and P of ``model``, measuring the random and teacher references the same way.

    Args:
        model: the model to evaluate (anything with SB3's ``predict``).
        env_id: environment id.
        teacher: the teacher the demonstrations came from (anything with ``predict``).
        n_episodes: evaluation episodes for each of model, random policy and teacher.
        seed: first evaluation seed (at least :data:`EVAL_SEED`).
        deterministic: greedy actions for the model (the teacher is always greedy).
        references: already measured ``(random, teacher)`` evaluations to reuse.
    """
    if references is None:
        references = (
            random_return(env_id, n_episodes=n_episodes, seed=seed),
            evaluate(teacher, env_id, n_episodes=n_episodes, seed=seed),
        )
    rand, teach = references
    result = evaluate(model, env_id, n_episodes=n_episodes, seed=seed, deterministic=deterministic)
    p = performance(result.mean_return, rand.mean_return, teach.mean_return)
    return PerformanceResult(model=result, random=rand, teacher=teach, performance=p)
