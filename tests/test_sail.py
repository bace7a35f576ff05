"""SAIL behind the SB3 API: learning, save/load, seeding, callbacks, gradients, bad input."""

from __future__ import annotations

import json
import os
import zipfile

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.logger import configure

from sail_sb3 import SAIL
from sail_sb3.common.policies import LfOPolicy
from sail_sb3.demos import collect_trajectories
from sail_sb3.evaluation import evaluate_performance, random_return
from sail_sb3.teachers import scripted_teacher
from tests.conftest import requires_imitation
from tests.envs import BoxWalkEnv, WalkEnv, box_walk_teacher, walk_teacher

# Small, fast settings for the unit tests below (the learning test uses the defaults).
FAST = dict(
    n_random_steps=300,
    n_steps=64,
    policy_gradient_steps=20,
    idm_gradient_steps=20,
    disc_gradient_steps=2,
    disc_seq_len=8,
)


@pytest.fixture(scope="module")
def walk_demos():
    return collect_trajectories(walk_teacher, WalkEnv(), 10, seed=0)


@pytest.fixture(scope="module")
def cartpole_demos():
    return collect_trajectories(scripted_teacher("CartPole-v1"), "CartPole-v1", 10, seed=0)


def fast_model(demos, env=None, **kwargs) -> SAIL:
    params = {**FAST, "seed": 0, **kwargs}
    return SAIL("MlpPolicy", env if env is not None else WalkEnv(), demonstrations=demos, **params)


def test_learns_walk(walk_demos):
    model = SAIL(
        "MlpPolicy", WalkEnv(), demonstrations=walk_demos, seed=0, n_random_steps=1500, n_steps=256
    )
    model.learn(3000)
    obs = np.array([[x] for x in range(-8, 9)], dtype=np.float32)
    actions, _ = model.predict(obs, deterministic=True)
    assert (actions == 2).all()


def test_learns_cartpole_to_teacher_level(cartpole_demos):
    # Learning test with a fixed seed: P on held-out evaluation seeds, not time.
    model = SAIL("MlpPolicy", "CartPole-v1", demonstrations=cartpole_demos, seed=0)
    model.learn(20_000)
    teacher = scripted_teacher("CartPole-v1")
    references = (
        random_return("CartPole-v1", n_episodes=20),
        evaluate_performance(teacher, "CartPole-v1", teacher, n_episodes=20).model,
    )
    result = evaluate_performance(
        model, "CartPole-v1", teacher, n_episodes=20, references=references
    )
    assert result.performance >= 0.95, result.model.mean_return


def test_total_timesteps_counts_every_env_step(walk_demos):
    model = fast_model(walk_demos, env=make_vec_env(WalkEnv, n_envs=4, seed=0))
    model.learn(1000)
    assert 1000 <= model.num_timesteps < 1000 + 4
    # random phase 300 steps, then rollouts of 64 steps x 4 envs
    assert model._iteration >= 3


def test_save_load_identical_actions(tmp_path, walk_demos):
    model = fast_model(walk_demos).learn(600)
    obs = np.linspace(-10, 10, 50, dtype=np.float32).reshape(-1, 1)
    before, _ = model.predict(obs, deterministic=True)
    path = tmp_path / "sail_walk"
    model.save(path)
    loaded = SAIL.load(path)  # no env, no demos: predicting still works
    after, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(before, after)
    for name in ("policy", "idm", "generator", "discriminator"):
        sd_a, sd_b = getattr(model, name).state_dict(), getattr(loaded, name).state_dict()
        for key in sd_a:
            th.testing.assert_close(sd_a[key], sd_b[key])


def test_saved_zip_loads_with_weights_only(tmp_path, walk_demos):
    model = fast_model(walk_demos).learn(600)
    model.save(tmp_path / "m.zip")
    with zipfile.ZipFile(tmp_path / "m.zip") as zf:
        names = [n for n in zf.namelist() if n.endswith(".pth")]
        assert {
            "policy.pth",
            "idm.pth",
            "generator.pth",
            "discriminator.pth",
            "generator_optimizer.pth",
        } <= set(names)
        for name in names:
            with zf.open(name) as f:
                th.load(f, weights_only=True)
        data = json.loads(zf.read("data"))
    # demonstrations and buffers are not in the checkpoint
    assert not {"demonstrations", "idm_buffer", "replay_buffer"} & set(data)
    # nothing numpy-pickled (it would not load across numpy 1 and 2); spaces stored plainly
    assert "_last_obs" not in data and data["spaces"]["action_space"] == {
        "type": "Discrete",
        "n": 3,
        "start": 0,
    }


