"""``policy_reset``: pi is cloned from scratch at every iteration (shared LfO loop)."""

from __future__ import annotations

import pytest
import torch as th

from sail_sb3 import SAIL
from sail_sb3.demos import collect_trajectories
from tests.envs import BoxWalkEnv, box_walk_teacher
from tests.test_box import LEARN, box_p


def _flat(model) -> th.Tensor:
    return th.cat([p.detach().flatten().clone() for p in model.policy.parameters()])


def _record_starts(model) -> list[th.Tensor]:
    """pi's weights at the first minibatch of each behavioural-cloning phase."""
    starts: list[th.Tensor] = []
    loss = model._bc_loss

    def recording(params, labels, spread_params=None):
        if model._bc_calls == 0:
            starts.append(_flat(model))
        model._bc_calls += 1
        return loss(params, labels, spread_params)

    clone = model._behavioural_cloning

    def counting(labels):
        model._bc_calls = 0
        return clone(labels)

    model._bc_loss = recording
    model._behavioural_cloning = counting
    return starts


@pytest.fixture(scope="module")
def box_demos():
    return collect_trajectories(box_walk_teacher, BoxWalkEnv(), 10, seed=0)


def test_each_iteration_starts_from_fresh_weights(box_demos) -> None:
    fast = dict(n_random_steps=300, n_steps=64, policy_gradient_steps=5, idm_gradient_steps=5)
    # the loop alone: full SAIL's adversarial step also moves pi between two cloning phases
    kw = dict(demonstrations=box_demos, seed=0, preset="loop-only", **fast)
    kw["policy_kwargs"] = {"ortho_init": True}
    model = SAIL("MlpPolicy", BoxWalkEnv(), policy_reset=True, **kw)
    trained: list[th.Tensor] = []
    clone = model._behavioural_cloning

    def after(labels):
        out = clone(labels)
        trained.append(_flat(model))
        return out

    model._behavioural_cloning = after
    starts = _record_starts(model)
    model.learn(700)
    assert len(starts) >= 3
    for k in range(1, len(starts)):
        assert not th.allclose(starts[k], trained[k - 1])  # not the last iteration's pi
        assert not th.allclose(starts[k], starts[k - 1])  # a new draw each time
    # the draws are the run's own: the same seed gives the same run
    again = SAIL("MlpPolicy", BoxWalkEnv(), policy_reset=True, **kw).learn(700)
    assert th.equal(_flat(again), trained[-1])
    # off (default): each phase continues from the previous one's weights
    cont = SAIL("MlpPolicy", BoxWalkEnv(), **kw)
    starts_c = _record_starts(cont)
    trained_c: list[th.Tensor] = []
    clone_c = cont._behavioural_cloning

    def after_c(labels):
        out = clone_c(labels)
        trained_c.append(_flat(cont))
        return out

    cont._behavioural_cloning = after_c
    cont.learn(700)
    assert all(th.equal(starts_c[k], trained_c[k - 1]) for k in range(1, len(starts_c)))


def test_learns_with_policy_reset(box_demos) -> None:
    model = SAIL("MlpPolicy", BoxWalkEnv(), box_demos, seed=0, policy_reset=True, **LEARN)
    assert box_p(model.learn(2000)) >= 0.9


def test_policy_reset_refuses_averaging(box_demos) -> None:
    with pytest.raises(ValueError, match="policy_reset=True and policy_averaging>0"):
        SAIL("MlpPolicy", BoxWalkEnv(), box_demos, policy_reset=True, policy_averaging=0.5)
