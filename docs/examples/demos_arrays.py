"""Demonstrations without imitation: .npz files and observation-only arrays (e.g. videos)."""

import numpy as np

from sail_sb3 import SAIL
from sail_sb3.demos import (
    collect_trajectories,
    load_demonstrations,
    observation_only,
    save_demonstrations,
)
from sail_sb3.teachers import scripted_teacher

# Tiny budgets for CI; a real run: 10-25 demonstrations, total_timesteps=30_000, SMALL dropped.
SMALL = dict(n_random_steps=500, n_steps=500, idm_gradient_steps=20, policy_gradient_steps=20)

# Any teacher with SB3's predict() works; here the scripted CartPole controller.
trajectories = collect_trajectories(scripted_teacher("CartPole-v1"), "CartPole-v1", 2)

# 1. A saved .npz dataset (format in the sail_sb3.demos API page).
save_demonstrations(trajectories, "cartpole_demos.npz")
demos = load_demonstrations("cartpole_demos.npz")
print(demos.n_trajectories, "trajectories,", demos.n_transitions, "transitions")

# 2. What np.savez(path, *episodes) writes: one array per episode, no actions at all.
np.savez("episodes.npz", *[t.obs for t in trajectories])
print(load_demonstrations("episodes.npz").n_transitions, "transitions from episodes.npz")

# 3. Observation-only arrays, e.g. video frames turned into state vectors by some encoder.
#    Each episode is a (T_i + 1, *obs_shape) array; nothing else is needed.
episodes = [np.asarray(t.obs, dtype=np.float32) for t in trajectories]
model = SAIL("MlpPolicy", "CartPole-v1", demonstrations=episodes, seed=0, **SMALL)
model.learn(total_timesteps=1_500)

# observation_only() wraps such arrays in imitation's Trajectory type (NaN actions) when
# imitation is installed, so they flow through imitation's tooling too.
video_trajs = observation_only(episodes, terminal=True)
save_demonstrations(video_trajs, "video_demos.npz")
print(load_demonstrations("video_demos.npz").obs_shape)
