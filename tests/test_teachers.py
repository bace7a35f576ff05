"""Tests of :mod:`sail_sb3.teachers`: scripted controllers, trained zips, lookup rules."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from sail_sb3.common.compat import make_env, mujoco_available, resolve_env_id
from sail_sb3.evaluation import EVAL_SEED, evaluate
from sail_sb3.teachers import (
    BELOW_BAND_FLOORS,
    SHIPPED_TEACHER_DIR,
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
    shipped_below_band_teachers,
    shipped_trained_teachers,
    ships_below_band,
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


#: MuJoCo environments need the optional ``mujoco`` package (the ``mujoco`` extra).
requires_mujoco = pytest.mark.skipif(
    not mujoco_available(),
    reason="needs the optional 'mujoco' package: pip install \"sail-sb3[mujoco]\"",
)

PAPER_ENVS = ["CartPole-v1", "MountainCar-v0", "Acrobot-v1", "LunarLander"]
CONTINUOUS_ENVS = ["Pendulum-v1", "MountainCarContinuous-v0", "LunarLanderContinuous"]


def test_bands_cover_the_paper_and_continuous_environments() -> None:
    assert TEACHER_BANDS == {
        "CartPole-v1": 500.0,
        "MountainCar-v0": -110.0,
        "Acrobot-v1": -85.0,
        "LunarLander": 230.0,
        "Pendulum-v1": -160.0,
        "MountainCarContinuous-v0": 90.0,
        "LunarLanderContinuous": 230.0,
        "InvertedPendulum": 1000.0,
        "Hopper": 2300.0,
        "HalfCheetah": 5800.0,
        "MovingDot-v0": -2.5,
    }
    assert set(PAPER_ENVS) <= set(TEACHER_CONFIGS) <= set(TEACHER_BANDS)
    assert TEACHER_CONFIGS["Pendulum-v1"].algo == "SAC"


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
    # every env with a band has a scripted teacher, except the locomotion tasks (no practical
    # hand-written gait: their teachers are trained, rl-zoo3's PPO)
    assert available_scripted_teachers() == sorted(set(TEACHER_BANDS) - {"Hopper", "HalfCheetah"})
    dot = evaluate(scripted_teacher("MovingDot-v0"), "MovingDot-v0", n_episodes=N_EPISODES)
    assert dot.mean_return >= TEACHER_BANDS["MovingDot-v0"]  # optimal, from the pixels alone
    teacher = scripted_teacher(resolve_env_id("LunarLander"))
    assert isinstance(teacher, ScriptedTeacher)
    assert teacher.env_id == resolve_env_id("LunarLander")


def test_scripted_teacher_unknown_env_raises() -> None:
    with pytest.raises(ValueError, match="CartPole-v1"):
        scripted_teacher("Hopper")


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
        load_teacher("InvertedPendulum", kind="trained")  # no recipe, no zip
    assert str(tmp_path / "InvertedPendulum.zip") in str(info.value)
    assert "no training recipe" in str(info.value) and "benchmarks" not in str(info.value)

    # Without the shipped zips, even a teacher with a recipe is missing; the message names
    # only what an installed package has (the CLI's flag, the Python argument).
    monkeypatch.setattr("sail_sb3.teachers.trained.committed_teacher_dir", lambda: None)
    with pytest.raises(FileNotFoundError, match="CartPole-v1.zip") as info:
        load_teacher("CartPole-v1", kind="trained", cache_dir=tmp_path)
    assert "sail-sb3 teacher --env CartPole-v1 --kind trained --train" in str(info.value)
    assert "train_if_missing=True" in str(info.value) and "benchmarks" not in str(info.value)
    # "auto" falls back on the scripted teacher, and says so: a trained one should ship.
    with pytest.warns(UserWarning, match="using the scripted one"):
        teacher = load_teacher("CartPole-v1", cache_dir=tmp_path)
    assert isinstance(teacher, ScriptedTeacher)
    assert isinstance(load_teacher("CartPole-v1", kind="scripted"), ScriptedTeacher)
    with pytest.raises(ValueError, match="kind"):
        load_teacher("CartPole-v1", kind="best")  # type: ignore[arg-type]


def test_train_teacher_saves_a_loadable_zip(tmp_path: Path) -> None:
    model = train_teacher("CartPole-v1", total_timesteps=300, cache_dir=tmp_path)
    assert (tmp_path / "CartPole-v1.zip").is_file()
    # rounded up to whole PPO rollouts (8 envs x 32 steps): the budget is what was trained
    assert model.num_timesteps == 512 and model._total_timesteps == 512
    loaded = load_teacher("CartPole-v1", kind="trained", cache_dir=tmp_path)
    obs, _ = make_env("CartPole-v1").reset(seed=0)
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


#: Shipped teachers of MuJoCo envs (they need the ``mujoco`` extra to be evaluated).
_MUJOCO_TEACHERS = {"InvertedPendulum", "Hopper", "HalfCheetah"}


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=requires_mujoco) if n in _MUJOCO_TEACHERS else n
        for n in sorted(shipped_trained_teachers())
    ],
)
def test_committed_trained_teacher_in_band(name: str) -> None:
    # every teacher the shipped results.json says ships is there, and still reaches its band
    # (or, shipped below it, its floor)
    directory = committed_teacher_dir()
    assert directory is not None
    path = directory / f"{name}.zip"
    assert path.is_file(), path
    model = load_sb3_teacher(path, name)
    result = evaluate(model, name, n_episodes=N_EPISODES, n_envs=N_ENVS)
    below = shipped_below_band_teachers()
    threshold = BELOW_BAND_FLOORS[name] if name in below else TEACHER_BANDS[name]
    assert result.mean_return >= threshold, result.mean_return
    if name in below:
        assert ships_below_band(name, below[name])


def test_a_teacher_ships_below_its_band_only_above_its_envs_floor() -> None:
    floor, band = BELOW_BAND_FLOORS["Hopper"], TEACHER_BANDS["Hopper"]
    assert floor < band
    assert ships_below_band("Hopper", floor)
    assert ships_below_band("Hopper", band - 1.0)
    assert not ships_below_band("Hopper", floor - 1.0)  # below the floor: not shipped
    assert not ships_below_band("Hopper", band)  # in band: shipped, but not below it
    assert not ships_below_band("CartPole-v1", 499.0)  # no floor: only in band
    # the teachers shipped below their band are exactly the flagged ones with a floor
    assert set(shipped_below_band_teachers()) <= set(BELOW_BAND_FLOORS)
    assert set(shipped_below_band_teachers()) <= shipped_trained_teachers()


@requires_mujoco
def test_load_teacher_warns_when_the_shipped_teacher_is_below_its_band(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    below = shipped_below_band_teachers()
    assert set(below) == {"Hopper"}, below  # results.json: 1,552 against the 2,300 band
    assert BELOW_BAND_FLOORS["Hopper"] <= below["Hopper"] < TEACHER_BANDS["Hopper"]
    monkeypatch.setenv(TEACHER_DIR_ENV_VAR, str(tmp_path))  # an empty cache: the shipped zip
    with pytest.warns(UserWarning, match="shipped Hopper teacher is below its band"):
        teacher = load_teacher("Hopper", kind="trained")
    obs, _ = make_env("Hopper").reset(seed=0)
    assert teacher.predict(obs, deterministic=True)[0].shape == (3,)
    # the same files in the cache are the user's own teacher: nothing to warn about
    for name in ("Hopper.zip", "Hopper.obs_norm.json"):
        shutil.copy(SHIPPED_TEACHER_DIR / name, tmp_path / name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_teacher("Hopper", kind="trained")


# --------------------------------------------------------------------------------------------
# Continuous (Box) actions
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", CONTINUOUS_ENVS)
def test_continuous_scripted_teacher_reaches_band(name: str) -> None:
    # Deterministic controllers: the 100 held-out episodes of results.json, ~1 s each env.
    result = evaluate(scripted_teacher(name), name, n_episodes=N_EPISODES, n_envs=N_ENVS)
    assert result.mean_return >= TEACHER_BANDS[name], result.mean_return


@pytest.mark.parametrize("name", CONTINUOUS_ENVS)
def test_continuous_scripted_actions_follow_sb3(name: str) -> None:
    teacher = scripted_teacher(name)
    env = make_env(name)
    space = env.action_space
    assert isinstance(space, gym.spaces.Box)
    assert teacher.action_space == space
    obs, _ = env.reset(seed=0)
    observations = [obs]
    for _ in range(30):
        action, state = teacher.predict(obs)
        assert state is None
        assert action.shape == space.shape
        assert action.dtype == np.float32
        assert space.contains(action)
        obs, *_ = env.step(action)
        observations.append(obs)
    batch = np.stack(observations)
    actions, _ = teacher.predict(batch)
    assert actions.shape == (len(batch), *space.shape)
    assert actions.dtype == np.float32
    assert all(space.contains(a) for a in actions)
    # the batch gives the same actions as one observation at a time
    np.testing.assert_array_equal(actions[3], teacher.predict(batch[3])[0])
    env.close()


def test_scripted_teacher_clips_box_actions() -> None:
    def too_strong(obs: np.ndarray) -> np.ndarray:
        return np.array([5.0])

    teacher = ScriptedTeacher("Pendulum-v1", too_strong)
    action, _ = teacher.predict(np.array([1.0, 0.0, 0.0], dtype=np.float32))
    np.testing.assert_array_equal(action, np.array([2.0], dtype=np.float32))


def test_continuous_names_resolve_on_this_stack() -> None:
    from sail_sb3.common.compat import canonical_env_name, gymnasium_major

    new = gymnasium_major() >= 1
    lunar, mujoco = ("v3", "v5") if new else ("v2", "v4")
    expected = {
        "LunarLanderContinuous": f"LunarLanderContinuous-{lunar}",
        "LunarLanderContinuous-v2": f"LunarLanderContinuous-{lunar}",
        "LunarLanderContinuous-v3": f"LunarLanderContinuous-{lunar}",
        "InvertedPendulum": f"InvertedPendulum-{mujoco}",
        "Hopper-v4": f"Hopper-{mujoco}",
        "HalfCheetah-v5": f"HalfCheetah-{mujoco}",
        "Pendulum-v1": "Pendulum-v1",
        "MountainCarContinuous-v0": "MountainCarContinuous-v0",
    }
    for env_id, resolved in expected.items():
        assert resolve_env_id(env_id) == resolved, env_id
        assert resolved in gym.envs.registry
    assert canonical_env_name(f"LunarLanderContinuous-{lunar}") == "LunarLanderContinuous"
    assert canonical_env_name(f"Hopper-{mujoco}") == "Hopper"
    assert canonical_env_name("Pendulum-v1") == "Pendulum-v1"
    assert canonical_env_name("MountainCarContinuous-v0") == "MountainCarContinuous-v0"
    env = make_env("LunarLanderContinuous")
    assert isinstance(env.action_space, gym.spaces.Box) and env.action_space.shape == (2,)
    env.close()


def test_continuous_lunar_lander_registered_when_only_a_kwarg(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # A gymnasium offering it only as ``gym.make("LunarLander-vN", continuous=True)``.
    registered = resolve_env_id("LunarLanderContinuous")
    monkeypatch.delitem(gym.envs.registry, registered)
    assert resolve_env_id("LunarLanderContinuous") == registered
    spec = gym.envs.registry[registered]
    assert spec.kwargs["continuous"] is True
    assert (
        spec.max_episode_steps == gym.envs.registry[resolve_env_id("LunarLander")].max_episode_steps
    )
    env = make_env("LunarLanderContinuous")
    assert isinstance(env.action_space, gym.spaces.Box)
    env.close()


def test_new_envs_have_teachers_through_load_teacher(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from stable_baselines3 import SAC

    monkeypatch.setenv(TEACHER_DIR_ENV_VAR, str(tmp_path))
    for name in CONTINUOUS_ENVS:
        assert name in available_scripted_teachers()
        assert isinstance(load_teacher(name, kind="scripted"), ScriptedTeacher)
    # "auto": the committed SAC zips where the checkout has them, else the controller
    directory = committed_teacher_dir()
    for name in CONTINUOUS_ENVS:
        committed = directory is not None and (directory / f"{name}.zip").is_file()
        assert isinstance(load_teacher(name), SAC if committed else ScriptedTeacher)
    monkeypatch.setattr("sail_sb3.teachers.trained.committed_teacher_dir", lambda: None)
    for name in CONTINUOUS_ENVS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the fallback warns where a trained one ships
            assert isinstance(load_teacher(name), ScriptedTeacher)


def test_cli_teacher_runs_a_continuous_scripted_teacher(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from sail_sb3.cli import main

    code = main(
        ["teacher", "--env", "MountainCarContinuous-v0", "--kind", "scripted", "--episodes", "2"]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "scripted (half force along the velocity" in out
    assert "AER:" in out


def test_sac_zip_loads_as_sac(tmp_path: Path) -> None:
    from stable_baselines3 import SAC, TD3

    from sail_sb3.teachers import teacher_algorithm, zip_algorithms

    model = train_teacher("Pendulum-v1", total_timesteps=150, cache_dir=tmp_path)
    assert isinstance(model, SAC)
    path = tmp_path / "Pendulum-v1.zip"
    assert zip_algorithms(path) == ["SAC"]
    loaded = load_teacher("Pendulum-v1", kind="trained", cache_dir=tmp_path)
    assert type(loaded) is SAC
    obs, _ = make_env("Pendulum-v1").reset(seed=0)
    action = loaded.predict(obs, deterministic=True)[0]
    assert action.shape == (1,) and action.dtype == np.float32
    np.testing.assert_allclose(action, model.predict(obs, deterministic=True)[0], rtol=1e-6)
    assert type(load_sb3_teacher(path, "Pendulum-v1", algo="sac")) is SAC
    with pytest.raises(ValueError, match="holds a SAC policy, not PPO"):
        load_sb3_teacher(path, "Pendulum-v1", algo="PPO")

    # A zip of another algorithm than the recipe's loads as what it is.
    td3_path = tmp_path / "td3" / "Pendulum-v1.zip"
    td3_path.parent.mkdir()
    TD3("MlpPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(net_arch=[8])).save(td3_path)
    assert teacher_algorithm(td3_path, "Pendulum-v1") == "TD3"
    assert type(load_sb3_teacher(td3_path, "Pendulum-v1")) is TD3
    # The zip's own policy class wins over a recipe of another algorithm (CartPole's PPO).
    assert teacher_algorithm(path, "CartPole-v1") == "SAC"
    with pytest.raises(ValueError, match="unknown algorithm"):
        load_sb3_teacher(path, "Pendulum-v1", algo="XYZ")


@pytest.mark.parametrize(
    ("name", "algo"),
    [
        ("CartPole-v1", "PPO"),
        ("Acrobot-v1", "DQN"),
        ("LunarLander", "DQN"),
        ("Pendulum-v1", "SAC"),
        ("MountainCarContinuous-v0", "SAC"),
    ],
)
def test_committed_zips_load_with_their_algorithm(name: str, algo: str) -> None:
    from sail_sb3.teachers import teacher_algorithm

    directory = committed_teacher_dir()
    assert directory is not None
    path = directory / f"{name}.zip"
    assert path.is_file(), path
    assert teacher_algorithm(path, name) == algo
    assert type(load_sb3_teacher(path, name)).__name__ == algo


# --------------------------------------------------------------------------------------------
# MuJoCo (the ``mujoco`` extra)
# --------------------------------------------------------------------------------------------


@requires_mujoco
def test_inverted_pendulum_resolves_and_makes_on_this_stack() -> None:
    from sail_sb3.common.compat import canonical_env_name, gymnasium_major

    expected = "InvertedPendulum-v5" if gymnasium_major() >= 1 else "InvertedPendulum-v4"
    for env_id in ("InvertedPendulum", "InvertedPendulum-v4", "InvertedPendulum-v5"):
        assert resolve_env_id(env_id) == expected
    assert canonical_env_name(expected) == "InvertedPendulum"
    env = make_env("InvertedPendulum")
    assert env.spec is not None and env.spec.id == expected
    assert env.spec.max_episode_steps == 1000
    assert env.observation_space.shape == (4,)
    assert env.action_space == gym.spaces.Box(-3.0, 3.0, (1,), np.float32)
    env.close()


@requires_mujoco
def test_scripted_inverted_pendulum_reaches_band() -> None:
    # 5 of the held-out episodes (results.json has all 100: 1000 on each, both stacks).
    teacher = scripted_teacher("InvertedPendulum")
    result = evaluate(teacher, "InvertedPendulum", n_episodes=5, n_envs=5)
    assert result.mean_return >= TEACHER_BANDS["InvertedPendulum"], result.mean_return
    assert list(result.lengths) == [1000] * 5


@requires_mujoco
def test_scripted_inverted_pendulum_actions_follow_sb3() -> None:
    teacher = scripted_teacher("InvertedPendulum")
    assert isinstance(load_teacher("InvertedPendulum", kind="scripted"), ScriptedTeacher)
    env = make_env("InvertedPendulum")
    space = env.action_space
    assert teacher.action_space == space
    obs, _ = env.reset(seed=EVAL_SEED)
    observations = [obs]
    for _ in range(50):
        action, state = teacher.predict(obs)
        assert state is None
        assert action.shape == (1,) and action.dtype == np.float32
        assert space.contains(action)
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)
        observations.append(obs)
    batch = np.stack(observations)
    actions, _ = teacher.predict(batch)
    assert actions.shape == (len(batch), 1) and actions.dtype == np.float32
    assert all(space.contains(a) for a in actions)
    np.testing.assert_array_equal(actions[7], teacher.predict(batch[7])[0])
    # far from upright the force saturates at the actuator's bounds
    far, _ = teacher.predict(np.array([0.0, 1.0, 0.0, 1.0]))
    np.testing.assert_array_equal(far, np.array([3.0], dtype=np.float32))
    env.close()


@pytest.mark.skipif(mujoco_available(), reason="checks the error without 'mujoco' installed")
def test_inverted_pendulum_without_mujoco_says_what_to_install() -> None:
    assert "InvertedPendulum" in available_scripted_teachers()
    with pytest.raises(gym.error.DependencyNotInstalled, match="mujoco"):
        scripted_teacher("InvertedPendulum")


# --------------------------------------------------------------------------------------------
# Teachers trained on normalised observations (rl-zoo3's ``normalize: true``)
# --------------------------------------------------------------------------------------------


def test_mujoco_locomotion_recipes_are_normalised_ppo() -> None:
    for name in ("Hopper", "HalfCheetah"):
        config = TEACHER_CONFIGS[name]
        assert config.algo == "PPO" and config.normalize and config.n_envs == 1
        assert config.n_timesteps == 1_000_000
    # HalfCheetah: rl-zoo3's tuned recipe and policy shape
    kwargs = TEACHER_CONFIGS["HalfCheetah"].hyperparams["policy_kwargs"]
    assert kwargs["net_arch"] == dict(pi=[256, 256], vf=[256, 256])
    assert kwargs["log_std_init"] == -2 and kwargs["ortho_init"] is False
    # Hopper: the PPO paper's MuJoCo settings, SB3's PPO defaults (no policy_kwargs)
    assert TEACHER_CONFIGS["Hopper"].hyperparams == dict(
        n_steps=2048,
        batch_size=64,
        n_epochs=10,
        learning_rate=3e-4,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
    )
    # the discrete and classic-control recipes act on raw observations
    assert not any(
        TEACHER_CONFIGS[name].normalize for name in PAPER_ENVS if name in TEACHER_CONFIGS
    )


def _normalised_pendulum_recipe(monkeypatch: pytest.MonkeyPatch) -> None:
    from sail_sb3.teachers import TeacherConfig

    recipe = TeacherConfig(
        algo="PPO",
        n_timesteps=256,
        n_envs=1,
        hyperparams=dict(n_steps=128, batch_size=64),
        normalize=True,
    )
    monkeypatch.setitem(TEACHER_CONFIGS, "Pendulum-v1", recipe)


def test_normalised_teacher_saves_its_statistics_and_acts_on_raw_observations(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from sail_sb3.teachers import ObsNormalizedTeacher, obs_normalization_path

    _normalised_pendulum_recipe(monkeypatch)
    trained = train_teacher("Pendulum-v1", seed=0, cache_dir=tmp_path)
    assert isinstance(trained, ObsNormalizedTeacher)
    stats_file = obs_normalization_path(tmp_path / "Pendulum-v1.zip")
    assert stats_file == tmp_path / "Pendulum-v1.obs_norm.json" and stats_file.is_file()
    norm = trained.obs_normalization
    # the running statistics of 256 training steps: not the identity
    assert norm.mean.shape == (3,) and not np.allclose(norm.mean, 0.0)
    assert not np.allclose(norm.var, 1.0)

    loaded = load_teacher("Pendulum-v1", kind="trained", cache_dir=tmp_path)
    assert isinstance(loaded, ObsNormalizedTeacher)
    np.testing.assert_array_equal(loaded.obs_normalization.mean, norm.mean)
    np.testing.assert_array_equal(loaded.obs_normalization.var, norm.var)
    env = make_env("Pendulum-v1")
    obs, _ = env.reset(seed=0)
    expected = np.clip((obs - norm.mean) / np.sqrt(norm.var + norm.epsilon), -10.0, 10.0)
    raw_action = loaded.predict(obs, deterministic=True)[0]
    inner_action = loaded.model.predict(expected.astype(np.float32), deterministic=True)[0]
    np.testing.assert_allclose(raw_action, inner_action, rtol=1e-6)
    # a batch, SB3's evaluate_policy and the callable interface all go through the statistics
    batch = np.stack([obs, obs * 0.5])
    assert loaded.predict(batch, deterministic=True)[0].shape == (2, 1)
    np.testing.assert_allclose(loaded(batch)[0], loaded.predict(batch, deterministic=True)[0])
    mean, _ = evaluate_policy(loaded, DummyVecEnv([lambda: Monitor(make_env("Pendulum-v1"))]), 1)
    assert np.isfinite(mean)
    env.close()


def test_normalised_teacher_without_statistics_acts_on_what_it_is_given(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    # the zip alone is the bare model: the statistics file is what makes it a normalised one
    from sail_sb3.teachers import ObsNormalizedTeacher, obs_normalization_path

    _normalised_pendulum_recipe(monkeypatch)
    train_teacher("Pendulum-v1", seed=0, cache_dir=tmp_path)
    obs_normalization_path(tmp_path / "Pendulum-v1.zip").unlink()
    loaded = load_teacher("Pendulum-v1", kind="trained", cache_dir=tmp_path)
    assert not isinstance(loaded, ObsNormalizedTeacher)


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        ("not json", "not a teacher's observation statistics"),
        ('{"mean": [0, 0, 0]}', "not a teacher's observation statistics"),
        ('{"mean": [0, 0], "var": [1, 1, 1], "clip_obs": 10, "epsilon": 1e-8}', "shape"),
        ('{"mean": [0, 0, 0], "var": [1, -1, 1], "clip_obs": 10, "epsilon": 1e-8}', ">= 0"),
        ('{"mean": [0, 0, NaN], "var": [1, 1, 1], "clip_obs": 10, "epsilon": 1e-8}', "finite"),
        (
            '{"mean": [0, 0, 0, 0], "var": [1, 1, 1, 1], "clip_obs": 10, "epsilon": 1e-8}',
            "observations have shape (3,)",
        ),
    ],
)
def test_bad_observation_statistics_are_refused(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, content: str, needle: str
) -> None:
    from sail_sb3.teachers import obs_normalization_path

    _normalised_pendulum_recipe(monkeypatch)
    train_teacher("Pendulum-v1", seed=0, cache_dir=tmp_path)
    obs_normalization_path(tmp_path / "Pendulum-v1.zip").write_text(content)
    with pytest.raises(ValueError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        load_teacher("Pendulum-v1", kind="trained", cache_dir=tmp_path)


def test_cli_says_a_teacher_acts_on_normalised_observations(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from sail_sb3.cli import main

    _normalised_pendulum_recipe(monkeypatch)
    args = ["teacher", "--env", "Pendulum-v1", "--kind", "trained", "--cache-dir", str(tmp_path)]
    assert main([*args, "--train", "--episodes", "2"]) == 0
    out = capsys.readouterr().out
    assert "observations normalised with Pendulum-v1.obs_norm.json" in out
    assert (tmp_path / "Pendulum-v1.obs_norm.json").is_file()


@requires_mujoco
def test_shipped_halfcheetah_acts_on_normalised_observations() -> None:
    from stable_baselines3 import PPO

    from sail_sb3.teachers import ObsNormalizedTeacher, obs_normalization_path

    directory = committed_teacher_dir()
    assert directory is not None
    assert obs_normalization_path(directory / "HalfCheetah.zip").is_file()
    teacher = load_teacher("HalfCheetah", kind="trained")
    assert isinstance(teacher, ObsNormalizedTeacher) and isinstance(teacher.model, PPO)
    assert teacher.obs_normalization.mean.shape == (17,)
