"""Tests of :mod:`sail_sb3.teachers`: scripted controllers, trained zips, lookup rules."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv

from sail_sb3.common.compat import make_env, resolve_env_id
from sail_sb3.evaluation import EVAL_SEED, evaluate
from sail_sb3.teachers import (
    TEACHER_BANDS,
    TEACHER_CONFIGS,
    TEACHER_DIR_ENV_VAR,
    LinearSchedule,
    ScriptedTeacher,
    available_scripted_teachers,
    committed_teacher_dir,
    load_sb3_teacher,
    load_teacher,
    scripted_teacher,
    teacher_cache_dir,
    teacher_path,
    train_teacher,
)
from tests.conftest import requires_imitation

N_EPISODES = 100
#: Parallel evaluation envs: sub-env ``j`` plays seeds ``EVAL_SEED + j, + j + 10, ...``, so the
#: 100 episodes are exactly those of ``results.json`` (seeds ``EVAL_SEED .. EVAL_SEED + 99``),
#: with 10x fewer (batched) ``predict`` calls.
N_ENVS = 10


def test_bands_cover_the_paper_environments() -> None:
    assert TEACHER_BANDS == {
        "CartPole-v1": 500.0,
        "MountainCar-v0": -110.0,
        "Acrobot-v1": -85.0,
        "LunarLander": 230.0,
    }
    assert set(TEACHER_CONFIGS) == set(TEACHER_BANDS)


def test_scripted_cartpole_scores_500_on_every_held_out_episode() -> None:
    result = evaluate(
        scripted_teacher("CartPole-v1"), "CartPole-v1", n_episodes=N_EPISODES, n_envs=N_ENVS
    )
    assert result.n_episodes == N_EPISODES
    assert min(result.returns) == 500.0


def test_lunar_lander_heuristic_reaches_band() -> None:
    result = evaluate(
        scripted_teacher("LunarLander"), "LunarLander", n_episodes=N_EPISODES, n_envs=N_ENVS
    )
    assert result.mean_return >= TEACHER_BANDS["LunarLander"]


@pytest.mark.parametrize("name", ["MountainCar-v0", "Acrobot-v1"])
def test_scripted_classic_control_reaches_band(name: str) -> None:
    result = evaluate(scripted_teacher(name), name, n_episodes=N_EPISODES, n_envs=N_ENVS)
    assert result.mean_return >= TEACHER_BANDS[name]


def test_scripted_teachers_available() -> None:
    assert available_scripted_teachers() == sorted(TEACHER_BANDS)
    teacher = scripted_teacher(resolve_env_id("LunarLander"))
    assert isinstance(teacher, ScriptedTeacher)
    assert teacher.env_id == resolve_env_id("LunarLander")


def test_scripted_teacher_unknown_env_raises() -> None:
    with pytest.raises(ValueError, match="CartPole-v1"):
        scripted_teacher("Pendulum-v1")


def test_predict_shapes_follow_sb3() -> None:
    teacher = scripted_teacher("CartPole-v1")
    env = gym.make("CartPole-v1")
    obs, _ = env.reset(seed=0)
    action, state = teacher.predict(obs)
    assert state is None
    assert action.shape == ()
    assert env.action_space.contains(int(action))
    batch = np.stack([obs, obs, -obs])
    actions, _ = teacher.predict(batch, deterministic=True)
    assert actions.shape == (3,)
    assert actions.dtype == np.int64
    with pytest.raises(ValueError, match="matches neither"):
        teacher.predict(np.zeros(5))
    assert teacher.observation_space == env.observation_space
    assert teacher.action_space == env.action_space


def test_scripted_teacher_works_with_sb3_evaluate_policy() -> None:
    venv = DummyVecEnv([lambda: gym.make("CartPole-v1") for _ in range(2)])
    venv.seed(EVAL_SEED)
    mean, _ = evaluate_policy(scripted_teacher("CartPole-v1"), venv, n_eval_episodes=4, warn=False)
    assert mean == 500.0


@requires_imitation
def test_scripted_teacher_works_with_imitation_rollout() -> None:
    from imitation.data import rollout

    venv = DummyVecEnv([lambda: gym.make("Acrobot-v1") for _ in range(2)])
    venv.seed(0)
    trajs = rollout.generate_trajectories(
        scripted_teacher("Acrobot-v1"),
        venv,
        rollout.make_sample_until(min_episodes=2),
        rng=np.random.default_rng(0),
    )
    assert len(trajs) >= 2
    assert all(len(t.acts) == len(t.obs) - 1 for t in trajs)


def test_linear_schedule() -> None:
    schedule = LinearSchedule(1e-3)
    assert schedule(1.0) == pytest.approx(1e-3)
    assert schedule(0.5) == pytest.approx(5e-4)
    assert schedule(0.0) == 0.0


def test_teacher_cache_dir_precedence(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv(TEACHER_DIR_ENV_VAR, raising=False)
    assert teacher_cache_dir() == Path.home() / ".cache" / "sail_sb3" / "teachers"
    monkeypatch.setenv(TEACHER_DIR_ENV_VAR, str(tmp_path / "env"))
    assert teacher_cache_dir() == tmp_path / "env"
    assert teacher_cache_dir(tmp_path / "arg") == tmp_path / "arg"
    assert teacher_path("LunarLander-v2") == tmp_path / "env" / "LunarLander.zip"


def test_load_missing_trained_teacher_names_paths(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv(TEACHER_DIR_ENV_VAR, str(tmp_path))
    with pytest.raises(FileNotFoundError) as info:
        load_teacher("Pendulum-v1", kind="trained")
    assert str(tmp_path / "Pendulum-v1.zip") in str(info.value)
    assert "benchmarks.train_teachers" in str(info.value)

    # Without the committed zips, even a teacher with a recipe is missing.
    monkeypatch.setattr("sail_sb3.teachers.committed_teacher_dir", lambda: None)
    with pytest.raises(FileNotFoundError, match="CartPole-v1.zip"):
        load_teacher("CartPole-v1", kind="trained", cache_dir=tmp_path)
    # "auto" falls back on the scripted teacher.
    assert isinstance(load_teacher("CartPole-v1", cache_dir=tmp_path), ScriptedTeacher)
    assert isinstance(load_teacher("CartPole-v1", kind="scripted"), ScriptedTeacher)
    with pytest.raises(ValueError, match="kind"):
        load_teacher("CartPole-v1", kind="best")  # type: ignore[arg-type]


def test_train_teacher_saves_a_loadable_zip(tmp_path: Path) -> None:
    model = train_teacher("CartPole-v1", total_timesteps=256, cache_dir=tmp_path)
    assert (tmp_path / "CartPole-v1.zip").is_file()
    assert model.num_timesteps >= 256
    loaded = load_teacher("CartPole-v1", kind="trained", cache_dir=tmp_path)
    obs, _ = make_env("CartPole-v1").reset(seed=0)
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


@pytest.mark.parametrize("name", sorted(TEACHER_BANDS))
def test_committed_trained_teacher_in_band(name: str) -> None:
    directory = committed_teacher_dir()
    path = None if directory is None else directory / f"{name}.zip"
    if path is None or not path.is_file():
        pytest.skip(f"no committed trained teacher {name}.zip under benchmarks/teachers/")
    model = load_sb3_teacher(path, name)
    result = evaluate(model, name, n_episodes=N_EPISODES, n_envs=N_ENVS)
    assert result.mean_return >= TEACHER_BANDS[name], result.mean_return