def test_load_with_demos_continues_training(tmp_path, walk_demos):
    model = fast_model(walk_demos).learn(600)
    model.save(tmp_path / "m")
    loaded = SAIL.load(tmp_path / "m", env=WalkEnv(), demonstrations=walk_demos)
    assert loaded.num_timesteps == model.num_timesteps
    loaded.learn(600, reset_num_timesteps=False)
    # buffers were not saved, so the random phase runs again, then rollouts
    assert loaded.num_timesteps >= model.num_timesteps + 600


def test_learn_without_demos_is_a_clear_error(tmp_path, walk_demos):
    fast_model(walk_demos).save(tmp_path / "m")
    loaded = SAIL.load(tmp_path / "m", env=WalkEnv())
    with pytest.raises(ValueError, match="no demonstrations"):
        loaded.learn(600)


def test_policy_save_load_weights_only(tmp_path, walk_demos):
    model = fast_model(walk_demos).learn(600)
    model.policy.save(tmp_path / "policy.pt")
    th.load(tmp_path / "policy.pt", weights_only=True)
    policy = LfOPolicy.load(tmp_path / "policy.pt")
    obs = np.linspace(-10, 10, 20, dtype=np.float32).reshape(-1, 1)
    np.testing.assert_array_equal(
        policy.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


def test_set_env_checks_spaces(walk_demos):
    model = fast_model(walk_demos)
    model.set_env(WalkEnv(max_steps=10))  # same spaces: fine
    with pytest.raises(ValueError):
        model.set_env(gym.make("CartPole-v1"))


def _logged_run(demos, tmp_path, seed):
    model = fast_model(demos, seed=seed)
    model.set_logger(configure(str(tmp_path), ["json"]))
    model.learn(800)
    with open(tmp_path / "progress.json") as f:
        rows = [json.loads(line) for line in f]
    obs = np.linspace(-10, 10, 50, dtype=np.float32).reshape(-1, 1)
    return model, rows, model.predict(obs, deterministic=False)[0]


def test_same_seed_same_run_different_seed_differs(tmp_path, walk_demos):
    _, rows_a, act_a = _logged_run(walk_demos, tmp_path / "a", seed=3)
    _, rows_b, act_b = _logged_run(walk_demos, tmp_path / "b", seed=3)
    _, rows_c, _ = _logged_run(walk_demos, tmp_path / "c", seed=4)
    losses = (
        "train/idm_loss",
        "train/policy_loss",
        "train/generator_loss",
        "train/discriminator_loss",
    )
    for key in losses:
        assert [r.get(key) for r in rows_a] == [r.get(key) for r in rows_b]
    np.testing.assert_array_equal(act_a, act_b)
    assert [r.get("train/idm_loss") for r in rows_a] != [r.get("train/idm_loss") for r in rows_c]


def test_logs_the_documented_keys(tmp_path, walk_demos):
    _, rows, _ = _logged_run(walk_demos, tmp_path, seed=0)
    keys = set().union(*rows)
    expected = {
        "train/idm_loss",
        "train/idm_accuracy",
        "train/policy_loss",
        "train/generator_loss",
        "train/discriminator_loss",
        "train/discriminator_accuracy",
        "train/appended_transitions",
        "rollout/ep_rew_mean",
        "time/total_timesteps",
    }
    assert expected <= keys


class StopAfter(BaseCallback):
    def __init__(self, n_calls: int) -> None:
        super().__init__()
        self.limit = n_calls

    def _on_step(self) -> bool:
        return self.n_calls < self.limit


def test_callback_returning_false_stops_training(walk_demos):
    model = fast_model(walk_demos)
    model.learn(10_000, callback=StopAfter(400))
    assert model.num_timesteps == 400


def test_eval_and_checkpoint_callbacks(tmp_path, walk_demos):
    model = fast_model(walk_demos)
    eval_cb = EvalCallback(WalkEnv(), n_eval_episodes=3, eval_freq=200, verbose=0)
    ckpt = CheckpointCallback(save_freq=400, save_path=str(tmp_path), name_prefix="sail")
    model.learn(1000, callback=[eval_cb, ckpt])
    assert eval_cb.last_mean_reward > -np.inf
    saved = sorted(os.listdir(tmp_path))
    assert saved and all(name.startswith("sail_") for name in saved)
    SAIL.load(tmp_path / saved[0])


def test_evaluate_policy_accepts_model_and_policy(walk_demos):
    model = fast_model(walk_demos).learn(600)
    for agent in (model, model.policy):
        mean, _ = evaluate_policy(agent, WalkEnv(), n_eval_episodes=2)
        assert np.isfinite(mean)


@requires_imitation
def test_imitation_rollout_accepts_model(walk_demos):
    from imitation.data import rollout
    from stable_baselines3.common.vec_env import DummyVecEnv

    model = fast_model(walk_demos).learn(600)
    venv = DummyVecEnv([WalkEnv])
    trajs = rollout.generate_trajectories(
        model.policy,
        venv,
        rollout.make_sample_until(min_episodes=2),
        rng=np.random.default_rng(0),
    )
    assert len(trajs) >= 2


# --------------------------------------------------------------------- gradients
def _pi_grad_norm(model: SAIL, loss: th.Tensor) -> float:
    model.policy.zero_grad()
    loss.backward()
    return sum(float(p.grad.abs().sum()) for p in model.policy.parameters() if p.grad is not None)


#: (action space, generator_action): the gradient paths for Discrete (CartPole) and Box actions
#: (the continuous walk of tests/envs.py).
GRADIENT_CASES = [
    ("discrete", "straight_through"),
    ("discrete", "soft"),
    ("box", "mean"),
    ("box", "sample"),
]


@pytest.fixture(scope="module")
def box_demos():
    return collect_trajectories(box_walk_teacher, BoxWalkEnv(), 10, seed=0)


@pytest.fixture
def make_sail(cartpole_demos, box_demos):
    """``make_sail(space, **kwargs)``: a fast SAIL on CartPole or on the continuous walk."""

    def make(space: str, **kwargs) -> SAIL:
        env, demos = (
            ("CartPole-v1", cartpole_demos) if space == "discrete" else (BoxWalkEnv(), box_demos)
        )
        return SAIL("MlpPolicy", env, demos, seed=0, **{**FAST, **kwargs})

    return make


@pytest.mark.parametrize(("space", "mode"), GRADIENT_CASES)
def test_generator_loss_reaches_policy_only_when_on(make_sail, space, mode):
    on = make_sail(space, generator_action=mode)
    off = make_sail(space, generator_action=mode, generator_loss=False)
    obs, next_obs = on._teacher
    assert _pi_grad_norm(on, on.generator_policy_loss(obs, next_obs)) > 0
    assert _pi_grad_norm(off, off.generator_policy_loss(obs, next_obs)) == 0
    # G itself is trained in both cases
    off.generator.zero_grad()
    off.generator_policy_loss(obs, next_obs).backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in off.generator.parameters())


