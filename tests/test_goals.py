"""IUPE's goal-aware functions of the continuous environments, on real episodes."""

from __future__ import annotations

import numpy as np
import pytest

from sail_sb3.common.buffers import StudentTrajectory
from sail_sb3.common.compat import make_env, mujoco_available, resolve_env_id
from sail_sb3.evaluation import EVAL_SEED, RandomPolicy
from sail_sb3.iupe.goals import (
    GOALS,
    goal_for,
    inverted_pendulum_goal,
    lunar_lander_goal,
    mountain_car_continuous_goal,
    pendulum_goal,
)
from sail_sb3.teachers import scripted_teacher

CONTINUOUS_ENVS = ["Pendulum-v1", "MountainCarContinuous-v0", "LunarLanderContinuous"]

requires_mujoco = pytest.mark.skipif(
    not mujoco_available(),
    reason="needs the optional 'mujoco' package: pip install \"sail-sb3[mujoco]\"",
)


def _episode(policy, env_id: str, seed: int) -> StudentTrajectory:
    env = make_env(env_id)
    obs, _ = env.reset(seed=seed)
    observations, actions, ret = [obs], [], 0.0
    while True:
        action, _ = policy.predict(obs[None])
        obs, reward, terminated, truncated, _ = env.step(action[0])
        observations.append(obs)
        actions.append(action[0])
        ret += float(reward)
        if terminated or truncated:
            break
    env.close()
    return StudentTrajectory(np.stack(observations), np.stack(actions), ret, bool(terminated))


def test_goals_are_keyed_by_canonical_name() -> None:
    assert GOALS["Pendulum-v1"] is pendulum_goal
    assert GOALS["MountainCarContinuous-v0"] is mountain_car_continuous_goal
    assert GOALS["LunarLanderContinuous"] is lunar_lander_goal
    assert goal_for(resolve_env_id("LunarLanderContinuous")) is lunar_lander_goal
    assert goal_for("LunarLanderContinuous") is lunar_lander_goal
    assert GOALS["InvertedPendulum"] is inverted_pendulum_goal
    for env_id in ("InvertedPendulum", "InvertedPendulum-v4", "InvertedPendulum-v5"):
        assert goal_for(env_id) is inverted_pendulum_goal


@pytest.mark.parametrize("name", CONTINUOUS_ENVS)
def test_teacher_episodes_reach_the_goal_random_ones_do_not(name: str) -> None:
    teacher = scripted_teacher(name)
    goal = goal_for(name)
    for seed in range(EVAL_SEED, EVAL_SEED + 3):
        assert goal(_episode(teacher, name, seed)), seed
    random = RandomPolicy(make_env(name).action_space, seed=0)
    assert not goal(_episode(random, name, EVAL_SEED))


def test_pendulum_goal_needs_the_final_steps_upright() -> None:
    def traj(cos: list[float]) -> StudentTrajectory:
        obs = np.array([[c, np.sqrt(1 - c * c), 0.0] for c in cos])
        return StudentTrajectory(obs, np.zeros((len(obs) - 1, 1)), 0.0, False)

    assert pendulum_goal(traj([-1.0] * 50 + [0.99] * 10))
    assert not pendulum_goal(traj([-1.0] * 50 + [0.99] * 9 + [0.5]))  # swinging past
    assert not pendulum_goal(traj([0.99] * 50 + [0.8] * 10))
    assert pendulum_goal(traj([0.99] * 3))  # shorter than final_steps: all of it


def test_mountain_car_continuous_goal_is_the_flag() -> None:
    def traj(position: float) -> StudentTrajectory:
        obs = np.array([[-0.5, 0.0], [position, 0.01]])
        return StudentTrajectory(obs, np.zeros((1, 1)), 0.0, position >= 0.45)

    assert mountain_car_continuous_goal(traj(0.45))
    assert not mountain_car_continuous_goal(traj(0.44))


def test_inverted_pendulum_goal_is_the_full_episode() -> None:
    def traj(length: int, terminated: bool) -> StudentTrajectory:
        obs = np.zeros((length + 1, 4))
        return StudentTrajectory(obs, np.zeros((length, 1)), float(length), terminated)

    assert inverted_pendulum_goal(traj(1000, False))  # truncated by the time limit
    assert not inverted_pendulum_goal(traj(1000, True))  # fell on the last step
    assert not inverted_pendulum_goal(traj(999, False))  # cut short (a shorter limit)
    assert not inverted_pendulum_goal(traj(12, True))
    assert inverted_pendulum_goal(traj(200, False), min_length=200)


@requires_mujoco
def test_inverted_pendulum_teacher_reaches_the_goal_random_does_not() -> None:
    teacher = scripted_teacher("InvertedPendulum")
    goal = goal_for("InvertedPendulum")
    for seed in range(EVAL_SEED, EVAL_SEED + 3):
        episode = _episode(teacher, "InvertedPendulum", seed)
        assert len(episode) == 1000 and not episode.terminated
        assert goal(episode), seed
    random = RandomPolicy(make_env("InvertedPendulum").action_space, seed=0)
    episode = _episode(random, "InvertedPendulum", EVAL_SEED)
    assert episode.terminated
    assert not goal(episode)
