"""Goal-aware functions of IUPE: did a student episode reach the environment's goal?

Each takes a :class:`~sail_sb3.common.buffers.StudentTrajectory` and returns a bool. They use
only observations and episode ends, never rewards.
"""

from __future__ import annotations

from collections.abc import Callable

from sail_sb3.common.buffers import StudentTrajectory
from sail_sb3.common.compat import canonical_env_name

GoalFn = Callable[[StudentTrajectory], bool]


def cartpole_goal(traj: StudentTrajectory, min_length: int = 195) -> bool:
    """CartPole: the pole stayed up for at least ``min_length`` steps (gym's "solved" bar)."""
    return len(traj) >= min_length


def mountain_car_goal(traj: StudentTrajectory) -> bool:
    """MountainCar: the car reached the flag (position >= 0.5)."""
    return bool(traj.obs[-1][0] >= 0.5)


def acrobot_goal(traj: StudentTrajectory) -> bool:
    """Acrobot: the free end swung above the bar, i.e. the episode terminated."""
    return bool(traj.terminated)


def lunar_lander_goal(traj: StudentTrajectory) -> bool:
    """LunarLander: the episode ended at rest with both legs on the ground, between the flags."""
    last = traj.obs[-1]
    return bool(traj.terminated and last[6] > 0.5 and last[7] > 0.5 and abs(last[0]) <= 0.2)


GOALS: dict[str, GoalFn] = {
    "CartPole-v1": cartpole_goal,
    "MountainCar-v0": mountain_car_goal,
    "Acrobot-v1": acrobot_goal,
    "LunarLander": lunar_lander_goal,
}


def goal_for(env_id: str) -> GoalFn:
    """The shipped goal-aware function of ``env_id``.

    Raises:
        ValueError: if none is shipped (pass your own callable to IUPE then).
    """
    try:
        return GOALS[canonical_env_name(env_id)]
    except KeyError:
        raise ValueError(
            f"no goal-aware function for {env_id!r}; shipped: {sorted(GOALS)}. Pass "
            "goal_fn=callable(StudentTrajectory) -> bool"
        ) from None
