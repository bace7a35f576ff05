"""An imitation workflow: teacher rollouts -> learner -> evaluation, on CartPole."""

import numpy as np
from imitation.algorithms.adversarial.gail import GAIL
from imitation.data import rollout
from imitation.data.wrappers import RolloutInfoWrapper
from imitation.rewards.reward_nets import BasicRewardNet
from imitation.util.util import make_vec_env
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy

from sail_sb3.teachers import load_teacher

rng = np.random.default_rng(0)
venv = make_vec_env(
    "CartPole-v1", n_envs=1, rng=rng, post_wrappers=[lambda env, _: RolloutInfoWrapper(env)]
)
teacher = load_teacher("CartPole-v1")
trajectories = rollout.rollout(teacher, venv, rollout.make_sample_until(min_episodes=2), rng=rng)
transitions = rollout.flatten_trajectories(trajectories)

learner = GAIL(
    demonstrations=transitions,
    demo_batch_size=64,
    venv=venv,
    allow_variable_horizon=True,  # CartPole episodes end early
    gen_algo=PPO("MlpPolicy", venv, n_steps=256, batch_size=64, seed=0),
    reward_net=BasicRewardNet(venv.observation_space, venv.action_space),
)
learner.train(total_timesteps=512)  # tiny, for CI; ~300_000 for a real CartPole run

reward, _ = evaluate_policy(learner.policy, venv, n_eval_episodes=3)
print(f"mean reward {reward:.1f}")
