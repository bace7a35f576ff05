"""SAIL's ablation switches and diagnostics: filter_weighting, discriminator_input,
imagination_horizon, preset, diagnostics; I^s's sampling weights."""

from __future__ import annotations

import copy
import json
import zipfile

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import configure
from torch.nn import functional as F

from sail_sb3 import SAIL
from sail_sb3.common.buffers import TransitionBuffer
from sail_sb3.demos import collect_trajectories
from sail_sb3.evaluation import evaluate_performance, random_return
from sail_sb3.sail import diagnostics as diag
from sail_sb3.sail.sail import PRESETS
from sail_sb3.teachers import scripted_teacher
from tests.envs import BoxWalkEnv, box_walk_teacher
from tests.test_sail import FAST, _pi_grad_norm

#: Every key ``diagnostics=True`` adds to an iteration's stats (with held-out teacher
#: trajectories and completed student episodes).
DIAG_KEYS = {
    "grad_norm_bc",
    "grad_norm_generator",
    "grad_norm_adversarial",
    "grad_cos_generator_bc",
    "grad_cos_adversarial_bc",
    "disc_heldout_teacher_acc",
    "disc_heldout_student_acc",
    "disc_train_teacher_acc",
    "g_error_teacher",
    "g_error_student",
    "g_error_student_taken",
}
MODELS = ("policy", "idm", "generator", "discriminator")


@pytest.fixture(scope="module")
def cartpole_demos():
    return collect_trajectories(scripted_teacher("CartPole-v1"), "CartPole-v1", 10, seed=0)


@pytest.fixture(scope="module")
def cartpole_one_demo():
    return collect_trajectories(scripted_teacher("CartPole-v1"), "CartPole-v1", 1, seed=0)


@pytest.fixture(scope="module")
def box_one_demo():
    return collect_trajectories(box_walk_teacher, BoxWalkEnv(), 1, seed=0)


def cartpole(demos, **kwargs) -> SAIL:
    return SAIL("MlpPolicy", "CartPole-v1", demos, **{"seed": 0, **FAST, **kwargs})


@pytest.fixture(scope="module")
def diag_run(cartpole_demos, tmp_path_factory):
    """A short diagnostics run with its JSON logs."""
    path = tmp_path_factory.mktemp("diag")
    model = cartpole(cartpole_demos, diagnostics=True)
    model.set_logger(configure(str(path), ["json"]))
    model.learn(1500)
    with open(path / "progress.json") as f:
        rows = [json.loads(line) for line in f]
    return model, rows


def _same_weights(a: SAIL, b: SAIL) -> bool:
    for name in MODELS:
        sd_a, sd_b = getattr(a, name).state_dict(), getattr(b, name).state_dict()
        if sd_a.keys() != sd_b.keys() or not all(th.equal(sd_a[k], sd_b[k]) for k in sd_a):
            return False
    return True


def _params(module: th.nn.Module) -> list[th.Tensor]:
    return [p.detach().clone() for p in module.parameters()]


def _unchanged(before: list[th.Tensor], module: th.nn.Module) -> bool:
    return all(th.equal(a, b) for a, b in zip(before, module.parameters(), strict=True))


# ------------------------------------------------------------------- diagnostics
def test_diagnostics_keys_present_finite_and_logged(diag_run):
    model, rows = diag_run
    stats = model.last_train_stats
    assert DIAG_KEYS <= set(stats), DIAG_KEYS - set(stats)
    assert all(np.isfinite(stats[k]) for k in DIAG_KEYS)
    for key in ("disc_heldout_teacher_acc", "disc_heldout_student_acc", "disc_train_teacher_acc"):
        assert 0.0 <= stats[key] <= 1.0
    for key in ("grad_cos_generator_bc", "grad_cos_adversarial_bc"):
        assert -1.0 - 1e-6 <= stats[key] <= 1.0 + 1e-6
    # all terms are on: their gradients reach pi
    assert stats["grad_norm_bc"] > 0 and stats["grad_norm_generator"] > 0
    assert stats["grad_norm_adversarial"] > 0
    assert 0.0 <= stats["filter_kept_fraction"] <= 1.0
    logged = set().union(*rows)
    assert {f"train/{k}" for k in DIAG_KEYS | {"filter_kept_fraction"}} <= logged
    # one history record per logged iteration, with the time axis
    assert len(model.train_history) == model._iteration == len(rows)
    assert all("timesteps" in h and "idm_loss" in h for h in model.train_history)


