"""Teachers (experts) for the paper's environments and for continuous-action ones.

Two kinds of teacher are available:

* **scripted**: hand-written controllers (:class:`ScriptedTeacher`), deterministic and
  instantaneous to build. Only controllers that reach their environment's band
  (:data:`TEACHER_BANDS`) on 100 held-out evaluation episodes are shipped. The discrete ones
  (CartPole, MountainCar, Acrobot, LunarLander) return integer actions; those of the
  continuous (``Box``) environments (Pendulum, MountainCarContinuous, LunarLanderContinuous,
  and MuJoCo's InvertedPendulum with the ``mujoco`` extra) return ``float32`` arrays of the
  action space's shape.
* **trained**: Stable-Baselines3 agents trained with rl-zoo3's published hyper-parameters
  (:data:`TEACHER_CONFIGS`, :func:`train_teacher`; PPO, DQN or SAC). Trained zips are looked
  up in the cache directory (:func:`teacher_cache_dir`) and then among the teachers shipped
  with the package (``sail_sb3/data/teachers``, package data: in the wheel too), and loaded
  with the class of their own algorithm (:func:`teacher_algorithm`).

Saved zips load on both supported stacks (gymnasium 0.29 / SB3 2.2 and gymnasium 1.x / SB3
2.9) whichever stack saved them: :func:`load_sb3_teacher` replaces every pickled object that
differs between the stacks (schedules, spaces, action noise, rollout bookkeeping) with fresh
ones.
"""

from __future__ import annotations

import dataclasses
import json
import os
import types
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from sail_sb3.common.compat import canonical_env_name, make_env, resolve_env_id
from sail_sb3.common.zoo import PPO_CARTPOLE, LinearSchedule
from sail_sb3.envs.dot import moving_dot_controller
from sail_sb3.envs.pixels import PIXEL_STATE_ENVS, StateTeacher

__all__ = [
    "SB3_ALGOS",
    "TEACHER_BANDS",
    "TEACHER_CONFIGS",
    "TEACHER_DIR_ENV_VAR",
    "LinearSchedule",
    "ScriptedTeacher",
    "TeacherConfig",
    "available_scripted_teachers",
    "committed_teacher_dir",
    "load_sb3_teacher",
    "load_teacher",
    "scripted_teacher",
    "teacher_algorithm",
    "teacher_cache_dir",
    "teacher_path",
    "train_teacher",
    "zip_algorithms",
]

#: Minimum mean return (100 held-out episodes of :func:`sail_sb3.evaluation.evaluate`) a
#: teacher must reach, keyed by canonical environment name.
TEACHER_BANDS: dict[str, float] = {
    "CartPole-v1": 500.0,
    "MountainCar-v0": -110.0,
    "Acrobot-v1": -85.0,
    "LunarLander": 230.0,
    "Pendulum-v1": -160.0,
    "MountainCarContinuous-v0": 90.0,
    "LunarLanderContinuous": 230.0,
    # MuJoCo (``pip install "sail-sb3[mujoco]"``): the maximum return, 1000 steps of +1.
    "InvertedPendulum": 1000.0,
    # Image task: the optimal controller's mean over the 100 held-out episodes is -2.45.
    "MovingDot-v0": -2.5,
}

#: Environment variable naming the directory of trained teachers.
TEACHER_DIR_ENV_VAR = "SAIL_SB3_TEACHER_DIR"


# --------------------------------------------------------------------------------------------
# Scripted teachers
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Trained teachers
# --------------------------------------------------------------------------------------------


def _constant(value: float) -> Callable[[float], float]:
    """A constant schedule (used when loading: the saved schedules are never unpickled)."""

    def schedule(_: float) -> float:
        return value

    return schedule


@dataclasses.dataclass(frozen=True)
class TeacherConfig:
    """How a trained teacher is trained.

    Attributes:
        algo: Stable-Baselines3 algorithm name (``"PPO"``, ``"DQN"``, ``"SAC"`` or ``"TD3"``);
            :func:`load_sb3_teacher` loads the zip with this class.
        n_timesteps: default number of training steps.
        n_envs: number of parallel training environments.
        hyperparams: keyword arguments of the algorithm's constructor (rl-zoo3's values).
        source: where the hyper-parameters come from.
    """

    algo: Literal["PPO", "DQN", "SAC", "TD3"]
    n_timesteps: int
    n_envs: int
    hyperparams: dict[str, Any]
    source: str = "rl-zoo3 hyperparams"


