"""GAIfO (imitation's GAIL with a state-only discriminator): construction, training, save/load.

Needs ``imitation`` (compat stack) except the import tests. The learning test asserts a weak
threshold (P >= 0.3 on CartPole after 20k steps, fixed seed, about 30 s on one core); the
benchmark (``benchmarks.run``) measures GAIfO properly.
"""

from __future__ import annotations

import numpy as np
import pytest

import sail_sb3
import sail_sb3.gaifo.gaifo as gaifo_module
from sail_sb3.demos import collect_trajectories, load_demonstrations
from sail_sb3.evaluation import evaluate, performance, random_return
from sail_sb3.gaifo import GAIFO, GAIfO, placeholder_transitions
from sail_sb3.teachers import scripted_teacher
from tests.conftest import requires_imitation

ENV = "CartPole-v1"
TINY = dict(n_envs=2, demo_batch_size=64, n_disc_updates_per_round=2, gen_kwargs={"batch_size": 64})


@pytest.fixture(scope="module")
def demos() -> list:
    return collect_trajectories(scripted_teacher(ENV), ENV, 3)


def test_exported_and_importable_without_imitation() -> None:
    assert sail_sb3.GAIFO is GAIFO is GAIfO
    assert "GAIFO" in sail_sb3.__all__


def test_construction_without_imitation_names_the_extra(monkeypatch, demos) -> None:
    monkeypatch.setattr(gaifo_module, "imitation_available", lambda: False)
    with pytest.raises(ImportError, match=r"pip install sail-sb3\[imitation\]"):
        GAIFO("MlpPolicy", ENV, demonstrations=demos)


@requires_imitation
def test_trains_a_tiny_budget(demos) -> None:
    model = GAIFO(
        "MlpPolicy", ENV, demonstrations=demos, seed=0, allow_variable_horizon=True, **TINY
    )
    model.learn(500)
    assert model.num_timesteps >= 500  # whole rollouts of n_envs * n_steps = 64 steps
    assert model.num_timesteps % 64 == 0
    assert 0.0 <= model.last_train_stats["discriminator_accuracy"] <= 1.0
    assert np.isfinite(model.last_train_stats["generator_loss"])
    assert len(model.train_history) == model.num_timesteps // 64
    obs = np.zeros((3, 4), dtype=np.float32)
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (3,)
    assert model.policy is model.gen_algo.policy


@requires_imitation
def test_needs_demonstrations_and_a_known_generator(demos) -> None:
    with pytest.raises(ValueError, match="demonstrations"):
        GAIFO("MlpPolicy", ENV)
    with pytest.raises(ValueError, match="gen_algo"):
        GAIFO("MlpPolicy", ENV, demonstrations=demos, gen_algo="dqn")


@requires_imitation
def test_variable_horizon_is_refused_unless_allowed(demos) -> None:
    model = GAIFO("MlpPolicy", ENV, demonstrations=demos, seed=0, **TINY)
    with pytest.raises(ValueError, match="horizon"):
        model.learn(500)


@requires_imitation
def test_reward_net_ignores_actions(demos) -> None:
    model = GAIFO(
        "MlpPolicy", ENV, demonstrations=demos, seed=0, allow_variable_horizon=True, **TINY
    )
    model.learn(256)  # move the weights and the running normalisation off their initial values
    assert not model.reward_net.use_action
    tr = placeholder_transitions(load_demonstrations(demos), model.action_space)
    assert np.all(tr.acts == 0)  # placeholders, never the teacher's actions
    rewards = [
        model.trainer.reward_train.predict_processed(tr.obs, acts, tr.next_obs, tr.dones)
        for acts in (tr.acts, np.ones_like(tr.acts), np.asarray(demos[0].acts[:1]).repeat(len(tr)))
    ]
    np.testing.assert_array_equal(rewards[0], rewards[1])
    np.testing.assert_array_equal(rewards[0], rewards[2])
    changed = model.trainer.reward_train.predict_processed(
        tr.obs, tr.acts, tr.next_obs + 1.0, tr.dones
    )
    assert not np.allclose(changed, rewards[0])  # but it does read (s, s')


@requires_imitation
def test_reward_option_sets_the_generators_reward_not_the_discriminators_training(demos) -> None:
    models = {}
    for reward in ("gail", "log-d"):
        model = GAIFO(
            "MlpPolicy",
            ENV,
            demonstrations=demos,
            seed=0,
            allow_variable_horizon=True,
            reward=reward,
            **TINY,
        )
        assert model.reward == reward
        model.learn(256)
        models[reward] = model
    for reward, model in models.items():
        tr = placeholder_transitions(load_demonstrations(demos), model.action_space)
        # what the generator's environment returns: a function of D's logit L on (s, s')
        logit = model.reward_net.predict_processed(tr.obs, tr.acts, tr.next_obs, tr.dones)
        got = model.trainer.venv_wrapped.reward_fn(tr.obs, tr.acts, tr.next_obs, tr.dones)
        want = np.logaddexp(0, logit) if reward == "gail" else -np.logaddexp(0, -logit)
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)
        # and what PPO was trained on: positive (a survival bonus) or negative (a step cost)
        rewards = model.gen_algo.rollout_buffer.rewards
        assert (rewards > 0).all() if reward == "gail" else (rewards < 0).all()
    # the first rollout comes from the same initial policy, so D's first round is the same;
    # the generators, trained on the two rewards, then differ
    gail, log_d = models["gail"].train_history, models["log-d"].train_history
    assert gail[0] == log_d[0]
    assert gail[-1] != log_d[-1]


