"""The README's Usage snippet with a short budget, run inside a fresh install of the wheel.

Usage: python usage_smoke.py EXTRAS   (EXTRAS: "", "box2d", "mujoco", "imitation,box2d" or
"video,minigrid")

Checks what a pip user meets: the shipped (trained) teacher is found outside a checkout, SAIL
trains, saves, loads and is evaluated; with box2d LunarLander runs, with mujoco
InvertedPendulum; with imitation, Acrobot demonstrations (which crash gymnasium 0.29 under
numpy 2) are collected and imitation's BC trains on them; with video and minigrid, PixelCartPole
teacher videos are recorded and SAIL's CnnPolicy trains on them, and the MiniGrid teacher runs.
"""

from __future__ import annotations

import sys
import tempfile
import warnings
from pathlib import Path

import sail_sb3
from sail_sb3 import SAIL
from sail_sb3.demos import collect_trajectories
from sail_sb3.evaluation import evaluate_performance
from sail_sb3.teachers import load_teacher

extras = set(filter(None, sys.argv[1].split(","))) if len(sys.argv) > 1 else set()
assert "site-packages" in sail_sb3.__file__, f"not the installed package: {sail_sb3.__file__}"

with warnings.catch_warnings():
    warnings.simplefilter("error", UserWarning)  # a scripted fallback would warn: fail instead
    teacher = load_teacher("CartPole-v1")  # the shipped PPO teacher
assert type(teacher).__name__ == "PPO", type(teacher)
demos = collect_trajectories(teacher, "CartPole-v1", 2)
model = SAIL(
    "MlpPolicy",
    "CartPole-v1",
    demonstrations=demos,
    seed=0,
    n_random_steps=500,
    n_steps=256,
    idm_gradient_steps=20,
    policy_gradient_steps=20,
)
model.learn(total_timesteps=1_000)
with tempfile.TemporaryDirectory() as tmp:
    model.save(Path(tmp) / "sail_cartpole")
    model = SAIL.load(Path(tmp) / "sail_cartpole")
result = evaluate_performance(model, "CartPole-v1", teacher, n_episodes=2)
print(f"CartPole: P {result.performance:.2f} (teacher {type(teacher).__name__})")

if "box2d" in extras:
    lander = load_teacher("LunarLander")
    assert type(lander).__name__ == "DQN", type(lander)
    print(f"LunarLander: {len(collect_trajectories(lander, 'LunarLander', 1)[0].acts)} steps")

if "mujoco" in extras:
    pendulum = load_teacher("InvertedPendulum", kind="scripted")
    steps = len(collect_trajectories(pendulum, "InvertedPendulum", 1)[0].acts)
    assert steps == 1000, steps  # the scripted teacher balances for the whole episode
    print(f"InvertedPendulum: {steps} steps")

if "imitation" in extras:
    import gymnasium as gym
    import numpy as np
    from imitation.algorithms import bc
    from imitation.data import rollout

    trajs = collect_trajectories(load_teacher("Acrobot-v1"), "Acrobot-v1", 2)
    env = gym.make("Acrobot-v1")
    learner = bc.BC(
        observation_space=env.observation_space,
        action_space=env.action_space,
        demonstrations=rollout.flatten_trajectories(trajs),
        rng=np.random.default_rng(0),
    )
    learner.train(n_batches=10)
    print(f"Acrobot: {len(trajs)} demonstrations, imitation's BC trained on them")
if "video" in extras:
    import gymnasium as gym
    import numpy as np

    with tempfile.TemporaryDirectory() as tmp:
        env = gym.make("PixelCartPole-v1")
        online = collect_trajectories(load_teacher("PixelCartPole-v1"), env, 1, video_dir=tmp)
        pixel = SAIL(
            "CnnPolicy",
            "PixelCartPole-v1",
            demonstrations=tmp,
            seed=0,
            n_random_steps=200,
            n_steps=100,
            idm_gradient_steps=2,
            policy_gradient_steps=2,
        )
        frames = pixel.demonstrations.observations[0]
        np.testing.assert_array_equal(frames, online[0].obs.transpose(0, 3, 1, 2))
        pixel.learn(total_timesteps=400)
    print(f"PixelCartPole: a {len(frames)}-frame video read back exactly; SAIL CnnPolicy trained")

if "minigrid" in extras:
    trajs = collect_trajectories(
        load_teacher("PixelMiniGrid-DoorKey-5x5-v0"), "PixelMiniGrid-DoorKey-5x5-v0", 1
    )
    assert trajs[0].terminal, "the shortest-path teacher reaches the goal"
    print(f"PixelMiniGrid-DoorKey-5x5: {len(trajs[0].acts)} teacher steps to the goal")
print("usage smoke test passed")
