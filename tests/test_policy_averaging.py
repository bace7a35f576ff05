"""``policy_averaging``: the acting policy is a running average of pi's iterates, while pi
keeps training from its own weights (shared LfO loop, so SAIL, IUPE and BCO alike)."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th

from sail_sb3 import IUPE, SAIL
from sail_sb3.demos import collect_trajectories
from tests.envs import BoxWalkEnv, WalkEnv, box_walk_teacher, walk_teacher

FAST = dict(n_random_steps=300, n_steps=64, policy_gradient_steps=20, idm_gradient_steps=20)


class Recorder:
    """Wraps a model's two averaging steps to record pi's weights around them."""

    def __init__(self, model: SAIL | IUPE) -> None:
        self.trained: list[list[th.Tensor]] = []  # pi's weights after each BC phase
        self.started: list[list[th.Tensor]] = []  # pi's weights when each BC phase starts
        average, restore = model._average_policy, model._restore_trained_policy

        def params() -> list[th.Tensor]:
            return [p.detach().clone() for p in model.policy.parameters()]

        def recording_average() -> None:
            self.trained.append(params())
            average()

        def recording_restore() -> None:
            restore()
            self.started.append(params())

        model._average_policy = recording_average  # type: ignore[method-assign]
        model._restore_trained_policy = recording_restore  # type: ignore[method-assign]


@pytest.fixture(scope="module")
def walk_demos():
    return collect_trajectories(walk_teacher, WalkEnv(), 10, seed=0)


@pytest.mark.parametrize("algo", [SAIL, IUPE])
def test_acting_policy_is_the_running_average_of_the_iterates(algo, walk_demos):
    extra: dict = {"disc_gradient_steps": 2, "disc_seq_len": 8} if algo is SAIL else {}
    if algo is IUPE:
        extra["goal_fn"] = lambda trajectory: True
    model = algo(
        "MlpPolicy",
        WalkEnv(),
        demonstrations=walk_demos,
        seed=0,
        policy_averaging=0.6,
        **FAST,
        **extra,
    )
    rec = Recorder(model)
    model.learn(700)
    assert len(rec.trained) >= 4
    expected = rec.trained[0]
    for trained in rec.trained[1:]:
        expected = [0.6 * e + 0.4 * t for e, t in zip(expected, trained, strict=True)]
    for p, e in zip(model.policy.parameters(), expected, strict=True):
        th.testing.assert_close(p.detach(), e)
    # each BC phase after the first starts from pi's own last iterate, not from the average
    for started, trained in zip(rec.started[1:], rec.trained[:-1], strict=True):
        for s, t in zip(started, trained, strict=True):
            th.testing.assert_close(s, t)
    final = [p.detach() for p in model.policy.parameters()]
    assert any(not th.equal(f, t) for f, t in zip(final, rec.trained[-1], strict=True))


def test_off_by_default_acting_policy_is_the_last_iterate(walk_demos):
    model = IUPE(
        "MlpPolicy", WalkEnv(), demonstrations=walk_demos, seed=0, goal_fn=lambda t: True, **FAST
    )
    assert model.policy_averaging == 0.0
    rec = Recorder(model)
    model.learn(700)
    for p, t in zip(model.policy.parameters(), rec.trained[-1], strict=True):
        th.testing.assert_close(p.detach(), t)
    assert model._policy_trained is None and model._policy_average is None


def test_box_save_load_acts_with_the_average_and_continues(tmp_path):
    demos = collect_trajectories(box_walk_teacher, BoxWalkEnv(), 10, seed=0)
    model = SAIL(
        "MlpPolicy",
        BoxWalkEnv(),
        demonstrations=demos,
        seed=0,
        policy_averaging=0.5,
        disc_gradient_steps=2,
        disc_seq_len=8,
        **FAST,
    ).learn(600)
    obs = np.linspace(-5, 5, 42, dtype=np.float32).reshape(-1, 2)
    before, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "avg", include_buffers=True)
    loaded = SAIL.load(tmp_path / "avg", env=BoxWalkEnv(), demonstrations=demos)
    np.testing.assert_array_equal(before, loaded.predict(obs, deterministic=True)[0])
    assert loaded.policy_averaging == 0.5
    # the saved (averaged) weights start the loaded model's average
    rec = Recorder(loaded)
    saved = [p.detach().clone() for p in loaded.policy.parameters()]
    loaded.learn(200, reset_num_timesteps=False)
    expected = saved
    for trained in rec.trained:
        expected = [0.5 * e + 0.5 * t for e, t in zip(expected, trained, strict=True)]
    for p, e in zip(loaded.policy.parameters(), expected, strict=True):
        th.testing.assert_close(p.detach(), e)


@pytest.mark.parametrize("bad", [-0.1, 1.0, 1.5, "0.5", True])
def test_bad_policy_averaging(bad, walk_demos):
    with pytest.raises(ValueError, match="policy_averaging must be"):
        IUPE(
            "MlpPolicy",
            WalkEnv(),
            demonstrations=walk_demos,
            goal_fn=lambda t: True,
            policy_averaging=bad,
        )
