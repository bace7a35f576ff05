"""SB3 learning-rate schedules drive pi's (and SAIL's G's) optimiser over ``learn``.

SB3's ``_update_learning_rate`` reads ``_current_progress_remaining``, which the shared LfO loop
must advance each iteration as SB3's own algorithms do; a schedule left at progress 1 would be
a constant learning rate that silently ignores what the user asked for.
"""

from __future__ import annotations

import pytest

from sail_sb3 import BCO, IUPE, SAIL
from sail_sb3.common.zoo import LinearSchedule
from sail_sb3.demos import collect_trajectories
from tests.envs import WalkEnv, walk_teacher

FAST = dict(n_random_steps=300, n_steps=64, policy_gradient_steps=5, idm_gradient_steps=5)
EXTRA: dict = {
    SAIL: {"disc_gradient_steps": 2, "disc_seq_len": 8},
    IUPE: {"goal_fn": lambda trajectory: True},
    BCO: {"alpha": 0.5},
}


@pytest.mark.parametrize("algo", [SAIL, IUPE, BCO])
def test_linear_schedule_decays_pi_learning_rate_with_env_steps(algo):
    demos = collect_trajectories(walk_teacher, WalkEnv(), 5, seed=0)
    model = algo(
        "MlpPolicy",
        WalkEnv(),
        demonstrations=demos,
        seed=0,
        learning_rate=LinearSchedule(1e-3),
        **FAST,
        **EXTRA[algo],
    )
    seen: list[tuple[int, list[float]]] = []
    clone = model._behavioural_cloning

    def recording(labels):
        out = clone(labels)
        lrs = [g["lr"] for opt in model._policy_optimizers() for g in opt.param_groups]
        seen.append((model.num_timesteps, lrs))
        return out

    model._behavioural_cloning = recording  # type: ignore[method-assign]
    total = 700
    model.learn(total)
    assert len(seen) >= 3
    for steps, lrs in seen:  # every optimiser of pi's update, at the schedule's value
        assert lrs == pytest.approx([1e-3 * (1 - steps / total)] * len(lrs))
    first, last = seen[0][1][0], seen[-1][1][0]
    assert first > last
    assert last == pytest.approx(0.0)  # the final phase runs at the end of the schedule
