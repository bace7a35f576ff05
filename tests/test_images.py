"""Image observations: CnnPolicy, uint8 storage, M's encoder, G and D on features (MovingDot)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.torch_layers import NatureCNN

from sail_sb3 import BCO, IUPE, SAIL
from sail_sb3.common.policies import LfOCnnPolicy, LfOPolicy
from sail_sb3.demos import DemonstrationError, collect_trajectories
from sail_sb3.envs.dot import MovingDotEnv, moving_dot_controller
from sail_sb3.evaluation import evaluate_performance
from sail_sb3.teachers import ScriptedTeacher

ENV = "MovingDot-v0"
#: A fast loop for the 40 x 40 MovingDot (two fits of M and pi per 2,000 rollout steps).
FAST = dict(n_random_steps=2000, n_steps=1000, policy_gradient_steps=200, idm_gradient_steps=200)


def dot_teacher(obs: np.ndarray) -> np.ndarray:
    return np.array([moving_dot_controller(o) for o in obs])


@pytest.fixture(scope="module")
def dot_demos():
    return collect_trajectories(dot_teacher, ENV, 25, seed=0)


@pytest.fixture(scope="module")
def trained_bco(dot_demos):
    return BCO("CnnPolicy", ENV, dot_demos, seed=0, **FAST).learn(2000)


def _performance(model) -> float:
    teacher = ScriptedTeacher(ENV, moving_dot_controller)
    return evaluate_performance(model, ENV, teacher, n_episodes=50).performance


def test_frames_are_channel_last_uint8_and_transposed_for_the_cnn(dot_demos):
    assert dot_demos[0].obs.dtype == np.uint8 and dot_demos[0].obs.shape[1:] == (40, 40, 1)
    model = SAIL("CnnPolicy", ENV, dot_demos, seed=0, **FAST)
    # SB3 wraps the channel-last env in VecTransposeImage; the demos are transposed alike.
    assert model.observation_space.shape == (1, 40, 40)
    assert isinstance(model.policy, LfOCnnPolicy)
    assert isinstance(model.policy.features_extractor, NatureCNN)
    assert isinstance(model.idm.encoder, NatureCNN)
    assert model.policy.obs_norm is None  # pixels are scaled to [0, 1], not standardised
    obs, _ = model._teacher
    assert obs.dtype == th.uint8 and tuple(obs.shape[1:]) == (1, 40, 40)
    np.testing.assert_array_equal(obs[0].numpy(), dot_demos[0].obs[0].transpose(2, 0, 1))


def test_buffers_store_uint8_frames(dot_demos):
    model = SAIL("CnnPolicy", ENV, dot_demos, seed=0, **FAST).learn(3000)
    buf = model.idm_buffer
    assert buf.obs.dtype == np.uint8 and buf.next_obs.dtype == np.uint8
    assert buf.obs.nbytes == buf.capacity * 40 * 40  # one byte per pixel, no float copy
    assert buf.capacity == 50_000  # the image default
    assert model.replay_buffer.capacity == 20_000
    trajs = model.replay_buffer.sample(3, np.random.default_rng(0))
    assert all(t.obs.dtype == np.uint8 and t.obs.shape[1:] == (1, 40, 40) for t in trajs)


def test_bco_learns_moving_dot_from_frames(trained_bco):
    assert trained_bco.last_train_stats["idm_accuracy"] > 0.75  # 'stay' = bumping into a wall
    assert _performance(trained_bco) >= 0.9


def test_sail_learns_moving_dot_from_frames(dot_demos):
    model = SAIL("CnnPolicy", ENV, dot_demos, seed=0, **FAST).learn(4000)
    assert model.last_train_stats["completed_episodes"] > 0  # rollouts, D and filter ran
    assert _performance(model) >= 0.9


def test_iupe_without_goal_runs_on_frames(dot_demos):
    model = IUPE("CnnPolicy", ENV, dot_demos, seed=0, **FAST).learn(3000)
    assert model.idm_buffer.obs.dtype == np.uint8


def test_save_load_gives_identical_actions(trained_bco, tmp_path):
    obs = np.stack([MovingDotEnv().reset(seed=s)[0] for s in range(20)])  # channel-last
    expected, _ = trained_bco.predict(obs, deterministic=True)
    trained_bco.save(tmp_path / "bco.zip")
    loaded = BCO.load(tmp_path / "bco.zip")
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], expected)
    trained_bco.policy.save(tmp_path / "pi.pt")  # weights-only policy file
    policy = LfOPolicy.load(tmp_path / "pi.pt")
    assert isinstance(policy.features_extractor, NatureCNN)
    np.testing.assert_array_equal(policy.predict(obs, deterministic=True)[0], expected)


def test_image_space_saved_as_scalar_bounds(trained_bco, tmp_path):
    from sail_sb3.common.policies import space_from_dict, space_to_dict

    d = space_to_dict(trained_bco.observation_space)
    assert d["low"] == 0 and d["high"] == 255 and d["shape"] == [1, 40, 40]
    assert space_from_dict(d) == trained_bco.observation_space


def _pi_grad_norm(model: SAIL, loss: th.Tensor) -> float:
    model.policy.zero_grad()
    model.idm.zero_grad()
    loss.backward()
    return sum(float(p.grad.abs().sum()) for p in model.policy.parameters() if p.grad is not None)


def _grad_sum(module: th.nn.Module) -> float:
    return sum(float(p.grad.abs().sum()) for p in module.parameters() if p.grad is not None)


@pytest.fixture(scope="module")
def sail_pair(dot_demos):
    """Two SAILs after a rollout phase: all losses on, and G / adversarial losses off."""
    on = SAIL("CnnPolicy", ENV, dot_demos, seed=0, **FAST).learn(3000)
    off = SAIL(
        "CnnPolicy", ENV, dot_demos, seed=0, generator_loss=False, adversarial_loss=False, **FAST
    ).learn(3000)
    return on, off


def test_generator_and_adversarial_gradients_reach_pi_not_m(sail_pair):
    on, off = sail_pair
    obs, next_obs = on._teacher
    assert _pi_grad_norm(on, on.generator_policy_loss(obs[:64], next_obs[:64])) > 0
    assert _grad_sum(on.idm) == 0  # phi(s) is a fixed input of G: M learns from its own loss
    assert _pi_grad_norm(off, off.generator_policy_loss(obs[:64], next_obs[:64])) == 0
    windows = on._student_windows(4)
    assert _pi_grad_norm(on, on.adversarial_policy_loss(windows)) > 0
    assert _grad_sum(on.idm) == 0


def test_discriminator_step_leaves_pi_unchanged(sail_pair):
    on, _ = sail_pair
    before = [p.detach().clone() for p in on.policy.parameters()]
    on.discriminator_step()
    assert all(th.equal(a, b) for a, b in zip(before, on.policy.parameters(), strict=True))


def test_wrong_frame_size_is_a_clear_error():
    frames = [np.zeros((5, 32, 32, 1), dtype=np.uint8)]
    with pytest.raises(DemonstrationError, match="shape"):
        SAIL("CnnPolicy", ENV, frames, seed=0, **FAST)


def test_float_frames_for_an_image_space_are_refused():
    frames = [np.zeros((5, 40, 40, 1), dtype=np.float32)]
    with pytest.raises(DemonstrationError, match="dtype"):
        BCO("CnnPolicy", ENV, frames, seed=0, **FAST)


class DictDot(gym.ObservationWrapper):
    """MovingDot with its frame inside a Dict observation."""

    def __init__(self) -> None:
        super().__init__(MovingDotEnv())
        self.observation_space = gym.spaces.Dict({"frame": self.env.observation_space})

    def observation(self, observation):
        return {"frame": observation}


def test_dict_observations_are_refused():
    with pytest.raises(TypeError, match="Box observation space"):
        SAIL("CnnPolicy", DictDot(), seed=0)


def test_cnn_policy_on_vector_observations_is_refused():
    with pytest.raises((AssertionError, ValueError, TypeError), match="image|NatureCNN|channel"):
        BCO("CnnPolicy", "CartPole-v1", seed=0)


def test_sail_reads_video_demonstrations_with_the_envs_frame_processing(tmp_path):
    """Videos of a pixel env become exactly its (transposed) observations inside the model."""
    import gymnasium as gym

    from sail_sb3.teachers import load_teacher

    env = gym.make("PixelCartPole-v1")
    trajs = collect_trajectories(
        load_teacher("PixelCartPole-v1"), env, 2, seed=0, video_dir=tmp_path / "videos"
    )
    model = BCO("CnnPolicy", "PixelCartPole-v1", tmp_path / "videos", seed=0)
    assert model.observation_space.shape == (4, 64, 64)
    for loaded, online in zip(model.demonstrations.observations, trajs, strict=True):
        np.testing.assert_array_equal(loaded, online.obs.transpose(0, 3, 1, 2))


@pytest.mark.parametrize("env_id", ["PixelCartPole-v1", "PixelMiniGrid-Empty-6x6-v0"])
def test_privileged_teachers_are_bound_to_the_evaluation_env(env_id):
    from sail_sb3.evaluation import evaluate
    from sail_sb3.teachers import load_teacher

    teacher = load_teacher(env_id)
    with pytest.raises(ValueError, match="not bound"):
        teacher.predict(np.zeros((1, 4, 64, 64), dtype=np.uint8))
    result = evaluate(teacher, env_id, n_episodes=3)
    assert result.mean_return >= (500 if env_id == "PixelCartPole-v1" else 0.9)
    with pytest.raises(ValueError, match="n_envs=1"):
        evaluate(teacher, env_id, n_episodes=2, n_envs=2)
