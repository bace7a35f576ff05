"""rl-baselines3-zoo's published hyper-parameters that this package reuses, in one place.

Both the trained teachers' recipes (:data:`sail_sb3.teachers.TEACHER_CONFIGS`) and the
defaults of GAIfO's PPO generator (:data:`sail_sb3.gaifo.gaifo.DEFAULT_PPO_KWARGS`) come from
rl-zoo3's ``hyperparams/*.yml``: an algorithm's defaults do not live in the teachers' recipes,
nor the other way round.
"""

from __future__ import annotations

import dataclasses
from typing import Any

__all__ = ["PPO_CARTPOLE", "LinearSchedule", "ZooRecipe"]


class LinearSchedule:
    """A picklable linear schedule ``progress_remaining -> start * progress_remaining``.

    rl-zoo3's ``lin_<value>`` schedules; works as ``learning_rate`` / ``clip_range`` on every
    supported SB3 version (SB3 calls it with the remaining progress, from 1 down to 0).

    Args:
        start: value at the beginning of training.
    """

    def __init__(self, start: float) -> None:
        self.start = float(start)

    def __call__(self, progress_remaining: float) -> float:
        """Value of the schedule.

        Args:
            progress_remaining: remaining fraction of training, 1 at the start, 0 at the end.

        Returns:
            ``start * progress_remaining``.
        """
        return self.start * float(progress_remaining)

    def __repr__(self) -> str:
        return f"LinearSchedule({self.start})"


@dataclasses.dataclass(frozen=True)
class ZooRecipe:
    """One rl-zoo3 entry: constructor arguments, parallel envs, budget and where it is from.

    Attributes:
        hyperparams: keyword arguments of the SB3 algorithm's constructor.
        n_envs: parallel environments.
        n_timesteps: rl-zoo3's training budget.
        source: the rl-zoo3 file and entry.
    """

    hyperparams: dict[str, Any]
    n_envs: int
    n_timesteps: int
    source: str


#: rl-zoo3's PPO for CartPole-v1: the CartPole teacher's recipe and GAIfO's generator default.
PPO_CARTPOLE = ZooRecipe(
    hyperparams=dict(
        n_steps=32,
        batch_size=256,
        gae_lambda=0.8,
        gamma=0.98,
        n_epochs=20,
        ent_coef=0.0,
        learning_rate=LinearSchedule(1e-3),
        clip_range=LinearSchedule(0.2),
    ),
    n_envs=8,
    n_timesteps=100_000,
    source="rl-zoo3 hyperparams/ppo.yml (CartPole-v1)",
)
