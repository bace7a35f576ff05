"""Demonstrations from imitation: rollouts, TrajectoryWithRew, Transitions, saved datasets."""

import numpy as np
from imitation.data import rollout, serialize
from imitation.data.wrappers import RolloutInfoWrapper
from imitation.util.util import make_vec_env

from sail_sb3 import SAIL
from sail_sb3.demos import load_demonstrations
from sail_sb3.teachers import load_teacher

# Tiny budgets for CI; a real run: min_episodes=10-25, total_timesteps=30_000, SMALL dropped.
SMALL = dict(n_random_steps=500, n_steps=500, idm_gradient_steps=20, policy_gradient_steps=20)
rng = np.random.default_rng(0)

venv = make_vec_env(
    "CartPole-v1", n_envs=1, rng=rng, post_wrappers=[lambda env, _: RolloutInfoWrapper(env)]
)
teacher = load_teacher("CartPole-v1")

# imitation's own collection: a list of TrajectoryWithRew.
trajectories = rollout.rollout(
    teacher, venv, rollout.make_sample_until(min_episodes=2), rng=rng, unwrap=False
)

# Each of these is a valid `demonstrations=` argument; the actions in them are never read.
serialize.save("cartpole_demos", trajectories)  # HuggingFace datasets directory
sources = {
    "trajectories": trajectories,
    "transitions": rollout.flatten_trajectories(trajectories),  # imitation Transitions
    "saved directory": "cartpole_demos",
}
for name, source in sources.items():
    demos = load_demonstrations(source, observation_space=venv.observation_space)
    print(f"{name}: {demos.n_trajectories} trajectories, {demos.n_transitions} transitions")

model = SAIL("MlpPolicy", "CartPole-v1", demonstrations="cartpole_demos", seed=0, **SMALL)
model.learn(total_timesteps=1_500)
