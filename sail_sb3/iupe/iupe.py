"""IUPE: Imitating Unknown Policies via Exploration (Gavenski et al., 2020).

Iterated BCO with softmax sampling of the labels and of the rollout actions, and a goal-aware
filter: only student episodes that reached the goal feed the inverse model.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.type_aliases import GymEnv

from sail_sb3.common.buffers import StudentTrajectory
from sail_sb3.common.lfo import LfOAlgorithm
from sail_sb3.common.policies import LfOPolicy
from sail_sb3.iupe.goals import GoalFn, goal_for


class IUPE(LfOAlgorithm):
    """Imitating Unknown Policies via Exploration.

    Args:
        policy: policy class or name (``"MlpPolicy"``).
        env: env id, gymnasium env or VecEnv (``Box`` observations, ``Discrete`` or bounded
            ``Box`` actions).
        demonstrations: teacher demonstrations in any form
            :func:`sail_sb3.demos.load_demonstrations` accepts (actions never read).
        goal_fn: goal-aware function ``StudentTrajectory -> bool``; ``None`` takes the shipped
            one for the environment (:data:`sail_sb3.iupe.goals.GOALS`).
        sample_labels: label with draws from M's distribution (IUPE's softmax exploration).
        stochastic_rollouts: sample rollout actions from pi (IUPE's exploration).
        **kwargs: the shared LfO arguments of :class:`sail_sb3.common.lfo.LfOAlgorithm`.
    """

    def __init__(
        self,
        policy: str | type[LfOPolicy],
        env: GymEnv | str | None = None,
        demonstrations: Any = None,
        *,
        goal_fn: GoalFn | None = None,
        sample_labels: bool = True,
        stochastic_rollouts: bool = True,
        **kwargs: Any,
    ) -> None:
        if goal_fn is not None and not callable(goal_fn):
            raise TypeError(f"goal_fn must be callable, got {type(goal_fn).__name__}")
        self.goal_fn = goal_fn
        super().__init__(
            policy,
            env,
            demonstrations,
            sample_labels=sample_labels,
            stochastic_rollouts=stochastic_rollouts,
            **kwargs,
        )

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "goal_fn"]

    def _goal(self) -> GoalFn:
        if self.goal_fn is not None:
            return self.goal_fn
        assert self.env is not None
        env_id = self.env.get_attr("spec")[0].id if self.env.get_attr("spec")[0] else ""
        return goal_for(env_id)

    def _select_transitions(self, trajectories: list[StudentTrajectory]) -> list[np.ndarray]:
        goal = self._goal()
        return [np.full(len(t), bool(goal(t))) for t in trajectories]
