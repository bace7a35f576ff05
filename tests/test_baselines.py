"""BCO and IUPE on the shared LfO loop: learning, save/load, goal-aware filtering."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th

from sail_sb3 import BCO, IUPE
from sail_sb3.common.buffers import StudentTrajectory
from sail_sb3.demos import collect_trajectories
from sail_sb3.evaluation import evaluate_performance, random_return
from sail_sb3.iupe.goals import (
    acrobot_goal,
    cartpole_goal,
    goal_for,
    lunar_lander_goal,
    mountain_car_goal,
)
from sail_sb3.teachers import scripted_teacher
from tests.envs import WalkEnv, walk_teacher


@pytest.fixture(scope="module")
def cartpole():
    teacher = scripted_teacher("CartPole-v1")
    demos = collect_trajectories(teacher, "CartPole-v1", 10, seed=0)
    refs = (
        random_return("CartPole-v1", n_episodes=20),
        evaluate_performance(teacher, "CartPole-v1", teacher, n_episodes=20).model,
    )
    return teacher, demos, refs


def _p(model, cartpole) -> float:
    teacher, _, refs = cartpole
    return evaluate_performance(
        model, "CartPole-v1", teacher, n_episodes=20, references=refs
    ).performance


def test_bco_learns_cartpole(cartpole):
    model = BCO("MlpPolicy", "CartPole-v1", cartpole[1], seed=0)
    model.learn(10_000)  # BCO(0): the random phase and one round of M + BC
    assert model.num_timesteps == 10_000 and model._iteration == 1
    assert _p(model, cartpole) >= 0.9


def test_bco0_ignores_budget_beyond_random_phase(cartpole):
    model = BCO(
        "MlpPolicy",
        "CartPole-v1",
        cartpole[1],
        seed=0,
        n_random_steps=500,
        idm_gradient_steps=10,
        policy_gradient_steps=10,
    )
    model.learn(5_000)
    assert model.num_timesteps == 500


def test_bco_alpha_rolls_out(cartpole):
    model = BCO(
        "MlpPolicy",
        "CartPole-v1",
        cartpole[1],
        seed=0,
        alpha=0.5,
        n_random_steps=1000,
        idm_gradient_steps=10,
        policy_gradient_steps=10,
    )
    assert model.n_steps == 500
    model.learn(2_000)
    assert model.num_timesteps == 2_000 and model._iteration == 3


def test_iupe_learns_cartpole(cartpole):
    model = IUPE("MlpPolicy", "CartPole-v1", cartpole[1], seed=0)
    model.learn(20_000)
    assert _p(model, cartpole) >= 0.9


@pytest.mark.parametrize("cls", [BCO, IUPE])
def test_save_load_predict(cls, tmp_path):
    demos = collect_trajectories(walk_teacher, WalkEnv(), 5, seed=0)
    model = cls(
        "MlpPolicy",
        WalkEnv(),
        demos,
        seed=0,
        n_random_steps=300,
        n_steps=64,
        idm_gradient_steps=20,
        policy_gradient_steps=20,
        **({"goal_fn": lambda t: True} if cls is IUPE else {}),
    )
    model.learn(500)
    obs = np.linspace(-10, 10, 30, dtype=np.float32).reshape(-1, 1)
    model.save(tmp_path / "m")
    loaded = cls.load(tmp_path / "m")
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0]
    )


def test_iupe_goal_filter_feeds_only_goal_episodes():
    demos = collect_trajectories(walk_teacher, WalkEnv(), 5, seed=0)
    kwargs = dict(
        seed=0, n_random_steps=300, n_steps=200, idm_gradient_steps=5, policy_gradient_steps=5
    )
    never = IUPE("MlpPolicy", WalkEnv(), demos, goal_fn=lambda t: False, **kwargs).learn(700)
    always = IUPE("MlpPolicy", WalkEnv(), demos, goal_fn=lambda t: True, **kwargs).learn(700)
    assert len(never.idm_buffer) == 300 - 30  # random data minus the held-out 10%
    assert len(always.idm_buffer) > len(never.idm_buffer)


def _traj(obs, terminated=True):
    obs = np.asarray(obs, dtype=np.float32)
    return StudentTrajectory(
        obs=obs,
        acts=np.zeros(len(obs) - 1, dtype=np.int64),
        episode_return=0.0,
        terminated=terminated,
    )


def test_shipped_goal_functions():
    assert cartpole_goal(_traj(np.zeros((201, 4))))
    assert not cartpole_goal(_traj(np.zeros((50, 4))))
    assert mountain_car_goal(_traj([[-0.5, 0], [0.51, 0.01]]))
    assert not mountain_car_goal(_traj([[-0.5, 0], [0.2, 0.01]], terminated=False))
    assert acrobot_goal(_traj(np.zeros((10, 6)))) and not acrobot_goal(
        _traj(np.zeros((10, 6)), terminated=False)
    )
    landed = np.zeros((2, 8))
    landed[-1, 6:] = 1
    assert lunar_lander_goal(_traj(landed))
    landed[-1, 0] = 0.5  # outside the flags
    assert not lunar_lander_goal(_traj(landed))
    with pytest.raises(ValueError, match="no goal-aware function"):
        goal_for("FrozenLake-v1")


@pytest.mark.parametrize("alpha", [-1, "x", True])
def test_bco_bad_alpha(alpha):
    with pytest.raises(ValueError, match="alpha"):
        BCO("MlpPolicy", WalkEnv(), alpha=alpha)


def test_iupe_goal_fn_must_be_callable():
    with pytest.raises(TypeError, match="goal_fn"):
        IUPE("MlpPolicy", WalkEnv(), goal_fn=3)


@pytest.mark.parametrize("cls", [BCO, IUPE])
def test_same_seed_same_actions_different_seed_differs(cls):
    demos = collect_trajectories(walk_teacher, WalkEnv(), 5, seed=0)
    obs = np.linspace(-10, 10, 200, dtype=np.float32).reshape(-1, 1)

    def run(seed):
        model = cls(
            "MlpPolicy",
            WalkEnv(),
            demos,
            seed=seed,
            n_random_steps=300,
            n_steps=64,
            idm_gradient_steps=20,
            policy_gradient_steps=20,
            **({"alpha": 0.2} if cls is BCO else {"goal_fn": lambda t: True}),
        )
        model.learn(500)
        return model.policy.action_params(th.as_tensor(obs)).detach().numpy()

    a, b, c = run(7), run(7), run(8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