_DQN_ACROBOT: dict[str, Any] = dict(
    learning_rate=6.3e-4,
    batch_size=128,
    buffer_size=50_000,
    learning_starts=0,
    gamma=0.99,
    target_update_interval=250,
    train_freq=4,
    gradient_steps=-1,
    exploration_fraction=0.12,
    exploration_final_eps=0.1,
    policy_kwargs=dict(net_arch=[256, 256]),
)

#: Training recipe of each trained teacher, keyed by canonical environment name.
TEACHER_CONFIGS: dict[str, TeacherConfig] = {
    "CartPole-v1": TeacherConfig(
        algo="PPO",
        n_timesteps=PPO_CARTPOLE.n_timesteps,
        n_envs=PPO_CARTPOLE.n_envs,
        hyperparams=dict(PPO_CARTPOLE.hyperparams),
        source=PPO_CARTPOLE.source,
    ),
    "MountainCar-v0": TeacherConfig(
        algo="DQN",
        n_timesteps=120_000,
        n_envs=1,
        hyperparams=dict(
            learning_rate=4e-3,
            batch_size=128,
            buffer_size=10_000,
            learning_starts=1000,
            gamma=0.98,
            target_update_interval=600,
            train_freq=16,
            gradient_steps=8,
            exploration_fraction=0.2,
            exploration_final_eps=0.07,
            policy_kwargs=dict(net_arch=[256, 256]),
        ),
        source="rl-zoo3 hyperparams/dqn.yml (MountainCar-v0)",
    ),
    "Acrobot-v1": TeacherConfig(
        algo="DQN",
        n_timesteps=100_000,
        n_envs=1,
        hyperparams=dict(_DQN_ACROBOT),
        source="rl-zoo3 hyperparams/dqn.yml (Acrobot-v1)",
    ),
    "LunarLander": TeacherConfig(
        algo="DQN",
        n_timesteps=100_000,
        n_envs=1,
        hyperparams=dict(_DQN_ACROBOT),
        source="rl-zoo3 hyperparams/dqn.yml (LunarLander-v2)",
    ),
    "Pendulum-v1": TeacherConfig(
        algo="SAC",
        n_timesteps=20_000,
        n_envs=1,
        # rl-zoo3 sets only the learning rate; everything else is SB3's SAC default.
        hyperparams=dict(learning_rate=1e-3),
        source="rl-zoo3 hyperparams/sac.yml (Pendulum-v1)",
    ),
    "MountainCarContinuous-v0": TeacherConfig(
        algo="SAC",
        n_timesteps=50_000,
        n_envs=1,
        hyperparams=dict(
            learning_rate=3e-4,
            buffer_size=50_000,
            batch_size=512,
            ent_coef=0.1,
            train_freq=32,
            gradient_steps=32,
            gamma=0.9999,
            tau=0.01,
            learning_starts=0,
            use_sde=True,
            policy_kwargs=dict(log_std_init=-3.67, net_arch=[64, 64]),
        ),
        source="rl-zoo3 hyperparams/sac.yml (MountainCarContinuous-v0)",
    ),
}


#: SB3 algorithm classes a teacher zip can be loaded with, by name.
SB3_ALGOS: tuple[str, ...] = ("A2C", "DDPG", "DQN", "PPO", "SAC", "TD3")

#: Module of the policy class each SB3 algorithm saves (``data["policy_class"]["__module__"]``
#: in its zip). A2C and PPO share ``common.policies``, DDPG uses TD3's policies: those zips
#: alone do not tell their algorithm apart.
_POLICY_MODULES: dict[str, str] = {
    "A2C": "stable_baselines3.common.policies",
    "PPO": "stable_baselines3.common.policies",
    "DQN": "stable_baselines3.dqn.policies",
    "SAC": "stable_baselines3.sac.policies",
    "TD3": "stable_baselines3.td3.policies",
    "DDPG": "stable_baselines3.td3.policies",
}


