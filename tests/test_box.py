"""Continuous (Box) actions and offset Discrete actions for every algorithm of the LfO family.

The action-space design of :mod:`sail_sb3.common.actions`: identity-style learning tests on a
2-D continuous walk with asymmetric bounds (the LfO analogue of SB3's ``IdentityEnvBox``),
``Discrete.start`` honoured, actions stored in the space's shape and dtype, save/load, and
and SB3's and imitation's tools on Box models.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.evaluation import evaluate_policy

from sail_sb3 import BCO, IUPE, SAIL
from sail_sb3.common.actions import CategoricalHead, GaussianHead, make_action_head
from sail_sb3.common.policies import LfOPolicy
from sail_sb3.demos import collect_trajectories
from tests.conftest import requires_imitation
from tests.envs import BoxWalkEnv, OffsetWalkEnv, box_walk_teacher, offset_walk_teacher

ALGOS = [SAIL, BCO, IUPE]
#: IUPE's goal on the walks: every complete episode counts (the walk has no goal state).
EXTRA: dict[type, dict[str, Any]] = {
    SAIL: {},
    BCO: {},
    IUPE: {"goal_fn": lambda t: True},
}
LEARN = dict(n_random_steps=1000, n_steps=200, policy_gradient_steps=200, idm_gradient_steps=200)
FAST = dict(
    n_random_steps=200,
    n_steps=40,
    policy_gradient_steps=10,
    idm_gradient_steps=10,
    disc_gradient_steps=2,
    disc_seq_len=8,
)


@pytest.fixture(scope="module")
def box_demos():
    return collect_trajectories(box_walk_teacher, BoxWalkEnv(), 10, seed=0)


def mean_return(act, episodes: int = 20, seed: int = 1_000_000) -> float:
    """Mean return on held-out episodes (seeds never used for the demonstrations)."""
    env = BoxWalkEnv()
    returns = []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        total, done = 0.0, False
        while not done:
            obs, reward, term, trunc, _ = env.step(act(obs))
            total += float(reward)
            done = term or trunc
        returns.append(total)
    return float(np.mean(returns))


def box_p(model: Any) -> float:
    """P = (return - random) / (teacher - random) on held-out episodes."""
    rng = np.random.default_rng(0)
    space = BoxWalkEnv().action_space
    random = mean_return(lambda o: rng.uniform(space.low, space.high).astype(np.float32))
    teacher = mean_return(lambda o: box_walk_teacher(o[None])[0])
    learner = mean_return(lambda o: model.predict(o, deterministic=True)[0])
    return (learner - random) / (teacher - random)


def fast(cls: type, demos: Any, **kwargs: Any) -> Any:
    params = {**(FAST if cls is SAIL else {k: v for k, v in FAST.items() if "disc" not in k})}
    return cls(
        "MlpPolicy",
        BoxWalkEnv(),
        demonstrations=demos,
        seed=0,
        **{**params, **EXTRA[cls]},
        **kwargs,
    )


# ------------------------------------------------------------------------------- learning
@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
def test_learns_continuous_walk(cls, box_demos):
    model = cls("MlpPolicy", BoxWalkEnv(), box_demos, seed=0, **LEARN, **EXTRA[cls]).learn(2000)
    assert box_p(model) >= 0.9


def test_nll_bc_loss_learns_continuous_walk(box_demos):
    model = SAIL("MlpPolicy", BoxWalkEnv(), box_demos, seed=0, bc_loss="nll", **LEARN)
    model.learn(2000)
    assert box_p(model) >= 0.9


def test_default_bc_loss_per_space(box_demos):
    assert fast(SAIL, box_demos).bc_loss == "mse"
    assert SAIL("MlpPolicy", OffsetWalkEnv(), n_random_steps=10).bc_loss == "nll"


@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
def test_discrete_start_is_honoured(cls):
    # OffsetWalkEnv refuses any action outside Discrete(3, start=-1): the random phase, the
    # rollouts and predict() all have to speak the space's own values.
    demos = collect_trajectories(offset_walk_teacher, OffsetWalkEnv(), 10, seed=0)
    model = cls(
        "MlpPolicy",
        OffsetWalkEnv(),
        demos,
        seed=0,
        n_random_steps=1500,
        n_steps=256,
        **({"alpha": 0.2} if cls is BCO else EXTRA[cls]),
    ).learn(3000)
    assert set(np.unique(model.idm_buffer.state("")["acts"])) == {-1, 0, 1}
    obs = np.array([[x] for x in range(-8, 9)], dtype=np.float32)
    actions, _ = model.predict(obs, deterministic=True)
    assert (actions == 1).all()


# ------------------------------------------------------------------------- storage, units
@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
def test_actions_are_stored_in_the_space_shape_and_dtype(cls, box_demos):
    model = fast(cls, box_demos, **({"alpha": 0.5} if cls is BCO else {})).learn(400)
    space = model.action_space
    stored = model.idm_buffer.state("")["acts"]
    assert stored.shape == (len(model.idm_buffer), 2) and stored.dtype == np.float32
    assert ((stored >= space.low) & (stored <= space.high)).all()
    # uniform over the asymmetric box: the second dimension reaches well below -1
    assert stored[:, 1].min() < -2.0 and stored[:, 0].min() >= -1.0
    traj = model.replay_buffer.sample(1, np.random.default_rng(0))[0]
    assert traj.acts.shape == (len(traj), 2) and traj.acts.dtype == np.float32
    assert all(space.contains(a) for a in traj.acts)


def test_stochastic_predictions_stay_inside_the_bounds(box_demos):
    model = fast(SAIL, box_demos)
    obs = np.random.default_rng(0).uniform(-8, 8, size=(500, 2)).astype(np.float32)
    for deterministic in (False, True):
        actions, _ = model.predict(obs, deterministic=deterministic)
        assert actions.shape == (500, 2) and actions.dtype == np.float32
        assert all(model.action_space.contains(a) for a in actions)


def test_action_units_round_trip():
    space = BoxWalkEnv().action_space
    head = make_action_head(space)
    assert isinstance(head, GaussianHead) and head.param_dim == 4 and head.encoding_dim == 2
    acts = head.sample_uniform(np.random.default_rng(0), 100)
    internal = head.to_internal(acts, th.device("cpu"))
    assert internal.min() >= -1 and internal.max() <= 1
    th.testing.assert_close(head.to_env(internal), th.as_tensor(acts), atol=1e-5, rtol=0)
    # the bounds map to -1 and +1
    corners = head.to_internal(np.stack([space.low, space.high]), th.device("cpu"))
    th.testing.assert_close(corners, th.tensor([[-1.0, -1.0], [1.0, 1.0]]))
    offset = make_action_head(OffsetWalkEnv().action_space)
    assert isinstance(offset, CategoricalHead)
    assert offset.to_internal(np.array([-1, 0, 1]), th.device("cpu")).tolist() == [0, 1, 2]


def test_log_prob_is_sb3s_distribution():
    # The head's distributions are SB3's own objects: log_prob is Normal's, summed over dims.
    head = make_action_head(BoxWalkEnv().action_space)
    params = th.tensor([[0.1, -0.2, -1.0, 0.5]])
    action = th.tensor([[0.3, 0.0]])
    normal = th.distributions.Normal(params[:, :2], params[:, 2:].exp())
    th.testing.assert_close(head.log_prob(params, action), normal.log_prob(action).sum(-1))


def test_squashed_policy(box_demos):
    model = fast(SAIL, box_demos, policy_kwargs={"squash_output": True}).learn(400)
    obs = np.random.default_rng(0).uniform(-8, 8, size=(200, 2)).astype(np.float32)
    actions, _ = model.predict(obs, deterministic=False)
    assert all(model.action_space.contains(a) for a in actions)
    assert type(model.policy.get_distribution(th.as_tensor(obs))).__name__ == (
        "SquashedDiagGaussianDistribution"
    )


# ------------------------------------------------------------------------- save and load
@pytest.mark.parametrize("cls", ALGOS, ids=lambda c: c.__name__)
def test_save_load_identical_actions(cls, box_demos, tmp_path):
    model = fast(cls, box_demos, **({"alpha": 0.5} if cls is BCO else {})).learn(400)
    model.save(tmp_path / "m.zip", include_buffers=True)
    loaded = cls.load(tmp_path / "m.zip", env=BoxWalkEnv(), demonstrations=box_demos, **EXTRA[cls])
    obs = np.random.default_rng(1).uniform(-8, 8, size=(64, 2)).astype(np.float32)
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0]
    )
    np.testing.assert_array_equal(
        model.idm_buffer.state("")["acts"], loaded.idm_buffer.state("")["acts"]
    )
    assert loaded.idm_buffer.acts.dtype == np.float32
    loaded.learn(200, reset_num_timesteps=False)  # and goes on training
    # the policy file alone, loaded with weights_only
    model.policy.save(tmp_path / "pi.pt")
    pi = LfOPolicy.load(tmp_path / "pi.pt")
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], pi.predict(obs, deterministic=True)[0]
    )


def test_same_seed_same_run(box_demos):
    a, b = (fast(SAIL, box_demos, generator_action="sample").learn(400) for _ in range(2))
    for p, q in zip(a.policy.parameters(), b.policy.parameters(), strict=True):
        assert th.equal(p, q)


# The gradient paths of G and D for Box actions are tested with the Discrete ones, in
# tests/test_sail.py (GRADIENT_CASES).


# ------------------------------------------------------------------------- SB3, imitation
def test_evaluate_policy_accepts_model_and_policy(box_demos):
    model = fast(SAIL, box_demos).learn(400)
    for agent in (model, model.policy):
        mean, _ = evaluate_policy(agent, BoxWalkEnv(), n_eval_episodes=2, warn=False)
        assert np.isfinite(mean)


@requires_imitation
def test_imitation_rollout_accepts_model(box_demos):
    from imitation.data import rollout
    from stable_baselines3.common.vec_env import DummyVecEnv

    model = fast(SAIL, box_demos).learn(400)
    venv = DummyVecEnv([BoxWalkEnv])
    trajs = rollout.generate_trajectories(
        model, venv, rollout.make_min_episodes(2), rng=np.random.default_rng(0)
    )
    assert len(trajs) >= 2
    assert all(t.acts.shape == (len(t.obs) - 1, 2) for t in trajs)


@pytest.mark.parametrize("mode", ["straight_through", "soft", "gumbel"])
def test_discrete_generator_modes_are_refused_for_box(box_demos, mode):
    with pytest.raises(ValueError, match="must be 'mean' or 'sample' for a Box action space"):
        fast(SAIL, box_demos, generator_action=mode)


def test_policy_obs_norm_on_teacher_and_random_states(box_demos):
    # exactly the random phase (200 steps): I^s and its held-out part are the random states
    teacher_only = fast(SAIL, box_demos).learn(200)
    both = fast(SAIL, box_demos, policy_obs_norm="teacher+random").learn(200)
    teacher = teacher_only._teacher[0].numpy()
    th.testing.assert_close(teacher_only.policy.obs_norm.mean, th.as_tensor(teacher.mean(0)))
    random = both.idm_buffer.state("")["obs"]
    union = np.concatenate([teacher, random, both._idm_holdout_data[0].numpy()])
    th.testing.assert_close(
        both.policy.obs_norm.mean, th.as_tensor(union.mean(0)), atol=1e-5, rtol=0
    )
    th.testing.assert_close(both.policy.obs_norm.std, th.as_tensor(union.std(0)), atol=1e-5, rtol=0)


def test_policy_obs_norm_none_feeds_raw_observations_and_stays_so_after_load(box_demos, tmp_path):
    model = fast(SAIL, box_demos, policy_obs_norm="none").learn(200)
    norm = model.policy.obs_norm
    assert bool(norm.fitted)
    th.testing.assert_close(norm.mean, th.zeros_like(norm.mean))
    th.testing.assert_close(norm.std, th.ones_like(norm.std))
    obs = th.as_tensor(model._teacher[0][:5])
    th.testing.assert_close(norm(obs), obs)
    model.save(tmp_path / "raw.zip")
    loaded = SAIL.load(tmp_path / "raw.zip")
    assert loaded.policy_obs_norm == "none"
    th.testing.assert_close(loaded.policy.obs_norm.std, th.ones_like(norm.std))


# --------------------------------------------------------------------------------------------
# SB3's initialisation (ortho_init): small actions are cloned
# --------------------------------------------------------------------------------------------


def _box_policy(**kwargs: Any) -> LfOPolicy:
    from gymnasium import spaces

    obs_space = spaces.Box(-np.inf, np.inf, (4,), np.float32)
    act_space = spaces.Box(-3.0, 3.0, (1,), np.float32)
    return LfOPolicy(obs_space, act_space, net_arch=[64, 64], **kwargs)


def test_ortho_init_is_sb3s_initialisation():
    th.manual_seed(0)
    pi = _box_policy(ortho_init=True)
    linears = [m for m in pi.net.modules() if isinstance(m, th.nn.Linear)]
    assert len(linears) == 5  # two hidden layers, their gated residuals, the output
    for layer in linears:
        assert th.count_nonzero(layer.bias) == 0
    for layer in linears[:-1]:  # square or wide: W W^T = 2 I on the smaller side
        w = layer.weight
        small = w @ w.T if w.shape[0] <= w.shape[1] else w.T @ w
        th.testing.assert_close(small, 2.0 * th.eye(len(small)), atol=1e-4, rtol=0)
    out = linears[-1].weight
    th.testing.assert_close(out @ out.T, 1e-4 * th.eye(len(out)), atol=1e-7, rtol=0)
    # the default stays PyTorch's (the published discrete results were made with it)
    assert not _box_policy().ortho_init
    assert any(
        th.count_nonzero(m.bias) for m in _box_policy().net.modules() if isinstance(m, th.nn.Linear)
    )


def test_ortho_init_clones_actions_a_thousandth_of_the_range(tmp_path):
    # InvertedPendulum's LQR teacher: states within ~0.005 of upright, forces ~0.002 of the
    # [-3, 3] range. A linear teacher on such states, cloned with the MSE loss.
    rng = np.random.default_rng(0)
    obs = (rng.normal(size=(4000, 4)) * [0.004, 0.0005, 0.003, 0.002]).astype(np.float32)
    gains = np.array([0.6, 7.2, 1.0, 1.3], dtype=np.float32)
    acts = (obs @ gains)[:, None]
    th.manual_seed(0)
    pi = _box_policy(ortho_init=True)
    pi.fit_input_normalizer(obs)
    head = pi.action_head
    x, y = th.as_tensor(obs), head.to_internal(acts, pi.device)
    gen = th.Generator().manual_seed(0)
    for _ in range(2000):
        idx = th.randint(len(x), (128,), generator=gen)
        loss = head.mean_loss(pi.action_params(x[idx]), y[idx])
        pi.optimizer.zero_grad()
        loss.backward()
        pi.optimizer.step()
    pred = pi.predict(obs, deterministic=True)[0]
    assert np.corrcoef(pred.ravel(), acts.ravel())[0, 1] > 0.95
    pi.save(tmp_path / "pi.pt")
    loaded = LfOPolicy.load(tmp_path / "pi.pt")
    assert loaded.ortho_init
    np.testing.assert_array_equal(loaded.predict(obs[:10], deterministic=True)[0], pred[:10])


def test_ortho_init_through_policy_kwargs_survives_save_and_load(box_demos, tmp_path):
    model = fast(SAIL, box_demos, policy_kwargs=dict(ortho_init=True)).learn(200)
    assert model.policy.ortho_init
    model.save(tmp_path / "sail.zip")
    loaded = SAIL.load(tmp_path / "sail.zip")
    assert loaded.policy.ortho_init
    obs = model._teacher[0][:8].numpy()
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
