"""An imitation workflow: teacher rollouts -> learner -> evaluation, on CartPole."""

import numpy as np
from imitation.algorithms import bc
from imitation.data import rollout
from imitation.data.wrappers import RolloutInfoWrapper
from imitation.util.util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sail_sb3.teachers import load_teacher

rng = np.random.default_rng(0)
venv = make_vec_env(
    "CartPole-v1", n_envs=1, rng=rng, post_wrappers=[lambda env, _: RolloutInfoWrapper(env)]
)
teacher = load_teacher("CartPole-v1")
trajectories = rollout.rollout(teacher, venv, rollout.make_sample_until(min_episodes=2), rng=rng)
transitions = rollout.flatten_trajectories(trajectories)

learner = bc.BC(
    observation_space=venv.observation_space,
    action_space=venv.action_space,
    demonstrations=transitions,
    rng=rng,
)
learner.train(n_epochs=1)  # tiny, for CI; 10 epochs on 10 demonstrations for a real run

reward, _ = evaluate_policy(learner.policy, venv, n_eval_episodes=3)
print(f"mean reward {reward:.1f}")
