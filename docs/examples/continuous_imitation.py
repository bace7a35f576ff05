"""One set of Pendulum demonstrations, three learners: imitation's BC and GAIL (with the
teacher's actions) and SAIL (observations only), evaluated by SB3 and imitation's tools."""

import numpy as np
from imitation.algorithms import bc
from imitation.algorithms.adversarial.gail import GAIL
from imitation.data import rollout
from imitation.data.wrappers import RolloutInfoWrapper
from imitation.rewards.reward_nets import BasicRewardNet
from imitation.util.util import make_vec_env
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy

from sail_sb3 import SAIL
from sail_sb3.teachers import load_teacher

rng = np.random.default_rng(0)
venv = make_vec_env(
    "Pendulum-v1", n_envs=1, rng=rng, post_wrappers=[lambda env, _: RolloutInfoWrapper(env)]
)
teacher = load_teacher("Pendulum-v1", kind="scripted")
trajectories = rollout.rollout(teacher, venv, rollout.make_sample_until(min_episodes=2), rng=rng)
transitions = rollout.flatten_trajectories(trajectories)  # Box actions, shape (N, 1)

# Tiny budgets for CI. Real runs: BC 10 epochs; GAIL 500k+ env steps; SAIL 50k+ env steps
# with 4 demonstrations (see the Benchmarks page).
bc_learner = bc.BC(
    observation_space=venv.observation_space,
    action_space=venv.action_space,
    demonstrations=transitions,
    rng=rng,
)
bc_learner.train(n_epochs=1)

gail_learner = GAIL(
    demonstrations=transitions,
    demo_batch_size=64,
    venv=venv,
    gen_algo=PPO("MlpPolicy", venv, n_steps=256, batch_size=64, seed=0),
    reward_net=BasicRewardNet(venv.observation_space, venv.action_space),
)
gail_learner.train(total_timesteps=512)

sail = SAIL(
    "MlpPolicy",
    venv,
    demonstrations=trajectories,  # the same trajectories; SAIL never reads their actions
    n_random_steps=600,
    n_steps=200,
    idm_gradient_steps=20,
    policy_gradient_steps=20,
    seed=0,
).learn(1_000)

for name, policy in [("BC", bc_learner.policy), ("GAIL", gail_learner.policy), ("SAIL", sail)]:
    reward, _ = evaluate_policy(policy, venv, n_eval_episodes=2)
    trajs = rollout.generate_trajectories(policy, venv, rollout.make_min_episodes(1), rng=rng)
    print(f"{name}: mean reward {reward:.1f}, action shape {trajs[0].acts.shape[1:]}")