def test_generator_takes_pis_box_action_itself(make_sail):
    # No straight-through trick for Box actions: G's input is pi's mean, in [-1, 1] units.
    model = make_sail("box")
    params = model.policy.action_params(model._teacher[0][:16])
    th.testing.assert_close(model.action_input(params), params[:, :2])


@pytest.mark.parametrize("space", ["discrete", "box"])
def test_adversarial_loss_reaches_policy_and_discriminator_step_does_not(make_sail, space):
    model = make_sail(space)
    model.learn(600)  # fills the replay buffer
    windows = model._student_windows(4)
    assert _pi_grad_norm(model, model.adversarial_policy_loss(windows)) > 0
    before = [p.detach().clone() for p in model.policy.parameters()]
    g_before = [p.detach().clone() for p in model.generator.parameters()]
    model.discriminator_step()
    for a, b in zip(before, model.policy.parameters(), strict=True):
        assert th.equal(a, b)
    for a, b in zip(g_before, model.generator.parameters(), strict=True):
        assert th.equal(a, b)


@pytest.mark.parametrize("space", ["discrete", "box"])
def test_adversarial_switch_off_leaves_policy_to_bc(make_sail, space):
    model = make_sail(space, adversarial_loss=False)
    model.learn(600)
    before = [p.detach().clone() for p in model.policy.parameters()]
    stats = model._after_rollouts([])
    assert "adversarial_loss" not in stats and "discriminator_loss" in stats
    for a, b in zip(before, model.policy.parameters(), strict=True):
        assert th.equal(a, b)


def test_discriminator_ignores_padding(cartpole_demos):
    model = SAIL("MlpPolicy", "CartPole-v1", cartpole_demos, seed=0, **FAST)
    model.discriminator.eval()
    seq = th.randn(1, 5, 4)
    padded = th.cat([seq, th.full((1, 3, 4), 1e3)], dim=1)
    short = model.discriminator(seq, th.tensor([5]))
    long = model.discriminator(padded, th.tensor([5]))
    th.testing.assert_close(short, long)


