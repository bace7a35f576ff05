"""Saving, loading, resuming training, and exporting the policy alone."""

import torch
from stable_baselines3.common.env_util import make_vec_env

from sail_sb3 import SAIL
from sail_sb3.common.policies import LfOPolicy
from sail_sb3.demos import collect_trajectories
from sail_sb3.teachers import scripted_teacher

# Tiny budgets for CI; a real run: total_timesteps=30_000 with the defaults, SMALL dropped.
SMALL = dict(n_random_steps=500, n_steps=500, idm_gradient_steps=20, policy_gradient_steps=20)
demos = collect_trajectories(scripted_teacher("CartPole-v1"), "CartPole-v1", 2)

model = SAIL("MlpPolicy", "CartPole-v1", demonstrations=demos, seed=0, **SMALL)
model.learn(total_timesteps=1_500)
model.save("sail_cartpole")  # sail_cartpole.zip: pi, M, G, D and their optimizers
model.save("sail_cartpole_full", include_buffers=True)  # + I^s and RB, as plain arrays

# Predicting needs nothing else.
model = SAIL.load("sail_cartpole")
action, _ = model.predict([0.0, 0.0, 0.01, 0.0], deterministic=True)

# Resuming needs the environment and the demonstrations again (they are never saved). From a
# zip saved with include_buffers=True training continues with I^s and RB; from one without,
# I^s is empty and the resumed run starts with a new random phase of n_random_steps.
env = make_vec_env("CartPole-v1", n_envs=1, seed=1)
model = SAIL.load("sail_cartpole_full", env=env, demonstrations=demos)
model.learn(total_timesteps=1_500, reset_num_timesteps=False)
print("steps so far:", model.num_timesteps)

# The policy alone, as tensors and plain values: loads with torch.load(weights_only=True).
model.policy.save("sail_policy.pth")
policy = LfOPolicy.load("sail_policy.pth")
torch.load("sail_policy.pth", weights_only=True)  # no pickle code runs
print(policy.predict([0.0, 0.0, 0.01, 0.0], deterministic=True)[0])
