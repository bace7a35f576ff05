"""GAIfO today: imitation's GAIL with a state-only reward net D(s, s')."""

import dataclasses

import numpy as np
from imitation.algorithms.adversarial.gail import GAIL
from imitation.data import rollout
from imitation.data.wrappers import RolloutInfoWrapper
from imitation.rewards.reward_nets import BasicRewardNet
from imitation.util.util import make_vec_env
from stable_baselines3 import PPO

from sail_sb3.demos import observation_only
from sail_sb3.teachers import load_teacher

rng = np.random.default_rng(0)
venv = make_vec_env(
    "CartPole-v1", n_envs=1, rng=rng, post_wrappers=[lambda env, _: RolloutInfoWrapper(env)]
)
teacher = load_teacher("CartPole-v1")
trajectories = rollout.rollout(teacher, venv, rollout.make_sample_until(min_episodes=2), rng=rng)

# Keep the observations only. imitation's adversarial trainer evaluates log pi(a|s) on the
# demonstration actions even when the reward net ignores them, so observation_only()'s NaN
# actions are replaced by a placeholder action 0 here: the state-only reward net never reads it.
state_only = observation_only([t.obs for t in trajectories])
transitions = rollout.flatten_trajectories(
    [dataclasses.replace(t, acts=np.zeros(len(t.acts), dtype=np.int64)) for t in state_only]
)

reward_net = BasicRewardNet(
    venv.observation_space, venv.action_space, use_state=True, use_action=False, use_next_state=True
)
learner = GAIL(
    demonstrations=transitions,
    demo_batch_size=64,
    venv=venv,
    reward_net=reward_net,
    allow_variable_horizon=True,  # CartPole episodes end early
    gen_algo=PPO("MlpPolicy", venv, n_steps=256, batch_size=64, seed=0),
)
learner.train(total_timesteps=512)  # tiny, for CI; ~300_000 for a real CartPole run