def test_diagnostics_hold_out_teacher_trajectories_from_d_only(diag_run):
    model, _ = diag_run
    held, train = model._disc_heldout_trajs, model._disc_train_trajs
    assert len(held) == 2 and len(train) == 8  # 20% of 10
    for window in model._teacher_windows(64):  # D's teacher windows: training ones only
        assert any(np.shares_memory(window, t) for t in train)
        assert not any(np.shares_memory(window, t) for t in held)
    # pi (and G's Eq. 2) still see every teacher pair
    assert len(model._teacher[0]) == sum(len(o) - 1 for o in model.demonstrations.observations)


def test_diagnostics_off_add_nothing(cartpole_demos):
    model = cartpole(cartpole_demos).learn(1500)
    assert not DIAG_KEYS & set(model.last_train_stats)
    assert model.train_history == [] and model._disc_heldout_trajs == []
    assert len(model._disc_train_trajs) == 10
    # the filter's verdict is logged anyway: line 12 computes it
    assert 0.0 <= model.last_train_stats["filter_kept_fraction"] <= 1.0


@pytest.mark.parametrize("space", ["discrete", "box_sample"])
def test_diagnostics_do_not_change_training(space, cartpole_one_demo, box_one_demo):
    # One teacher trajectory: nothing is held out, so the runs must be bit-identical
    # ("sample" draws pi's action into G from the training stream: diagnostics must not).
    def run(diagnostics: bool) -> SAIL:
        if space == "discrete":
            return cartpole(cartpole_one_demo, diagnostics=diagnostics).learn(1200)
        model = SAIL(
            "MlpPolicy",
            BoxWalkEnv(),
            box_one_demo,
            seed=0,
            generator_action="sample",
            diagnostics=diagnostics,
            **FAST,
        )
        return model.learn(1000)

    on, off = run(True), run(False)
    assert DIAG_KEYS - {"disc_heldout_teacher_acc"} <= set(on.last_train_stats)
    assert _same_weights(on, off)
    np.testing.assert_array_equal(on.idm_buffer.state("")["obs"], off.idm_buffer.state("")["obs"])
    common = set(off.last_train_stats)
    assert {k: on.last_train_stats[k] for k in common} == off.last_train_stats


def test_gradient_statistics_match_direct_computation(cartpole_demos):
    model = cartpole(cartpole_demos, diagnostics=True)
    obs, next_obs = model._teacher
    labels = model._label_teacher()
    idx = th.arange(64)
    params = model.policy.action_params(obs[idx])
    bc = model._bc_loss(params, labels[idx])
    g_term = model.generator_coef * model.generator_policy_loss(obs[idx], next_obs[idx], params)
    stats = diag.bc_gradient_stats(model, bc, g_term)
    pi = list(model.policy.parameters())
    g_bc = th.cat([g.reshape(-1) for g in th.autograd.grad(bc, pi, retain_graph=True)])
    g_g = th.autograd.grad(g_term, pi, retain_graph=True, allow_unused=True)
    g_g = th.cat(
        [(th.zeros_like(p) if g is None else g).reshape(-1) for g, p in zip(g_g, pi, strict=True)]
    )
    assert stats["grad_norm_bc"] == pytest.approx(float(g_bc.norm()), rel=1e-5)
    assert stats["grad_norm_generator"] == pytest.approx(float(g_g.norm()), rel=1e-5)
    assert stats["grad_cos_generator_bc"] == pytest.approx(
        float(F.cosine_similarity(g_g, g_bc, dim=0)), abs=1e-5
    )
    # the update's .grad fields are untouched by the diagnostics
    assert all(p.grad is None for p in pi)


# ------------------------------------------------------- I^s sampling weights
def _buffer(n: int = 5, capacity: int = 100) -> TransitionBuffer:
    buf = TransitionBuffer(capacity, (1,))
    x = np.arange(n, dtype=np.float32).reshape(-1, 1)
    buf.add(x, np.zeros(n, dtype=np.int64), x + 1)
    return buf