def _algo_class(algo: str) -> type[Any]:
    import stable_baselines3

    name = algo.upper()
    if name not in SB3_ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {list(SB3_ALGOS)}")
    return getattr(stable_baselines3, name)  # type: ignore[no-any-return]


def _zip_policy_module(path: Path) -> str:
    """Module of the policy class recorded in an SB3 zip's ``data`` (``""`` if absent)."""
    import json
    import zipfile

    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data").decode("utf-8"))
    return str(data.get("policy_class", {}).get("__module__", ""))


def zip_algorithms(path: str | os.PathLike[str]) -> list[str]:
    """The SB3 algorithms whose policy class matches the one recorded in a zip.

    Args:
        path: an SB3 zip.

    Returns:
        The matching names of :data:`SB3_ALGOS` (e.g. ``["SAC"]``, or ``["A2C", "PPO"]`` for
        an on-policy zip), empty when the policy class is not one of SB3's.
    """
    module = _zip_policy_module(Path(path))
    return [algo for algo in SB3_ALGOS if _POLICY_MODULES[algo] == module]


def teacher_algorithm(path: str | os.PathLike[str], env_id: str, algo: str | None = None) -> str:
    """The SB3 algorithm a teacher zip is loaded with.

    In order: ``algo`` when given; else the :data:`TEACHER_CONFIGS` recipe's ``algo`` when it
    matches the zip's policy class; else the only algorithm the zip's policy class belongs to;
    else ``"PPO"`` for an on-policy (A2C/PPO) zip without a recipe.

    Args:
        path: the zip.
        env_id: the environment the teacher acts in (selects the recipe).
        algo: explicit algorithm name (case-insensitive).

    Returns:
        One of :data:`SB3_ALGOS`.

    Raises:
        ValueError: if ``algo`` is unknown or contradicts the zip's policy class, or the zip's
            policy class is not one of SB3's and no ``algo`` is given.
    """
    candidates = zip_algorithms(path)
    if algo is not None:
        name = algo.upper()
        _algo_class(name)
        if candidates and name not in candidates:
            raise ValueError(
                f"{path} holds a {' / '.join(candidates)} policy, not {name}: pass the "
                "algorithm it was trained with"
            )
        return name
    canonical = canonical_env_name(resolve_env_id(env_id))
    recipe = TEACHER_CONFIGS.get(canonical)
    if recipe is not None and recipe.algo in candidates:
        return recipe.algo
    if len(candidates) == 1:
        return candidates[0]
    if "PPO" in candidates:
        return "PPO"
    if "TD3" in candidates:
        return "TD3"
    raise ValueError(
        f"cannot tell the SB3 algorithm of {path} (policy class from "
        f"{_zip_policy_module(Path(path))!r}): pass algo=one of {list(SB3_ALGOS)}"
    )


def _config(env_id: str) -> tuple[str, TeacherConfig]:
    name = canonical_env_name(resolve_env_id(env_id))
    if name not in TEACHER_CONFIGS:
        raise ValueError(
            f"no trained-teacher recipe for {env_id!r}; available: {sorted(TEACHER_CONFIGS)}"
        )
    return name, TEACHER_CONFIGS[name]


def teacher_cache_dir(cache_dir: str | os.PathLike[str] | None = None) -> Path:
    """Directory where trained teachers are saved and first looked up.

    Args:
        cache_dir: explicit directory; takes precedence over everything else.

    Returns:
        ``cache_dir`` if given, else the ``SAIL_SB3_TEACHER_DIR`` environment variable if set
        and non-empty, else ``~/.cache/sail_sb3/teachers``. The directory is not created.
    """
    if cache_dir is not None:
        return Path(cache_dir).expanduser()
    env = os.environ.get(TEACHER_DIR_ENV_VAR)
    if env:
        return Path(env).expanduser()
    return Path.home() / ".cache" / "sail_sb3" / "teachers"


#: The trained teachers shipped with the package (package data, in the wheel too).
SHIPPED_TEACHER_DIR = Path(__file__).resolve().parent / "data" / "teachers"


def shipped_trained_teachers() -> set[str]:
    """Canonical names of the envs whose trained teacher ships with the package (those that
    reached their band, as the shipped ``results.json`` records)."""
    path = SHIPPED_TEACHER_DIR / "results.json"
    try:
        envs = json.loads(path.read_text(encoding="utf-8")).get("envs", {})
    except (OSError, ValueError):
        return set()
    return {
        name
        for name, entry in envs.items()
        if isinstance(entry.get("trained"), dict) and entry["trained"].get("passed")
    }


