"""BCO: Behavioural Cloning from Observation (Torabi, Warnell, Stone, 2018).

Random transitions -> inverse dynamics model -> label the teacher's state pairs (argmax) ->
behavioural cloning. ``alpha > 0`` gives BCO(alpha): after the first round, each iteration
rolls the policy out for ``alpha x n_random_steps`` environment steps and feeds every new
transition to the inverse model. It is the shared LfO loop with nothing added.
"""

from __future__ import annotations

import math
from typing import Any

from stable_baselines3.common.type_aliases import GymEnv

from sail_sb3.common.lfo import LfOAlgorithm
from sail_sb3.common.policies import LfOPolicy


class BCO(LfOAlgorithm):
    """Behavioural Cloning from Observation, BCO(alpha).

    Args:
        policy: policy class or name (``"MlpPolicy"``).
        env: env id, gymnasium env or VecEnv (``Box`` observations, ``Discrete`` or bounded
            ``Box`` actions).
        demonstrations: teacher demonstrations in any form
            :func:`sail_sb3.demos.load_demonstrations` accepts (actions never read).
        alpha: post-demonstration interaction ratio; ``0`` is plain BCO (one round, the
            budget beyond the random phase is not used).
        sample_labels: label with draws from M's distribution instead of BCO's mode (argmax).
        stochastic_rollouts: sample rollout actions instead of acting with pi's mode.
        **kwargs: the shared LfO arguments of :class:`sail_sb3.common.lfo.LfOAlgorithm`.
    """

    def __init__(
        self,
        policy: str | type[LfOPolicy],
        env: GymEnv | str | None = None,
        demonstrations: Any = None,
        *,
        alpha: float = 0.0,
        sample_labels: bool = False,
        stochastic_rollouts: bool = False,
        **kwargs: Any,
    ) -> None:
        if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or alpha < 0:
            raise ValueError(f"alpha must be a non-negative number, got {alpha!r}")
        self.alpha = float(alpha)
        super().__init__(
            policy,
            env,
            demonstrations,
            sample_labels=sample_labels,
            stochastic_rollouts=stochastic_rollouts,
            **kwargs,
        )
        if self.alpha > 0 and self.env is not None:
            n_random = self._n_random()
            self.n_steps = max(1, math.ceil(self.alpha * n_random / self.env.num_envs))

    def _wants_rollouts(self) -> bool:
        return self.alpha > 0