def test_unweighted_buffer_samples_as_before():
    buf = _buffer(50)
    assert not buf.weighted
    obs, _, _ = buf.sample(32, np.random.default_rng(7))
    expected = np.random.default_rng(7).integers(50, size=32)
    np.testing.assert_array_equal(obs[:, 0], expected.astype(np.float32))


def test_weighted_sampling_follows_the_weights():
    buf = _buffer(2)  # two transitions added without weights: weight 1 each
    w = np.array([0.5, 0.0, 2.0, 1.5])
    x = np.arange(2, 6, dtype=np.float32).reshape(-1, 1)
    buf.add(x, np.zeros(4, dtype=np.int64), x + 1, weights=w)
    assert buf.weighted
    np.testing.assert_array_equal(buf.state("")["weights"], [1, 1, 0.5, 0, 2, 1.5])
    obs, acts, next_obs = buf.sample(200_000, np.random.default_rng(0))
    np.testing.assert_array_equal(next_obs, obs + 1)  # rows stay together
    freq = np.bincount(obs[:, 0].astype(int), minlength=6) / len(obs)
    full = np.array([1, 1, 0.5, 0, 2, 1.5])
    np.testing.assert_allclose(freq, full / full.sum(), atol=0.005)
    assert freq[3] == 0  # a zero weight is never drawn


def test_zero_weights_never_drawn_after_wrapping():
    buf = TransitionBuffer(6, (1,))
    for start in range(0, 20, 4):  # wraps around the ring several times
        x = np.arange(start, start + 4, dtype=np.float32).reshape(-1, 1)
        buf.add(x, np.zeros(4, dtype=np.int64), x, weights=np.array([0.0, 1.0, 0.0, 3.0]))
    obs, _, _ = buf.sample(20_000, np.random.default_rng(1))
    drawn = set(obs[:, 0].astype(int))
    kept = buf.state("")
    assert drawn == set(kept["obs"][kept["weights"] > 0, 0].astype(int))


def test_buffer_weights_round_trip_and_bad_weights():
    buf = _buffer(3)
    x = np.ones((2, 1), dtype=np.float32)
    buf.add(x, np.zeros(2, dtype=np.int64), x, weights=np.array([0.25, 0.0]))
    copy_ = TransitionBuffer(100, (1,))
    copy_.restore(buf.state("idm_"), "idm_")
    np.testing.assert_array_equal(copy_.state("")["weights"], buf.state("")["weights"])
    a, b = buf.sample(100, np.random.default_rng(3)), copy_.sample(100, np.random.default_rng(3))
    np.testing.assert_array_equal(a[0], b[0])
    with pytest.raises(ValueError, match="weights has 1 entries"):
        buf.add(x, np.zeros(2, dtype=np.int64), x, weights=np.array([1.0]))
    with pytest.raises(ValueError, match="non-negative"):
        buf.add(x, np.zeros(2, dtype=np.int64), x, weights=np.array([1.0, -1.0]))
    zero = TransitionBuffer(10, (1,))
    zero.add(x, np.zeros(2, dtype=np.int64), x, weights=np.zeros(2))
    with pytest.raises(ValueError, match="weight 0"):
        zero.sample(4, np.random.default_rng(0))


def test_soft_filter_appends_everything_weighted_by_d(cartpole_demos, tmp_path):
    model = cartpole(cartpole_demos, filter_weighting="soft").learn(1500)
    weights = model.idm_buffer.state("")["weights"]
    n_random = 300 - 30  # the random phase less its held-out tenth
    assert (weights[:n_random] == 1).all()
    student = weights[n_random:]
    assert len(student) > 0 and ((student >= 0) & (student <= 1)).all()
    assert student.std() > 0  # D's probabilities, not a constant
    # line 12 appends a whole episode, weighted by D's teacher probability of its windows
    traj = model.replay_buffer.sample(1, np.random.default_rng(0))[0]
    expected = model.teacher_probability(traj)
    assert model._append_to_idm_data([traj]) == len(traj)
    weights = model.idm_buffer.state("")["weights"]
    assert len(weights) == n_random + len(student) + len(traj)
    np.testing.assert_array_equal(weights[-len(traj) :], expected.astype(np.float64))
    # checkpoints with buffers keep the weights
    model.save(tmp_path / "m", include_buffers=True)
    loaded = SAIL.load(tmp_path / "m", env="CartPole-v1", demonstrations=cartpole_demos)
    np.testing.assert_array_equal(loaded.idm_buffer.state("")["weights"], weights)
    assert loaded.filter_weighting == "soft"