def committed_teacher_dir() -> Path | None:
    """The directory of the trained teachers shipped with ``sail_sb3`` (``sail_sb3/data/teachers``).

    It is package data: an installed wheel has it as well as a checkout.

    Returns:
        :data:`SHIPPED_TEACHER_DIR`, or ``None`` if it is missing (a broken install).
    """
    return SHIPPED_TEACHER_DIR if SHIPPED_TEACHER_DIR.is_dir() else None


def teacher_path(env_id: str, cache_dir: str | os.PathLike[str] | None = None) -> Path:
    """Path of the trained teacher zip of ``env_id`` in the cache directory.

    Args:
        env_id: environment id or bare name.
        cache_dir: cache directory (see :func:`teacher_cache_dir`).

    Returns:
        ``<cache dir>/<canonical name>.zip``.
    """
    return teacher_cache_dir(cache_dir) / f"{canonical_env_name(resolve_env_id(env_id))}.zip"


def train_teacher(
    env_id: str,
    *,
    seed: int = 0,
    total_timesteps: int | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    verbose: int = 0,
    progress_bar: bool = False,
) -> Any:
    """Train the teacher of ``env_id`` with its :data:`TEACHER_CONFIGS` recipe and save it.

    Args:
        env_id: environment id or bare name.
        seed: seed of the algorithm and of the training environments (training seeds are far
            below :data:`sail_sb3.evaluation.EVAL_SEED`).
        total_timesteps: training steps; the recipe's ``n_timesteps`` when omitted. On-policy
            algorithms (PPO, A2C) round it up to whole rollouts of ``n_envs x n_steps``.
        cache_dir: where to save the zip (see :func:`teacher_cache_dir`).
        verbose: SB3 verbosity.
        progress_bar: show SB3's progress bar (needs ``tqdm`` and ``rich``).

    Returns:
        The trained Stable-Baselines3 model, saved to ``<cache dir>/<canonical name>.zip``.

    Raises:
        ValueError: if no recipe exists for ``env_id``.
    """
    from stable_baselines3.common.env_util import make_vec_env

    name, config = _config(env_id)
    algo_cls = _algo_class(config.algo)
    venv = make_vec_env(resolve_env_id(env_id), n_envs=config.n_envs, seed=seed)
    model = algo_cls("MlpPolicy", venv, seed=seed, verbose=verbose, **config.hyperparams)
    steps = config.n_timesteps if total_timesteps is None else int(total_timesteps)
    # On-policy algorithms collect whole rollouts of n_envs x n_steps: train for the budget
    # rounded up to them, so the progress bar ends at its own total (not 20,224 / 20,000).
    rollout = int(getattr(model, "n_steps", 0) or 0) * config.n_envs
    if rollout:
        steps = -(-steps // rollout) * rollout
    model.learn(total_timesteps=steps, progress_bar=progress_bar)
    path = teacher_path(name, cache_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    venv.close()
    return model


def _load_custom_objects(env_id: str) -> dict[str, Any]:
    env = make_env(env_id)
    name = canonical_env_name(resolve_env_id(env_id))
    hyperparams = TEACHER_CONFIGS[name].hyperparams if name in TEACHER_CONFIGS else {}
    objects: dict[str, Any] = {
        "observation_space": env.observation_space,
        "action_space": env.action_space,
        # Schedules are rebuilt from the recipe (SB3's ``_setup_model`` derives
        # ``lr_schedule`` from ``learning_rate``), so no function pickled by another SB3
        # version is ever unpickled.
        "learning_rate": hyperparams.get("learning_rate", 1e-4),
        "lr_schedule": _constant(0.0),
        "clip_range": hyperparams.get("clip_range", 0.2),
        "clip_range_vf": None,
        "exploration_schedule": _constant(0.0),
        # Off-policy algorithms: the action noise (numpy arrays) is not needed to act, and
        # ``_setup_model`` picks SB3's own replay buffer class when it is None.
        "action_noise": None,
        "replay_buffer_class": None,
        # Rollout bookkeeping (numpy arrays, deques) may have been pickled by another numpy.
        "_last_obs": None,
        "_last_original_obs": None,
        "_last_episode_starts": None,
        "ep_info_buffer": None,
        "ep_success_buffer": None,
    }
    env.close()
    return objects


def load_sb3_teacher(
    path: str | os.PathLike[str],
    env_id: str,
    *,
    algo: str | None = None,
    device: str = "cpu",
) -> Any:
    """Load a Stable-Baselines3 teacher zip saved by either supported stack.

    The zip is loaded with the class of its algorithm (:func:`teacher_algorithm`: ``algo``,
    else the :data:`TEACHER_CONFIGS` recipe's, else the one the zip's policy class tells), so
    a SAC or TD3 zip loads as SAC or TD3. The pickled schedules are replaced by the recipe's
    ``learning_rate`` / ``clip_range`` (SB3 defaults for environments without a recipe), the
    spaces by those of a fresh environment, the action noise and replay-buffer class by
    SB3's defaults, and the rollout bookkeeping (last observation, episode-info buffers) is
    reset, as on a fresh model.

    Args:
        path: the zip file.
        env_id: the environment the teacher acts in (its spaces replace the pickled ones).
        algo: the SB3 algorithm name (``"PPO"``, ``"DQN"``, ``"SAC"``, ...); see
            :func:`teacher_algorithm` for the default.
        device: torch device of the loaded policy.

    Returns:
        The loaded model, an instance of its algorithm's class.

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        ValueError: if ``algo`` contradicts the zip or the algorithm cannot be told.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no teacher zip at {path}")
    algo_cls = _algo_class(teacher_algorithm(path, env_id, algo))
    with warnings.catch_warnings():
        # SB3 >= 2.4 loading a DQN saved by SB3 < 2.4 truncates the optimizer state (which
        # also covered the target network) and says so; harmless for a teacher.
        warnings.filterwarnings("ignore", message="You are probably loading a DQN model")
        return algo_cls.load(path, device=device, custom_objects=_load_custom_objects(env_id))


def _trained_candidates(name: str, cache_dir: str | os.PathLike[str] | None) -> list[Path]:
    """Where a trained teacher zip of ``name`` is looked for, in order."""
    candidates = [teacher_path(name, cache_dir)]
    committed = committed_teacher_dir()
    if committed is not None:
        candidates.append(committed / f"{name}.zip")
    return candidates


def auto_teacher_kind(
    env_id: str, cache_dir: str | os.PathLike[str] | None = None
) -> Literal["trained", "scripted"]:
    """The kind ``load_teacher(env_id, kind="auto")`` returns: trained if a zip is found.

    Args:
        env_id: environment id or bare name.
        cache_dir: cache directory (see :func:`teacher_cache_dir`).

    Returns:
        ``"trained"`` when a trained teacher zip exists (cache, then committed), else
        ``"scripted"``.

    Raises:
        FileNotFoundError: when there is neither a trained zip nor a scripted teacher.
    """
    if env_id in PIXEL_STATE_ENVS or env_id.startswith(MINIGRID_PREFIX):
        return "scripted"  # see load_teacher
    name = canonical_env_name(resolve_env_id(env_id))
    if any(c.is_file() for c in _trained_candidates(name, cache_dir)):
        return "trained"
    if name in _SCRIPTED:
        return "scripted"
    raise FileNotFoundError(f"no trained or scripted teacher for {env_id!r}")


def load_teacher(
    env_id: str,
    *,
    kind: Literal["auto", "trained", "scripted"] = "auto",
    cache_dir: str | os.PathLike[str] | None = None,
    train_if_missing: bool = False,
) -> Any:
    """The teacher of ``env_id``: a trained SB3 model or a :class:`ScriptedTeacher`.

    Args:
        env_id: environment id or bare name.
        kind: ``"trained"`` looks for ``<canonical name>.zip`` in the cache directory, then
            among the teachers shipped with the package (``sail_sb3/data/teachers``);
            ``"scripted"`` returns :func:`scripted_teacher`; ``"auto"`` returns the trained
            teacher if found, else the scripted one with a warning (P is then measured against
            another teacher).
        cache_dir: cache directory (see :func:`teacher_cache_dir`).
        train_if_missing: with ``kind="trained"`` or ``"auto"``, train (and cache) the teacher
            when no zip is found instead of failing / falling back.

    Pixel env ids (``PixelCartPole-v1``, ``PixelMountainCar-v0``: the keys of
    :data:`sail_sb3.envs.pixels.PIXEL_STATE_ENVS`) get the teacher of the state env they render
    wrapped in an unbound :class:`~sail_sb3.envs.pixels.StateTeacher`, a privileged teacher
    acting on the env's hidden state: :func:`sail_sb3.demos.collect_trajectories` binds it to
    the env it rolls out (it cannot act on an env it is not bound to, so it cannot be passed
    to :func:`sail_sb3.evaluation.evaluate`). For them ``"auto"`` means ``"scripted"``: the
    trained teachers act every step, and lose at the pixel envs' action repeat (the shipped
    CartPole PPO: 486 mean return at ``frame_skip=2``, 85 at 4, where the scripted one scores
    500; see :mod:`sail_sb3.envs.pixels`); ``"trained"`` still gives the state env's trained
    teacher.

    ``PixelMiniGrid-*`` ids get the shortest-path teacher, unbound
    (:class:`~sail_sb3.envs.minigrid.UnboundMiniGridTeacher`), bound the same way.

    Returns:
        Something with SB3's ``predict``: an SB3 model, a :class:`ScriptedTeacher`, or for a
        pixel env id an unbound :class:`~sail_sb3.envs.pixels.StateTeacher` /
        :class:`~sail_sb3.envs.minigrid.UnboundMiniGridTeacher`.

    Raises:
        ValueError: on an unknown ``kind``, or ``kind="scripted"`` without a scripted teacher.
        FileNotFoundError: with ``kind="trained"`` (or ``"auto"`` without a scripted teacher)
            when no zip is found and ``train_if_missing`` is false; the message names the
            paths searched and the command that trains the teacher.
    """
    if kind not in ("auto", "trained", "scripted"):
        raise ValueError(f"kind must be 'auto', 'trained' or 'scripted', got {kind!r}")
    if env_id.startswith(MINIGRID_PREFIX):
        if kind == "trained":
            raise ValueError(f"no trained teacher for {env_id!r}: use kind='scripted'")
        from sail_sb3.envs.minigrid import UnboundMiniGridTeacher

        return UnboundMiniGridTeacher()
    if env_id in PIXEL_STATE_ENVS:
        state_env = PIXEL_STATE_ENVS[env_id]
        inner_kind: Literal["trained", "scripted"] = "trained" if kind == "trained" else "scripted"
        inner = load_teacher(
            state_env, kind=inner_kind, cache_dir=cache_dir, train_if_missing=train_if_missing
        )
        described = f"scripted ({inner.name})" if isinstance(inner, ScriptedTeacher) else "trained"
        return StateTeacher(inner, name=f"{state_env} {described}, on the hidden state")
    if kind == "scripted":
        return scripted_teacher(env_id)
    name = canonical_env_name(resolve_env_id(env_id))
    candidates = _trained_candidates(name, cache_dir)
    for candidate in candidates:
        if candidate.is_file():
            return load_sb3_teacher(candidate, env_id)
    if train_if_missing and name in TEACHER_CONFIGS:
        return train_teacher(env_id, cache_dir=cache_dir)
    if kind == "auto" and name in _SCRIPTED:
        if name in shipped_trained_teachers():  # one should be here: say what happens instead
            warnings.warn(
                f"no trained teacher for {env_id!r} (searched: "
                f"{', '.join(str(c) for c in candidates)}): using the scripted one. Pass "
                "kind='scripted' to ask for it, or train one with `sail-sb3 teacher --env "
                f"{name} --kind trained --train`",
                UserWarning,
                stacklevel=2,
            )
        return scripted_teacher(env_id)
    searched = ", ".join(str(c) for c in candidates)
    how = (
        f"train one with `sail-sb3 teacher --env {name} --kind trained --train` (or "
        f"load_teacher({name!r}, train_if_missing=True))"
        if name in TEACHER_CONFIGS
        else "no training recipe ships for it: pass kind='scripted' if there is a scripted one"
    )
    raise FileNotFoundError(f"no trained teacher for {env_id!r}; searched: {searched}; {how}")
