"""The evaluation protocol: P's arithmetic, held-out seeds, recorded versions."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from sail_sb3.evaluation import (
    EVAL_SEED,
    EpisodeSeeds,
    RandomPolicy,
    evaluate,
    evaluate_performance,
    performance,
    random_return,
)
from sail_sb3.teachers import scripted_teacher


@pytest.mark.parametrize(
    "aer, rand, teacher, expected",
    [
        (500.0, 20.0, 500.0, 1.0),  # the teacher
        (20.0, 20.0, 500.0, 0.0),  # the random policy
        (260.0, 20.0, 500.0, 0.5),
        (-150.0, -200.0, -100.0, 0.5),  # negative returns (MountainCar-like)
        (-90.0, -200.0, -100.0, 1.1),  # better than the teacher: P > 1
        (-250.0, -200.0, -100.0, -0.5),  # worse than random: P < 0
    ],
)
def test_performance_arithmetic(aer, rand, teacher, expected):
    assert performance(aer, rand, teacher) == pytest.approx(expected)


@pytest.mark.parametrize("args", [(1.0, 5.0, 5.0), (float("nan"), 0.0, 1.0), (1.0, 0.0, np.inf)])
def test_performance_undefined(args):
    with pytest.raises(ValueError):
        performance(*args)


def test_evaluation_refuses_training_seeds():
    with pytest.raises(ValueError, match="EVAL_SEED"):
        evaluate(scripted_teacher("CartPole-v1"), "CartPole-v1", n_episodes=2, seed=0)


@pytest.mark.parametrize("bad", [0, -3, 2.5])
def test_bad_episode_count(bad):
    with pytest.raises(ValueError, match="n_episodes"):
        evaluate(scripted_teacher("CartPole-v1"), "CartPole-v1", n_episodes=bad)


def test_episode_i_is_seeded_eval_seed_plus_i():
    env = EpisodeSeeds(gym.make("CartPole-v1"), EVAL_SEED)
    reference = gym.make("CartPole-v1")
    for i in range(3):
        obs, _ = env.reset(seed=123)  # an incoming seed is overridden by the protocol
        np.testing.assert_array_equal(obs, reference.reset(seed=EVAL_SEED + i)[0])


def test_parallel_evaluation_plays_the_same_episodes():
    # A deterministic policy on the same held-out seeds: same returns, whatever n_envs.
    teacher = scripted_teacher("MountainCar-v0")
    one = evaluate(teacher, "MountainCar-v0", n_episodes=10, n_envs=1)
    many = evaluate(teacher, "MountainCar-v0", n_episodes=10, n_envs=5)
    assert sorted(one.returns) == sorted(many.returns)


def test_results_record_versions_and_performance():
    teacher = scripted_teacher("CartPole-v1")
    result = evaluate_performance(
        RandomPolicy(gym.make("CartPole-v1").action_space),
        "CartPole-v1",
        teacher,
        n_episodes=5,
    )
    assert {"gymnasium", "stable-baselines3", "torch", "numpy", "cpu"} <= set(result.model.versions)
    assert result.teacher.mean_return == 500.0
    assert result.performance == pytest.approx(
        (result.model.mean_return - result.random.mean_return)
        / (result.teacher.mean_return - result.random.mean_return)
    )
    assert random_return("CartPole-v1", n_episodes=5).n_episodes == 5