# --------------------------------------------------------- discriminator_input
@pytest.fixture(scope="module")
def real_model(cartpole_demos):
    return cartpole(cartpole_demos, discriminator_input="real").learn(900)


def test_real_input_trains_d_on_real_windows(real_model):
    model = copy.deepcopy(real_model)  # the fixture stays untouched
    np_state = copy.deepcopy(model._np_rng.bit_generator.state)
    th_state = model._th_gen.get_state()

    def d_loss(student) -> float:
        """D's loss on the teacher batch and ``student(windows)``, drawn as the step draws."""
        model._np_rng.bit_generator.state = copy.deepcopy(np_state)
        model._th_gen.set_state(th_state)
        t_seq, t_len = model._teacher_batch()
        with th.no_grad():
            s_seq, s_len = student(model._student_windows(model.disc_batch_size))
        model.discriminator.train()
        with th.no_grad(), model._seeded_torch_rng():
            lt, ls = model.discriminator(t_seq, t_len), model.discriminator(s_seq, s_len)
        return float(
            F.binary_cross_entropy_with_logits(lt, th.ones_like(lt))
            + F.binary_cross_entropy_with_logits(ls, th.zeros_like(ls))
        )

    real, generated = d_loss(model._window_features), d_loss(model.reconstruct)
    model._np_rng.bit_generator.state = copy.deepcopy(np_state)
    model._th_gen.set_state(th_state)
    before_pi, before_g = _params(model.policy), _params(model.generator)
    stats = model.discriminator_step()
    assert stats["discriminator_loss"] == pytest.approx(real, rel=1e-6)
    assert real != pytest.approx(generated, rel=1e-6)
    assert _unchanged(before_pi, model.policy) and _unchanged(before_g, model.generator)


def test_real_input_filters_real_windows_and_keeps_g_on_the_gradient_path(real_model):
    model = real_model
    traj = model.replay_buffer.sample(1, np.random.default_rng(0))[0]
    obs = model._window_states(traj.obs)
    windows = [obs[k : k + model.disc_seq_len + 1] for k in range(0, len(traj), model.disc_seq_len)]
    model.discriminator.eval()
    with th.no_grad():
        seqs, lengths = model._window_features(windows)
        expected = th.sigmoid(model.discriminator(seqs, lengths)).numpy()
    np.testing.assert_array_equal(
        model.teacher_probability(traj), np.repeat(expected, lengths.numpy() - 1)
    )
    # the adversarial loss still judges G's reconstructions, so its gradient reaches pi
    assert _pi_grad_norm(model, model.adversarial_policy_loss(model._student_windows(4))) > 0


@pytest.mark.parametrize("adversarial", [True, False])
def test_real_input_adversarial_switch(cartpole_demos, adversarial):
    model = cartpole(cartpole_demos, discriminator_input="real", adversarial_loss=adversarial)
    model.learn(900)
    before = _params(model.policy)
    model._after_rollouts([])
    assert _unchanged(before, model.policy) is (not adversarial)


# --------------------------------------------------------- imagination_horizon
@pytest.fixture(scope="module")
def horizon_model(cartpole_demos):
    return cartpole(cartpole_demos, imagination_horizon=3).learn(900)


def _chain(model: SAIL, s0: th.Tensor, steps: int, detach_before_last: bool = False) -> th.Tensor:
    s = s0
    for i in range(steps):
        if detach_before_last and i == steps - 1:
            s = s.detach()
        s = model.generator(s, model.action_input(model.policy.action_params(s)))
    return s


