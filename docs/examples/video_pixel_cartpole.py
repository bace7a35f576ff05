"""Learning from video: SAIL with a CnnPolicy on PixelCartPole-v1, from recorded teacher videos."""

from pathlib import Path

import gymnasium as gym
from stable_baselines3.common.evaluation import evaluate_policy

import sail_sb3  # noqa: F401  registers PixelCartPole-v1, MovingDot-v0, PixelMiniGrid-*
from sail_sb3 import SAIL
from sail_sb3.demos import collect_trajectories, load_demonstrations
from sail_sb3.envs.pixels import FrameProcessing
from sail_sb3.teachers import load_teacher

# 1. Record teacher episodes as video files (what `sail-sb3 collect --video` does): the
#    scripted CartPole controller acts on the hidden state while the frames are rendered.
env = gym.make("PixelCartPole-v1")  # 64x64 grayscale, 4 stacked frames, action repeat 2
collect_trajectories(load_teacher("PixelCartPole-v1"), env, 2, video_dir="videos")
print(sorted(p.name for p in Path("videos").iterdir()))

# 2. Videos -> observations: resize, grayscale and stack exactly as the env does. A model
#    given a directory of videos uses its env's FrameProcessing by itself; by hand:
frames = FrameProcessing(size=(64, 64), grayscale=True, n_stack=4)
demos = load_demonstrations("videos", observation_space=env.observation_space, frames=frames)
print(len(demos.observations), demos.observations[0].shape, demos.observations[0].dtype)

# 3. SAIL on pixels. Tiny budgets for CI; a real run: 25 videos, total_timesteps=300_000, and
#    the images profile's settings (python -m benchmarks.run --profile images).
SMALL = dict(n_random_steps=400, n_steps=200, idm_gradient_steps=10, policy_gradient_steps=10)
model = SAIL("CnnPolicy", "PixelCartPole-v1", demonstrations="videos", seed=0, **SMALL)
print(model.observation_space, model.idm_buffer.obs.dtype)  # (4, 64, 64) uint8: transposed
model.learn(total_timesteps=800)
mean, std = evaluate_policy(model, model.env, n_eval_episodes=2)
print(f"return {mean:.1f} +- {std:.1f}")
