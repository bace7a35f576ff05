"""Goal-aware functions of IUPE: did a student episode reach the environment's goal?

Each takes a :class:`~sail_sb3.common.buffers.StudentTrajectory` and returns a bool. They use
only observations and episode ends, never rewards.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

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


def pendulum_goal(traj: StudentTrajectory, final_steps: int = 10, min_cos: float = 0.95) -> bool:
    """Pendulum: the pole is upright at the end of the episode.

    Pendulum episodes never terminate (they are truncated after 200 steps), so the goal is
    the state they end in: ``cos(theta) > min_cos`` (within about 18 degrees of upright) on
    each of the last ``final_steps`` observations. A pole swinging through the top passes that
    cone in two or three steps; one balanced there stays.

    Args:
        traj: the episode.
        final_steps: number of final observations that must be upright (all of them when the
            episode is shorter).
        min_cos: smallest ``cos(theta)`` counted as upright (observation index 0).
    """
    obs = np.asarray(traj.obs)
    return bool(np.all(obs[-final_steps:, 0] > min_cos))


def mountain_car_continuous_goal(traj: StudentTrajectory) -> bool:
    """MountainCarContinuous: the car reached the flag (position >= 0.45)."""
    return bool(traj.obs[-1][0] >= 0.45)


#: Length of an InvertedPendulum episode that never terminates (``max_episode_steps`` of
#: both ``-v4`` and ``-v5``).
INVERTED_PENDULUM_STEPS = 1000


def inverted_pendulum_goal(
    traj: StudentTrajectory, min_length: int = INVERTED_PENDULUM_STEPS
) -> bool:
    """InvertedPendulum (MuJoCo): the pole stayed up for the whole episode.

    The episode terminates once the pole leans more than 0.2 rad, so the goal is an episode
    of ``min_length`` steps (the time limit, :data:`INVERTED_PENDULUM_STEPS`) that did not
    terminate.

    Args:
        traj: the episode.
        min_length: number of steps the episode must last.
    """
    return len(traj) >= min_length and not traj.terminated


def terminated_goal(traj: StudentTrajectory) -> bool:
    """Tasks whose episode ends (terminates) exactly when the goal is reached: the image tasks
    MovingDot (dot on target), PixelMountainCar (the flag) and MiniGrid (the goal square)."""
    return bool(traj.terminated)


GOALS: dict[str, GoalFn] = {
    "CartPole-v1": cartpole_goal,
    "MountainCar-v0": mountain_car_goal,
    "Acrobot-v1": acrobot_goal,
    "LunarLander": lunar_lander_goal,
    "Pendulum-v1": pendulum_goal,
    "MountainCarContinuous-v0": mountain_car_continuous_goal,
    # Same landing as the discrete LunarLander: the observation is the same.
    "LunarLanderContinuous": lunar_lander_goal,
    "InvertedPendulum": inverted_pendulum_goal,
    # Image tasks (sail_sb3.envs): their frames hold no positions to test, their ends do.
    "MovingDot-v0": terminated_goal,
    "PixelMountainCar-v0": terminated_goal,
    "PixelMiniGrid-Empty-6x6-v0": terminated_goal,
    "PixelMiniGrid-DoorKey-5x5-v0": terminated_goal,
}
"""Shipped goal-aware functions, keyed by canonical environment name
(:func:`~sail_sb3.common.compat.canonical_env_name`)."""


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