def test_filter_switch(cartpole_demos):
    keep_all = SAIL(
        "MlpPolicy", "CartPole-v1", cartpole_demos, seed=0, discriminator_filter=False, **FAST
    ).learn(800)
    strict = SAIL(
        "MlpPolicy", "CartPole-v1", cartpole_demos, seed=0, filter_threshold=1.0, **FAST
    ).learn(800)
    traj = keep_all.replay_buffer.sample(1, np.random.default_rng(0))[0]
    probs = strict.teacher_probability(traj)
    assert probs.shape == (len(traj),) and ((probs >= 0) & (probs <= 1)).all()
    # without the filter every student transition feeds M; with threshold 1 almost none
    assert len(keep_all.idm_buffer) > len(strict.idm_buffer)


# --------------------------------------------------------------------- bad input
def test_declares_its_supported_action_spaces():
    # as SB3's algorithms do; the refusals of other spaces are in test_bad_input's env table
    assert SAIL.supported_action_spaces == (gym.spaces.Discrete, gym.spaces.Box)
    for env_id in ("CartPole-v1", "Pendulum-v1"):
        model = SAIL("MlpPolicy", env_id, **FAST)
        assert isinstance(model.action_space, SAIL.supported_action_spaces)


def test_demos_that_do_not_match_the_env(walk_demos):
    from sail_sb3.demos import DemonstrationError

    with pytest.raises(DemonstrationError, match="shape"):
        SAIL("MlpPolicy", "CartPole-v1", demonstrations=walk_demos)


# the tables of bad arguments, spaces and files for every algorithm: tests/test_bad_input.py


@pytest.mark.parametrize("budget", [0, -5, 2.5])
def test_non_positive_budget(budget, walk_demos):
    with pytest.raises(ValueError, match="total_timesteps"):
        fast_model(walk_demos).learn(budget)


def test_budget_smaller_than_random_phase(walk_demos):
    with pytest.raises(ValueError, match="random phase"):
        fast_model(walk_demos).learn(100)


def test_get_set_parameters_transfers_every_model(walk_demos):
    trained = fast_model(walk_demos).learn(600)
    fresh = fast_model(walk_demos, seed=1)
    params = trained.get_parameters()
    assert {"policy", "idm", "generator", "discriminator", "generator_optimizer"} <= set(params)
    fresh.set_parameters(params)
    obs = np.linspace(-10, 10, 50, dtype=np.float32).reshape(-1, 1)
    np.testing.assert_array_equal(
        trained.predict(obs, deterministic=True)[0], fresh.predict(obs, deterministic=True)[0]
    )


def test_tensorboard_log(tmp_path, walk_demos):
    pytest.importorskip("tensorboard", reason="tensorboard is not installed")
    model = fast_model(walk_demos, tensorboard_log=str(tmp_path))
    model.learn(600, tb_log_name="walk")
    runs = list(tmp_path.glob("walk_*"))
    assert runs and list(runs[0].glob("events.out.tfevents.*"))


def test_checkpoint_with_buffers_continues_without_new_random_phase(tmp_path, walk_demos):
    model = fast_model(walk_demos).learn(800)
    model.save(tmp_path / "m", include_buffers=True)
    with zipfile.ZipFile(tmp_path / "m.zip") as zf:
        assert "lfo_buffers.npz" in zf.namelist()
    loaded = SAIL.load(tmp_path / "m", env=WalkEnv(), demonstrations=walk_demos)
    assert len(loaded.idm_buffer) == len(model.idm_buffer)
    assert len(loaded.replay_buffer) == len(model.replay_buffer)
    np.testing.assert_array_equal(
        loaded.idm_buffer.state("")["obs"], model.idm_buffer.state("")["obs"]
    )
    start = loaded.num_timesteps
    loaded.learn(200, reset_num_timesteps=False)
    # no second random phase (300 steps): only rollouts of 64 steps were taken
    assert loaded.num_timesteps - start == 200


def test_save_is_atomic(tmp_path, walk_demos, monkeypatch):
    model = fast_model(walk_demos).learn(600)
    model.save(tmp_path / "m")
    before = (tmp_path / "m.zip").read_bytes()

    def crash(*args, **kwargs):
        raise KeyboardInterrupt("killed mid-save")

    monkeypatch.setattr("stable_baselines3.common.base_class.save_to_zip_file", crash)
    with pytest.raises(KeyboardInterrupt):
        model.save(tmp_path / "m")
    assert (tmp_path / "m.zip").read_bytes() == before
    assert os.listdir(tmp_path) == ["m.zip"]  # no temporary file left behind
    SAIL.load(tmp_path / "m")