@requires_imitation
def test_an_unknown_reward_is_refused(demos) -> None:
    with pytest.raises(ValueError, match=r"reward must be one of \['gail', 'log-d'\]"):
        GAIFO("MlpPolicy", ENV, demonstrations=demos, reward="airl")


@requires_imitation
def test_save_load_predict_round_trip(demos, tmp_path) -> None:
    model = GAIFO(
        "MlpPolicy", ENV, demonstrations=demos, seed=0, allow_variable_horizon=True, **TINY
    )
    model.learn(256)
    path = model.save(tmp_path / "gaifo")
    assert path.suffix == ".zip"
    loaded = GAIFO.load(path)
    obs = np.random.default_rng(0).normal(size=(16, 4)).astype(np.float32)
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
    assert type(loaded) is type(model.gen_algo)
    assert evaluate(loaded, ENV, n_episodes=2).n_episodes == 2


@requires_imitation
def test_learns_cartpole(demos) -> None:
    teacher_demos = collect_trajectories(scripted_teacher(ENV), ENV, 10)
    model = GAIFO(
        "MlpPolicy", ENV, demonstrations=teacher_demos, seed=0, allow_variable_horizon=True
    )
    model.learn(20_000)
    aer = evaluate(model, ENV, n_episodes=20).mean_return
    rand = random_return(ENV, n_episodes=20).mean_return
    teacher = evaluate(scripted_teacher(ENV), ENV, n_episodes=20).mean_return
    assert performance(aer, rand, teacher) >= 0.3


@requires_imitation
def test_same_seed_same_run_different_seed_differs(demos) -> None:
    def run(seed: int):
        model = GAIFO(
            "MlpPolicy", ENV, demonstrations=demos, seed=seed, allow_variable_horizon=True, **TINY
        )
        model.learn(256)
        obs = np.random.default_rng(0).normal(size=(16, 4)).astype(np.float32)
        probs = model.policy.get_distribution(model.policy.obs_to_tensor(obs)[0]).distribution.probs
        return probs.detach().numpy(), [dict(h) for h in model.train_history]

    a_probs, a_hist = run(0)
    b_probs, b_hist = run(0)
    c_probs, c_hist = run(1)
    np.testing.assert_array_equal(a_probs, b_probs)  # identical weights
    assert a_hist == b_hist  # identical logged losses, round by round
    assert not np.array_equal(a_probs, c_probs) and a_hist != c_hist


@requires_imitation
def test_normalize_obs_standardises_the_generator_and_survives_save_load(tmp_path) -> None:
    from imitation.policies.base import NormalizeFeaturesExtractor

    env = "Pendulum-v1"  # observations of scale ~1-8: the running statistics must move
    box_demos = collect_trajectories(scripted_teacher(env), env, 2)
    model = GAIFO("MlpPolicy", env, demonstrations=box_demos, seed=0, normalize_obs=True, **TINY)
    for policy_part in (model.policy.features_extractor, model.policy.pi_features_extractor):
        assert isinstance(policy_part, NormalizeFeaturesExtractor)
    norm = model.policy.features_extractor.normalize
    assert np.allclose(norm.running_var.numpy(), 1.0)  # RunningNorm's initial state
    model.learn(256)
    # PPO's epochs ran the generator's observations through it: the statistics are theirs
    assert not np.allclose(norm.running_var.numpy(), 1.0)
    assert float(norm.running_var[2]) > 1.0  # the angular velocity, in [-8, 8]
    path = model.save(tmp_path / "gaifo_norm")
    loaded = GAIFO.load(path)
    np.testing.assert_array_equal(
        loaded.policy.features_extractor.normalize.running_mean.numpy(),
        norm.running_mean.numpy(),
    )
    obs = np.random.default_rng(0).normal(size=(16, 3)).astype(np.float32)
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


@requires_imitation
def test_normalize_obs_refuses_a_second_features_extractor(demos) -> None:
    from stable_baselines3.common.torch_layers import FlattenExtractor

    with pytest.raises(ValueError, match="features_extractor_class"):
        GAIFO(
            "MlpPolicy",
            ENV,
            demonstrations=demos,
            normalize_obs=True,
            gen_kwargs={"policy_kwargs": {"features_extractor_class": FlattenExtractor}},
        )


@requires_imitation
def test_normalize_obs_refuses_image_observations() -> None:
    from sail_sb3.envs.dot import moving_dot_controller

    def dot_teacher(obs: np.ndarray) -> np.ndarray:
        return np.array([moving_dot_controller(o) for o in obs])

    frames = collect_trajectories(dot_teacher, "MovingDot-v0", 1, seed=0)
    with pytest.raises(ValueError, match="normalize_obs=True is for vector observations"):
        GAIFO("CnnPolicy", "MovingDot-v0", demonstrations=frames, n_envs=1, normalize_obs=True)
