"""Scripted teachers: hand-written controllers with Stable-Baselines3's ``predict`` interface.

Only controllers that reach their environment's band
(:data:`sail_sb3.teachers.recipes.TEACHER_BANDS`) on 100 held-out evaluation episodes are
shipped. The discrete ones (CartPole, MountainCar, Acrobot, LunarLander) return integer
actions; those of the continuous (``Box``) environments (Pendulum, MountainCarContinuous,
LunarLanderContinuous, and MuJoCo's InvertedPendulum with the ``mujoco`` extra) return
``float32`` arrays of the action space's shape.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from sail_sb3.common.compat import canonical_env_name, make_env, resolve_env_id
from sail_sb3.envs.dot import moving_dot_controller

__all__ = [
    "MINIGRID_PREFIX",
    "ScriptedTeacher",
    "available_scripted_teachers",
    "scripted_teacher",
]


class ScriptedTeacher:
    """A hand-written controller with Stable-Baselines3's ``predict`` interface.

    Works on a single observation (returns one action, as SB3 does for a non-vectorised
    observation) or on a batch (returns one action per row), so it can be passed to
    :func:`stable_baselines3.common.evaluation.evaluate_policy`, to
    :func:`sail_sb3.evaluation.evaluate` and to ``imitation``'s ``rollout`` helpers.

    Discrete action spaces get ``int64`` actions (a 0-d array for one observation, ``(n,)``
    for a batch); ``Box`` action spaces get ``float32`` actions of the space's shape
    (``(n, *shape)`` for a batch), clipped to its bounds, as SB3's ``predict`` returns them.

    Args:
        env_id: environment id the controller is written for (resolved with
            :func:`~sail_sb3.common.compat.resolve_env_id`).
        controller: maps one observation (1-D array) to one action: an integer for a
            discrete action space, an array (or scalar) of the ``Box``'s shape otherwise.
        name: a short description of the controller.
        observation_space: the environment's observation space; built from a fresh
            environment when omitted.
        action_space: the environment's action space; built from a fresh environment when
            omitted.

    Attributes:
        env_id: the resolved environment id.
        name: the controller's description.
        observation_space: the environment's observation space.
        action_space: the environment's action space.
    """

    def __init__(
        self,
        env_id: str,
        controller: Callable[[np.ndarray], Any],
        *,
        name: str = "",
        observation_space: gym.spaces.Space | None = None,
        action_space: gym.spaces.Space | None = None,
    ) -> None:
        self.env_id = resolve_env_id(env_id)
        self.controller = controller
        self.name = name or getattr(controller, "__name__", "scripted")
        if observation_space is None or action_space is None:
            env = make_env(self.env_id)
            observation_space = observation_space or env.observation_space
            action_space = action_space or env.action_space
            env.close()
        self.observation_space = observation_space
        self.action_space = action_space

    def _action(self, obs: np.ndarray) -> Any:
        """One controller action in the action space's dtype and shape."""
        action = self.controller(obs)
        space = self.action_space
        if isinstance(space, gym.spaces.Box):
            out = np.asarray(action, dtype=np.float32).reshape(space.shape)
            return np.clip(out, space.low, space.high)
        return action

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Actions for one observation or a batch of observations.

        Args:
            observation: one observation of shape ``observation_space.shape`` or a batch of
                shape ``(n, *observation_space.shape)``.
            state: ignored (the controllers are memoryless); kept for SB3 compatibility.
            episode_start: ignored; kept for SB3 compatibility.
            deterministic: ignored (the controllers are deterministic); kept for SB3
                compatibility.

        Returns:
            ``(actions, None)``. Discrete spaces: a 0-d ``int64`` array for a single
            observation, an ``(n,)`` one for a batch. ``Box`` spaces: a ``float32`` array of
            shape ``action_space.shape`` for a single observation, ``(n, *shape)`` for a batch.

        Raises:
            ValueError: if the observation's shape matches neither a single observation nor a
                batch.
        """
        obs = np.asarray(observation, dtype=np.float64)
        shape = tuple(self.observation_space.shape or ())
        dtype = np.float32 if isinstance(self.action_space, gym.spaces.Box) else np.int64
        if obs.shape == shape:
            return np.asarray(self._action(obs), dtype=dtype), None
        if obs.ndim == len(shape) + 1 and obs.shape[1:] == shape:
            actions = np.array([self._action(o) for o in obs], dtype=dtype)
            return actions, None
        raise ValueError(
            f"observation of shape {obs.shape} matches neither {shape} nor (n, *{shape})"
        )

    def __call__(
        self,
        observations: np.ndarray | dict[str, np.ndarray],
        states: tuple[np.ndarray, ...] | None = None,
        episode_starts: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """``imitation``'s policy-callable interface: same as :meth:`predict`.

        Lets the teacher be passed as ``policy`` to ``imitation.data.rollout``'s
        ``generate_trajectories`` / ``rollout`` (with ``deterministic_policy=False``, the
        default; the controllers are deterministic anyway).

        Args:
            observations: a batch of observations.
            states: ignored.
            episode_starts: ignored.

        Returns:
            ``(actions, None)``.
        """
        return self.predict(observations, states, episode_starts)

    def __repr__(self) -> str:
        return f"ScriptedTeacher(env_id={self.env_id!r}, name={self.name!r})"


def cartpole_controller(obs: np.ndarray) -> int:
    """LQR-like linear controller for CartPole: push towards the sign of a state feedback.

    The gains weigh the pole angle most, then its angular velocity, and bring the cart back to
    the centre through the (non-minimum-phase) position and velocity terms.

    Args:
        obs: ``[x, x_dot, theta, theta_dot]``.

    Returns:
        ``1`` (push right) or ``0`` (push left).
    """
    x, x_dot, theta, theta_dot = (float(v) for v in obs[:4])
    u = 1.0 * x + 1.6 * x_dot + 18.0 * theta + 3.0 * theta_dot
    return 1 if u > 0.0 else 0


#: Start positions left of this push right first, the others push left first (measured: the
#: better of the two first moves for each start position of ``[-0.6, -0.4]``).
MOUNTAIN_CAR_FIRST_PUSH_THRESHOLD = -0.487


def mountain_car_controller(obs: np.ndarray) -> int:
    """Energy-pumping bang-bang controller for MountainCar: push along the velocity.

    At rest (the start of an episode, or against the left wall) the first push is chosen by
    position: starts left of :data:`MOUNTAIN_CAR_FIRST_PUSH_THRESHOLD` push right at once,
    the others first swing left, which is faster from there.

    Args:
        obs: ``[position, velocity]``.

    Returns:
        ``2`` (push right) or ``0`` (push left).
    """
    position, velocity = float(obs[0]), float(obs[1])
    if velocity == 0.0:
        return 2 if position < MOUNTAIN_CAR_FIRST_PUSH_THRESHOLD else 0
    return 2 if velocity > 0.0 else 0


def acrobot_controller(obs: np.ndarray) -> int:
    """Energy-pumping controller for Acrobot: torque along the relative velocity of link 2.

    The torque follows the sign of ``dtheta2 - 0.4 * dtheta1`` (the gain was picked on
    training seeds).

    Args:
        obs: ``[cos t1, sin t1, cos t2, sin t2, dt1, dt2]``.

    Returns:
        ``2`` (torque +1) or ``0`` (torque -1).
    """
    return 2 if float(obs[5]) - 0.4 * float(obs[4]) > 0.0 else 0


# ``heuristic(env, s)`` only reads ``env.continuous`` (gymnasium 0.29) or
# ``env.unwrapped.continuous`` (gymnasium 1.x): a stand-in serves both.
_LUNAR_DISCRETE = types.SimpleNamespace(continuous=False)
_LUNAR_DISCRETE.unwrapped = _LUNAR_DISCRETE


def lunar_lander_controller(obs: np.ndarray) -> int:
    """Gymnasium's own LunarLander ``heuristic`` (discrete actions).

    Args:
        obs: the 8-dimensional LunarLander observation.

    Returns:
        The discrete action (0 noop, 1 left engine, 2 main engine, 3 right engine).
    """
    from gymnasium.envs.box2d.lunar_lander import heuristic

    return int(heuristic(_LUNAR_DISCRETE, obs))


#: Gains of the Pendulum balance controller ``u = -(k_theta theta + k_omega theta_dot)``
#: (close to the discrete-time LQR gains of the linearised pendulum for ``Q = diag(1, 0.1)``,
#: ``R = 0.1``: 9.8 and 2.3).
PENDULUM_BALANCE_GAINS = (10.0, 2.5)

#: The Pendulum controller balances (linear feedback) where ``cos(theta)`` exceeds this and
#: swings (energy pumping) elsewhere.
PENDULUM_BALANCE_COS = 0.9


def pendulum_controller(obs: np.ndarray) -> np.ndarray:
    """Energy-based swing-up and linear balance controller for Pendulum.

    The pendulum's dynamics are ``theta'' = 15 sin(theta) + 3 u`` (``g = 10``, ``m = l = 1``),
    so ``E = theta_dot**2 / 2 + 15 (cos(theta) - 1)`` is 0 upright at rest and
    ``dE/dt = 3 u theta_dot``. Near the top (``cos(theta) >`` :data:`PENDULUM_BALANCE_COS`) a
    linear state feedback (:data:`PENDULUM_BALANCE_GAINS`) balances the pole; elsewhere full
    torque along ``theta_dot`` pumps energy in while ``E < 0`` and against it brakes while
    ``E >= 0`` (at rest, the first push is ``+2``).

    Args:
        obs: ``[cos theta, sin theta, theta_dot]`` (``theta = 0`` upright).

    Returns:
        The torque, shape ``(1,)``, in ``[-2, 2]``.
    """
    cos_t, sin_t, theta_dot = float(obs[0]), float(obs[1]), float(obs[2])
    if cos_t > PENDULUM_BALANCE_COS:
        k_theta, k_omega = PENDULUM_BALANCE_GAINS
        torque = -(k_theta * float(np.arctan2(sin_t, cos_t)) + k_omega * theta_dot)
    else:
        energy = 0.5 * theta_dot**2 + 15.0 * (cos_t - 1.0)
        direction = 1.0 if theta_dot >= 0.0 else -1.0
        torque = 2.0 * direction if energy < 0.0 else -2.0 * direction
    return np.array([np.clip(torque, -2.0, 2.0)], dtype=np.float32)


#: Force of the MountainCarContinuous controller: the action costs ``0.1 * force**2`` per
#: step, so a half push climbs in more steps (about 145 instead of 80) for less total cost
#: (measured on start positions ``[-0.6, -0.4]``: 96.4 mean return at 0.5, 92.1 at 1.0; below
#: about 0.2 the car no longer climbs).
MOUNTAIN_CAR_CONTINUOUS_FORCE = 0.5

#: Start positions left of this push right first, the others push left first (measured with
#: :data:`MOUNTAIN_CAR_CONTINUOUS_FORCE`: the better of the two first moves for each start
#: position of ``[-0.6, -0.4]``; the valley bottom is at ``-pi / 6 = -0.524``).
MOUNTAIN_CAR_CONTINUOUS_FIRST_PUSH_THRESHOLD = -0.51


def mountain_car_continuous_controller(obs: np.ndarray) -> np.ndarray:
    """Energy-pumping controller for MountainCarContinuous: push along the velocity.

    The force is :data:`MOUNTAIN_CAR_CONTINUOUS_FORCE` in the direction of the velocity. At
    rest (the start of an episode, or against the left wall) the first push is chosen by
    position: right when left of :data:`MOUNTAIN_CAR_CONTINUOUS_FIRST_PUSH_THRESHOLD`, else
    left.

    Args:
        obs: ``[position, velocity]``.

    Returns:
        The force, shape ``(1,)``, in ``[-1, 1]``.
    """
    position, velocity = float(obs[0]), float(obs[1])
    if velocity == 0.0:
        direction = 1.0 if position < MOUNTAIN_CAR_CONTINUOUS_FIRST_PUSH_THRESHOLD else -1.0
    else:
        direction = 1.0 if velocity > 0.0 else -1.0
    return np.array([direction * MOUNTAIN_CAR_CONTINUOUS_FORCE], dtype=np.float32)


_LUNAR_CONTINUOUS = types.SimpleNamespace(continuous=True)
_LUNAR_CONTINUOUS.unwrapped = _LUNAR_CONTINUOUS


def lunar_lander_continuous_controller(obs: np.ndarray) -> np.ndarray:
    """Gymnasium's own LunarLander ``heuristic`` (continuous actions).

    Args:
        obs: the 8-dimensional LunarLander observation.

    Returns:
        ``[main engine, lateral engines]``, shape ``(2,)``, in ``[-1, 1]``.
    """
    from gymnasium.envs.box2d.lunar_lander import heuristic

    return np.asarray(heuristic(_LUNAR_CONTINUOUS, obs), dtype=np.float32)


#: Gains of the InvertedPendulum controller ``u = k . [x, theta, x_dot, theta_dot]``: the
#: discrete-time LQR gains (``Q = I``, ``R = 1``; 0.595, 7.21, 1.03, 1.34), rounded, of the
#: environment's step (``dt = 0.04``) linearised about upright at rest by central finite
#: differences of MuJoCo's simulation (the same on mujoco 2.3.7 / ``-v4`` and 3.x / ``-v5``).
INVERTED_PENDULUM_GAINS = (0.6, 7.2, 1.0, 1.3)


def inverted_pendulum_controller(obs: np.ndarray) -> np.ndarray:
    """Linear state feedback (LQR) for MuJoCo's InvertedPendulum.

    ``u = 0.6 x + 7.2 theta + 1.0 x_dot + 1.3 theta_dot`` (:data:`INVERTED_PENDULUM_GAINS`):
    the cart is pushed under the falling pole, and back to the centre of the rail. From the
    default start states (``reset_noise_scale=0.01``) the force stays below 0.1 (the actuator
    allows ``[-3, 3]``) and the pole within 0.01 rad of upright (the episode terminates beyond
    0.2 rad); it still balances for the whole 1000 steps from 20 times larger start
    perturbations (``reset_noise_scale=0.2`` on ``-v5``; both measured on 20 held-out seeds).

    Needs the ``mujoco`` extra (``pip install "sail-sb3[mujoco]"``) to make the environment;
    the controller itself is plain numpy.

    Args:
        obs: ``[cart position, pole angle, cart velocity, pole angular velocity]``.

    Returns:
        The force, shape ``(1,)``, clipped to ``[-3, 3]``.
    """
    k_x, k_theta, k_x_dot, k_theta_dot = INVERTED_PENDULUM_GAINS
    x, theta, x_dot, theta_dot = (float(v) for v in obs[:4])
    force = k_x * x + k_theta * theta + k_x_dot * x_dot + k_theta_dot * theta_dot
    return np.array([np.clip(force, -3.0, 3.0)], dtype=np.float32)


#: Prefix of the pixel MiniGrid ids, whose teacher reads the grid (:mod:`sail_sb3.envs.minigrid`).
MINIGRID_PREFIX = "PixelMiniGrid-"

_SCRIPTED: dict[str, tuple[Callable[[np.ndarray], Any], str]] = {
    "CartPole-v1": (cartpole_controller, "LQR-like linear state feedback"),
    "MountainCar-v0": (mountain_car_controller, "velocity bang-bang, position-chosen first push"),
    "Acrobot-v1": (acrobot_controller, "torque along dtheta2 - 0.4 dtheta1"),
    "LunarLander": (lunar_lander_controller, "gymnasium lunar_lander.heuristic"),
    "Pendulum-v1": (pendulum_controller, "energy swing-up, linear balance near the top"),
    "MountainCarContinuous-v0": (
        mountain_car_continuous_controller,
        "half force along the velocity, position-chosen first push",
    ),
    "LunarLanderContinuous": (
        lunar_lander_continuous_controller,
        "gymnasium lunar_lander.heuristic (continuous)",
    ),
    # MuJoCo (the ``mujoco`` extra): building the teacher makes the environment.
    "InvertedPendulum": (inverted_pendulum_controller, "LQR linear state feedback"),
    # Image task (sail_sb3.envs.dot): the controller reads the dot and target off the frame.
    "MovingDot-v0": (moving_dot_controller, "optimal: rows then columns towards the target"),
}


def available_scripted_teachers() -> list[str]:
    """Canonical names of the environments with a shipped scripted teacher.

    Returns:
        The sorted list of canonical environment names.
    """
    return sorted(_SCRIPTED)


def scripted_teacher(env_id: str) -> ScriptedTeacher:
    """The scripted teacher of ``env_id``.

    Args:
        env_id: environment id or bare name (``"LunarLander"`` works on both stacks).

    Returns:
        A :class:`ScriptedTeacher`.

    Raises:
        ValueError: if no scripted teacher exists for ``env_id``; the message lists the
            available ones.
    """
    name = canonical_env_name(resolve_env_id(env_id))
    if name not in _SCRIPTED:
        raise ValueError(
            f"no scripted teacher for {env_id!r}; available: {available_scripted_teachers()}"
        )
    controller, description = _SCRIPTED[name]
    return ScriptedTeacher(env_id, controller, name=description)
