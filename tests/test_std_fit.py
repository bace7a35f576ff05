"""``std_fit``: which of pi's weights the log-std's likelihood trains under ``bc_loss="mse"``.

``"output"`` computes the log-std from pi's detached last hidden layer, so the likelihood term
reaches the output layer alone and the mean's shared layers see only the squared error.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch as th

from sail_sb3 import BCO, IUPE, SAIL
from sail_sb3.demos import collect_trajectories
from tests.envs import BoxWalkEnv, WalkEnv, box_walk_teacher, walk_teacher
from tests.test_box import EXTRA, LEARN, box_p


def _box_model(**kwargs):
    demos = collect_trajectories(box_walk_teacher, BoxWalkEnv(), 5, seed=0)
    return BCO("MlpPolicy", BoxWalkEnv(), demonstrations=demos, seed=0, **kwargs)


def _grad_norms(model, std_fit: str) -> tuple[float, float]:
    """Grad norms of pi's hidden layers and of its output layer under the log-std term alone."""
    pi = model.policy
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(64, 2)), dtype=th.float32)
    labels = th.zeros(64, 2)
    if std_fit == "output":
        _, spread = pi.action_params_and_output_only(obs)
    else:
        spread = pi.action_params(obs)
    pi.zero_grad(set_to_none=True)
    (-model.action_head.log_prob(model.action_head.hold_mean(spread), labels).mean()).backward()

    def norm(module) -> float:
        grads = [p.grad for p in module.parameters() if p.grad is not None]
        return float(sum(g.norm() ** 2 for g in grads) ** 0.5) if grads else 0.0

    return norm(pi.net[:-1]), norm(pi.net[-1])


def test_output_std_fit_keeps_the_likelihood_out_of_the_shared_layers() -> None:
    model = _box_model(std_fit="output")
    hidden, output = _grad_norms(model, "output")
    assert hidden == 0.0 and output > 0.0
    hidden, output = _grad_norms(model, "shared")  # today's default: both
    assert hidden > 0.0 and output > 0.0


def test_both_paths_give_the_same_parameters() -> None:
    pi = _box_model().policy
    obs = th.randn(8, 2)
    live, output_only = pi.action_params_and_output_only(obs)
    assert th.equal(live, pi.action_params(obs)) and th.equal(live, output_only)


def test_output_std_fit_changes_training_and_still_learns() -> None:
    demos = collect_trajectories(box_walk_teacher, BoxWalkEnv(), 10, seed=0)

    def learn(algo, std_fit):
        return algo(
            "MlpPolicy", BoxWalkEnv(), demos, seed=0, std_fit=std_fit, **LEARN, **EXTRA[algo]
        ).learn(2000)

    shared, output = learn(SAIL, "shared"), learn(SAIL, "output")
    w_shared = th.cat([p.flatten() for p in shared.policy.net[:-1].parameters()])
    w_output = th.cat([p.flatten() for p in output.policy.net[:-1].parameters()])
    assert not th.allclose(w_shared, w_output)  # the switch reaches the update
    assert box_p(output) >= 0.9
    assert box_p(learn(IUPE, "output")) >= 0.9  # the shared loop: every LfO algorithm


@pytest.mark.parametrize(
    ("env", "kwargs", "match"),
    [
        (WalkEnv, {}, "std_fit='output' applies to bc_loss='mse'.*'nll'"),
        (BoxWalkEnv, {"bc_loss": "nll"}, "std_fit='output' applies to bc_loss='mse'"),
    ],
)
def test_output_std_fit_needs_the_mse_loss(env, kwargs, match) -> None:
    teacher = walk_teacher if env is WalkEnv else box_walk_teacher
    demos = collect_trajectories(teacher, env(), 2, seed=0)
    with pytest.raises(ValueError, match=match):
        SAIL("MlpPolicy", env(), demonstrations=demos, std_fit="output", **kwargs)


def test_std_fit_must_be_known() -> None:
    with pytest.raises(ValueError, match="std_fit must be 'shared' or 'output', got 'head'"):
        _box_model(std_fit="head")
