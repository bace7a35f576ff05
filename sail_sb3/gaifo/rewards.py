"""The generator's reward: which function of GAIfO's discriminator the policy maximises.

The discriminator outputs a logit ``L`` with ``D = sigmoid(L)`` the probability that a
transition ``(s, s')`` is the teacher's (``imitation``'s convention). Two rewards are offered,
both increasing in ``D``, so both push the generator towards the teacher's transitions; they
differ in sign, which decides what the length of an episode is worth once episodes may end
early (``allow_variable_horizon=True``):

* ``"gail"``: ``-log(1 - D) = softplus(L) > 0``, ``imitation``'s GAIL reward (GAIL's and
  GAIfO's papers' cost ``log D_policy`` with the sign turned). Every step pays, so the
  generator learns to keep episodes going: right where the teacher survives as long as it can
  (CartPole, Hopper), wrong where it ends them by reaching a goal.
* ``"log-d"``: ``log D = -softplus(-L) < 0`` (the "non-saturating" generator objective of
  GANs). Every step costs, the teacher-like ones least, so the generator learns to end
  episodes: right where the teacher reaches a goal (MountainCar, Acrobot, a maze), wrong where
  ending means failing (it learns to crash).

Neither fits an episode that may end in success or in failure (LunarLander); absorbing
states (Kostrikov et al.'s DAC) would, and ``imitation`` does not implement them.
``benchmarks.gaifo_reward_probe`` measures both on the benchmark envs.
"""

from __future__ import annotations

import functools
from typing import Any

__all__ = ["REWARDS", "check_reward", "gail_trainer_class", "log_d_reward_net"]

#: The rewards :class:`sail_sb3.gaifo.GAIfO` accepts (``reward=``), the first the default.
REWARDS = ("gail", "log-d")


def check_reward(reward: Any) -> str:
    """``reward`` if it names one of :data:`REWARDS`, else a ``ValueError`` naming them."""
    if not isinstance(reward, str) or reward not in REWARDS:
        raise ValueError(f"reward must be one of {list(REWARDS)}, got {reward!r}")
    return reward


@functools.cache
def gail_trainer_class() -> type[Any]:
    """``imitation``'s ``GAIL`` taking a keyword-only ``reward`` (one of :data:`REWARDS`).

    With ``reward="gail"`` it is ``imitation``'s ``GAIL`` unchanged. With ``"log-d"`` the
    generator's environment returns ``log D`` (:func:`log_d_reward_net`) instead; the
    discriminator trains as before, on its logits.
    """
    from imitation.algorithms.adversarial.gail import GAIL

    class RewardedGAIL(GAIL):  # type: ignore[misc]
        def __init__(self, *, reward: str = "gail", **kwargs: Any) -> None:
            # set before GAIL's constructor wraps the environment with ``reward_train``
            self._reward_name = check_reward(reward)
            self._log_d: Any = None
            super().__init__(**kwargs)

        @property
        def reward_train(self) -> Any:
            if self._reward_name == "gail":
                return self._processed_reward
            if self._log_d is None:  # GAIL's constructor has set _processed_reward
                self._log_d = log_d_reward_net(self._processed_reward.base)
            return self._log_d

        @property
        def reward_test(self) -> Any:
            return self.reward_train

    return RewardedGAIL


def log_d_reward_net(logits_net: Any) -> Any:
    """An ``imitation`` ``RewardNet`` returning ``log sigmoid(L)`` of ``logits_net``'s ``L``."""
    return _log_d_class()(logits_net)


@functools.cache
def _log_d_class() -> type[Any]:
    import torch.nn.functional as F
    from imitation.rewards.reward_nets import RewardNet

    class LogDiscriminatorReward(RewardNet):  # type: ignore[misc]
        """``log D`` of a discriminator whose logits ``base`` gives (``D`` = teacher's)."""

        def __init__(self, base: Any) -> None:
            super().__init__(
                observation_space=base.observation_space,
                action_space=base.action_space,
                normalize_images=base.normalize_images,
            )
            self.base = base

        def forward(self, state: Any, action: Any, next_state: Any, done: Any) -> Any:
            return F.logsigmoid(self.base.forward(state, action, next_state, done))

    return LogDiscriminatorReward