def test_horizon_rolls_g_forward_under_pi(horizon_model):
    model = horizon_model
    windows = model._student_windows(4)
    seq, lengths = model.reconstruct(windows)
    s = th.as_tensor(np.stack([w[:1] for w in windows])[:, 0])
    s3 = th.as_tensor(np.stack([w[3] for w in windows if len(w) > 3]))
    rows = [i for i, w in enumerate(windows) if len(w) > 3]
    th.testing.assert_close(seq[:, 0], s)  # a real start state
    th.testing.assert_close(seq[rows, 3], _chain(model, s[rows], 3))  # 3 steps of G from s_0
    th.testing.assert_close(seq[rows, 4], _chain(model, s3, 1))  # re-anchored on real s_3
    # horizon 1 is the paper's one-step reconstruction
    one, _ = model.reconstruct(windows, horizon=1)
    rows2 = [i for i, w in enumerate(windows) if len(w) > 2]
    s1 = th.as_tensor(np.stack([windows[i][1] for i in rows2]))
    th.testing.assert_close(one[rows2, 2], _chain(model, s1, 1))


def test_horizon_gradient_reaches_pi_through_the_rollout(horizon_model):
    model = horizon_model
    windows = [w for w in model._student_windows(8) if len(w) > 3]
    seq, _ = model.reconstruct(windows)
    pi = list(model.policy.parameters())
    full = diag.flat_grad(seq[:, 3].sum(), pi)
    s0 = th.as_tensor(np.stack([w[0] for w in windows]))
    last_only = diag.flat_grad(_chain(model, s0, 3, detach_before_last=True).sum(), pi)
    assert float(full.abs().sum()) > 0
    # the earlier steps contribute: the gradient is not the last step's alone
    assert not th.allclose(full, last_only)
    assert _pi_grad_norm(model, model.adversarial_policy_loss(model._student_windows(4))) > 0


def test_horizon_discriminator_step_leaves_pi_and_g(horizon_model):
    model = copy.deepcopy(horizon_model)
    before_pi, before_g = _params(model.policy), _params(model.generator)
    model.discriminator_step()
    assert _unchanged(before_pi, model.policy) and _unchanged(before_g, model.generator)


def test_horizon_needs_vector_observations():
    with pytest.raises(ValueError, match="imagination_horizon=3 needs vector observations"):
        SAIL("CnnPolicy", "MovingDot-v0", imagination_horizon=3, **FAST)


# ---------------------------------------------------------------------- presets
def test_paper_preset_is_todays_default(cartpole_demos):
    default, paper = cartpole(cartpole_demos), cartpole(cartpole_demos, preset="paper")
    assert paper.preset == "paper" and default.preset is None
    for name in PRESETS["paper"]:
        assert getattr(paper, name) == getattr(default, name), name
    assert _same_weights(default, paper)


def test_loop_only_preset_trains_like_the_three_switches_off(cartpole_demos):
    preset = cartpole(cartpole_demos, preset="loop-only")
    switches = cartpole(
        cartpole_demos, generator_loss=False, adversarial_loss=False, discriminator_filter=False
    )
    assert (preset.generator_loss, preset.adversarial_loss, preset.discriminator_filter) == (
        False,
        False,
        False,
    )
    preset.learn(1500)
    switches.learn(1500)
    assert _same_weights(preset, switches)
    assert "adversarial_loss" not in preset.last_train_stats  # the term never ran
    assert "filter_kept_fraction" not in preset.last_train_stats


def test_explicit_arguments_override_a_preset(cartpole_demos):
    model = cartpole(cartpole_demos, preset="paper", adversarial_coef=0.5, filter_weighting="soft")
    assert model.adversarial_coef == 0.5 and model.filter_weighting == "soft"
    assert model.disc_batch_size == 8 and model.imagination_horizon == 1


class _PresetSAIL(SAIL):
    presets = {"test": {"adversarial_coef": 0.3, "batch_size": 64, "imagination_horizon": 2}}


