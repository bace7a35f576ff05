"""``policy_selection="energy"`` / ``"energy_time"``: keep the iterate whose rollouts look most
like the teacher."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from sail_sb3 import BCO, IUPE, SAIL
from sail_sb3.common import selection
from sail_sb3.common.selection import PolicySelector, energy_distance
from sail_sb3.demos import collect_trajectories
from sail_sb3.envs.dot import MovingDotEnv
from tests.envs import BoxWalkEnv, box_walk_teacher

FAST = dict(n_random_steps=300, n_steps=64, policy_gradient_steps=20, idm_gradient_steps=20)


@pytest.fixture(scope="module")
def box_demos():
    return collect_trajectories(box_walk_teacher, BoxWalkEnv(), 10, seed=0)


def _flat(module: th.nn.Module) -> th.Tensor:
    return th.cat([p.detach().flatten().clone() for p in module.parameters()])


def test_energy_distance_is_zero_for_one_sample_and_grows_with_a_shift() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(500, 3))
    assert energy_distance(x, x) == pytest.approx(0.0, abs=1e-9)
    shifts = [energy_distance(x + [s, 0, 0], rng.normal(size=(400, 3))) for s in (0, 0.5, 2)]
    assert shifts[0] < 0.05 < shifts[1] < shifts[2]
    y = rng.normal(size=(300, 3)) * 3
    assert energy_distance(x, y) == pytest.approx(energy_distance(y, x))
    assert energy_distance(x, y) > 0.1  # a different spread, the same mean


def test_energy_distance_thins_large_samples_deterministically() -> None:
    x = np.random.default_rng(1).normal(size=(5 * selection.MAX_POINTS, 2))
    y = x[::-1] + 0.3
    assert energy_distance(x, y) == energy_distance(x, y)


@pytest.mark.parametrize(
    "x, y",
    [
        (np.zeros((3, 2)), np.zeros((3, 3))),
        (np.zeros(3), np.zeros((3, 1))),
        (np.zeros((0, 2)), np.zeros((0, 2))),
    ],
)
def test_energy_distance_refuses_bad_samples(x, y) -> None:
    with pytest.raises(ValueError):
        energy_distance(x, y)


def test_the_score_ranks_the_teachers_own_states_above_a_random_policys(box_demos) -> None:
    teacher = np.concatenate([t.obs for t in box_demos])
    selector = PolicySelector(teacher, np.zeros((0, 2)))
    held_out = collect_trajectories(box_walk_teacher, BoxWalkEnv(), 10, seed=100)
    rng = np.random.default_rng(0)
    space = BoxWalkEnv().action_space
    wanderer = collect_trajectories(
        lambda o: rng.uniform(space.low, space.high, size=(len(o), 2)).astype(np.float32),
        BoxWalkEnv(),
        10,
        seed=100,
    )
    good = selector.score(np.concatenate([t.obs for t in held_out]))
    bad = selector.score(np.concatenate([t.obs for t in wanderer]))
    assert good < 0.5 * bad


class _RolloutWeights(BaseCallback):
    """pi's weights at the end of each rollout phase: the iterate that made those rollouts."""

    def __init__(self) -> None:
        super().__init__()
        self.weights: list[th.Tensor] = []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        self.weights.append(_flat(self.model.policy))


def test_time_tells_episodes_that_end_early_where_pooled_states_cannot() -> None:
    # states drawn afresh at every step from one distribution: the pooled states of short and
    # full-length episodes look alike, their time steps do not
    rng = np.random.default_rng(0)
    length, d = 50, 3
    teacher = rng.normal(size=(20 * length, d))
    teacher_t = np.tile(np.arange(length), 20)
    pooled = PolicySelector(teacher, np.zeros((0, d)))
    timed = PolicySelector(teacher, np.zeros((0, d)), teacher_times=teacher_t)
    assert timed.uses_time and not pooled.uses_time
    full, full_t = rng.normal(size=(10 * length, d)), np.tile(np.arange(length), 10)
    short, short_t = rng.normal(size=(50 * 10, d)), np.tile(np.arange(10), 50)  # crashes at t=10
    assert abs(pooled.score(short) - pooled.score(full)) < 0.02
    assert timed.score(full, full_t) < 0.05 < 0.2 < timed.score(short, short_t)
    # weight 1: time counts as one state dimension, less than sqrt(d)'s default
    light = PolicySelector(teacher, np.zeros((0, d)), teacher_times=teacher_t, time_weight=1.0)
    assert pooled.score(short) < light.score(short, short_t) < timed.score(short, short_t)


def test_states_after_the_teachers_horizon_are_left_out() -> None:
    rng = np.random.default_rng(1)
    teacher, teacher_t = rng.normal(size=(400, 2)), np.tile(np.arange(40), 10)
    selector = PolicySelector(teacher, np.zeros((0, 2)), teacher_times=teacher_t)
    states, times = rng.normal(size=(200, 2)), np.tile(np.arange(40), 5)
    # the same pi, then resting far away until a time limit of 100 (LunarLander's sampled
    # actions keep the lander awake on the pad after the teacher's episodes ended)
    rest, rest_t = np.full((60 * 5, 2), 9.0), np.tile(np.arange(40, 100), 5)
    with_rest = selector.score(np.concatenate([states, rest]), np.concatenate([times, rest_t]))
    assert with_rest == selector.score(states, times)
    assert selector.score(rest, rest_t) == float("inf")