def test_a_preset_sets_what_is_not_passed_even_where_the_default_is_passed():
    model = _PresetSAIL("MlpPolicy", "CartPole-v1", preset="test", adversarial_coef=0.1, **FAST)
    assert model.adversarial_coef == 0.1  # passed explicitly, although it is the default
    assert model.batch_size == 64 and model.imagination_horizon == 2  # shared LfO ones too


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"preset": "fast"}, r"unknown preset 'fast'; known presets: \['loop-only', 'paper'\]"),
        ({"preset": 1}, "unknown preset 1"),
        ({"filter_weighting": "medium"}, "filter_weighting must be one of 'hard', 'soft'"),
        ({"discriminator_input": "fake"}, "discriminator_input must be one of 'generated'"),
        ({"imagination_horizon": 0}, "imagination_horizon must be a positive integer"),
        ({"imagination_horizon": 1.5}, "imagination_horizon must be a positive integer"),
        ({"imagination_horizon": True}, "imagination_horizon must be a positive integer"),
        ({"diagnostics": "yes"}, "diagnostics must be True or False"),
        ({"preset": "paper", "filter_weighting": 1}, "filter_weighting must be one of"),
    ],
)
def test_bad_values_are_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SAIL("MlpPolicy", "CartPole-v1", **kwargs)


# -------------------------------------------------------------------- save/load
NEW_ATTRIBUTES = ("filter_weighting", "discriminator_input", "imagination_horizon", "diagnostics")


def test_save_load_keeps_the_switches(cartpole_demos, tmp_path):
    kwargs = dict(
        filter_weighting="soft",
        discriminator_input="real",
        imagination_horizon=2,
        diagnostics=True,
        preset="paper",
    )
    model = cartpole(cartpole_demos, **kwargs).learn(900)
    model.save(tmp_path / "m")
    loaded = SAIL.load(tmp_path / "m", env="CartPole-v1", demonstrations=cartpole_demos)
    for name, value in kwargs.items():
        assert getattr(loaded, name) == value, name
    obs = model._teacher[0][:200].numpy()
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0]
    )
    assert _same_weights(model, loaded)
    loaded.learn(600, reset_num_timesteps=False)  # and it trains on, with its diagnostics
    assert {"grad_norm_bc", "g_error_teacher", "disc_heldout_teacher_acc"} <= set(
        loaded.last_train_stats
    )


def test_model_saved_before_the_switches_loads(cartpole_demos, tmp_path):
    model = cartpole(cartpole_demos).learn(900)
    model.save(tmp_path / "new.zip")
    # the zip as the code before these switches wrote it: none of their attributes
    with (
        zipfile.ZipFile(tmp_path / "new.zip") as src,
        zipfile.ZipFile(tmp_path / "old.zip", "w") as dst,
    ):
        for item in src.infolist():
            payload = src.read(item.filename)
            if item.filename == "data":
                data = json.loads(payload)
                for name in (*NEW_ATTRIBUTES, "preset"):
                    assert name in data
                    del data[name]
                payload = json.dumps(data).encode()
            dst.writestr(item, payload)
    loaded = SAIL.load(tmp_path / "old.zip", env="CartPole-v1", demonstrations=cartpole_demos)
    assert (loaded.filter_weighting, loaded.discriminator_input) == ("hard", "generated")
    assert (loaded.imagination_horizon, loaded.diagnostics, loaded.preset) == (1, False, None)
    obs = model._teacher[0][:200].numpy()
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0]
    )


# ---------------------------------------------------------------- learning smoke
SMOKE = dict(
    n_random_steps=600,
    n_steps=128,
    policy_gradient_steps=50,
    idm_gradient_steps=50,
    disc_gradient_steps=2,
    disc_seq_len=8,
)


@pytest.fixture(scope="module")
def cartpole_references():
    teacher = scripted_teacher("CartPole-v1")
    return random_return("CartPole-v1", n_episodes=10), evaluate_performance(
        teacher, "CartPole-v1", teacher, n_episodes=3
    ).model


@pytest.mark.parametrize(
    "switch",
    [{"filter_weighting": "soft"}, {"discriminator_input": "real"}, {"imagination_horizon": 3}],
)
def test_each_switch_trains_on_cartpole(switch, cartpole_demos, cartpole_references):
    # Fixed seed; measured P = 1.0 on seeds 0-2 for every switch at this budget.
    model = SAIL("MlpPolicy", "CartPole-v1", cartpole_demos, seed=0, **SMOKE, **switch)
    model.learn(1400)
    assert all(np.isfinite(v) for v in model.last_train_stats.values())
    teacher = scripted_teacher("CartPole-v1")
    result = evaluate_performance(
        model, "CartPole-v1", teacher, n_episodes=3, references=cartpole_references
    )
    assert result.performance >= 0.5, result.model.mean_return