@pytest.mark.parametrize(
    "times, weight, match",
    [
        (np.arange(9), None, "one non-negative time step per teacher state"),
        (-np.ones(10), None, "one non-negative time step per teacher state"),
        (np.arange(10), 0.0, "time_weight must be positive"),
    ],
)
def test_bad_teacher_times_are_refused(times, weight, match) -> None:
    with pytest.raises(ValueError, match=match):
        PolicySelector(np.zeros((10, 2)), np.zeros((0, 2)), teacher_times=times, time_weight=weight)


def test_a_timed_selector_needs_the_times_of_what_it_scores() -> None:
    selector = PolicySelector(np.zeros((10, 2)), np.zeros((0, 2)), teacher_times=np.arange(10))
    with pytest.raises(ValueError, match="need one time step per state"):
        selector.score(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="need one time step per state"):
        selector.score(np.zeros((4, 2)), np.arange(3))


class _RolloutTimes(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self.times: list[np.ndarray] = []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        self.times.append(np.concatenate(self.model._rollout_times))


def test_rollout_time_steps_count_along_each_episode(box_demos) -> None:
    model = SAIL(
        "MlpPolicy", BoxWalkEnv(), box_demos, seed=0, policy_selection="energy_time", **FAST
    )
    seen = _RolloutTimes()
    model.learn(1000, callback=seen)
    times = np.concatenate(seen.times)
    steps = np.diff(times)
    # one env: each step is t + 1, or a new episode at 0 after the 20th step (t = 19)
    assert set(np.unique(steps[steps != 1])) <= {-19}
    assert times.max() == BoxWalkEnv().max_steps - 1 and (times == 0).sum() >= 5
    teacher_t = model._teacher_times()
    assert len(teacher_t) == len(model._teacher[0]) and teacher_t.max() == 19


@pytest.mark.parametrize(
    "algo, selection", [(SAIL, "energy"), (IUPE, "energy"), (SAIL, "energy_time")]
)
def test_learn_leaves_the_iterate_with_the_lowest_score(
    box_demos, monkeypatch, algo, selection
) -> None:
    scores: list[tuple[int, float]] = []
    offer = PolicySelector.offer

    def recording(self, policy, iteration, states, times=None):
        assert self.uses_time == (selection == "energy_time")
        value = offer(self, policy, iteration, states, times)
        scores.append((iteration, value))
        return value

    monkeypatch.setattr(PolicySelector, "offer", recording)
    extra = {"goal_fn": lambda traj: True} if algo is IUPE else {}
    model = algo(
        "MlpPolicy", BoxWalkEnv(), box_demos, seed=0, policy_selection=selection, **FAST, **extra
    )
    seen = _RolloutWeights()
    model.learn(1000, callback=seen)
    assert len(scores) == len(seen.weights) >= 5
    assert [it for it, _ in scores] == list(range(1, len(scores) + 1))
    best = int(np.argmin([v for _, v in scores]))
    stats = model.last_train_stats
    assert stats["selected_iteration"] == scores[best][0]
    assert stats["selected_score"] == pytest.approx(scores[best][1])
    assert th.equal(_flat(model.policy), seen.weights[best])
    # per-iteration scores are logged too
    assert "selection_score" in stats


def test_selection_off_by_default_leaves_the_last_iterate(box_demos) -> None:
    model = SAIL("MlpPolicy", BoxWalkEnv(), box_demos, seed=0, preset="loop-only", **FAST)
    trained: list[th.Tensor] = []
    clone = model._behavioural_cloning

    def after(labels):
        out = clone(labels)
        trained.append(_flat(model.policy))
        return out

    model._behavioural_cloning = after
    model.learn(1000)
    assert model.policy_selection == "last"
    assert "selected_iteration" not in model.last_train_stats
    assert th.equal(_flat(model.policy), trained[-1])


def test_bco_without_rollouts_keeps_its_only_policy(box_demos) -> None:
    model = BCO("MlpPolicy", BoxWalkEnv(), box_demos, seed=0, policy_selection="energy", **FAST)
    model.learn(300)
    assert "selected_iteration" not in model.last_train_stats


def test_policy_selection_is_saved(box_demos, tmp_path) -> None:
    model = SAIL("MlpPolicy", BoxWalkEnv(), box_demos, seed=0, policy_selection="energy", **FAST)
    model.learn(600)
    model.save(tmp_path / "m.zip")
    loaded = SAIL.load(tmp_path / "m.zip", env=BoxWalkEnv())
    assert loaded.policy_selection == "energy"
    obs = np.stack([BoxWalkEnv().reset(seed=s)[0] for s in range(5)])
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


def test_bad_policy_selection_is_refused(box_demos) -> None:
    with pytest.raises(ValueError, match="policy_selection must be one of"):
        SAIL("MlpPolicy", BoxWalkEnv(), box_demos, policy_selection="best")


def test_policy_selection_refuses_image_observations() -> None:
    with pytest.raises(ValueError, match="does not take image observations"):
        SAIL("CnnPolicy", MovingDotEnv(), policy_selection="energy")
