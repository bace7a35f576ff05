"""What a teacher must reach and how the trained ones are trained.

:data:`TEACHER_BANDS` is the return a teacher must reach on the held-out evaluation episodes;
:data:`TEACHER_CONFIGS` the training recipe (rl-zoo3's published hyper-parameters) of every
trained teacher.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

from sail_sb3.common.zoo import PPO_CARTPOLE

__all__ = [
    "BELOW_BAND_FLOORS",
    "TEACHER_BANDS",
    "TEACHER_CONFIGS",
    "TeacherConfig",
    "ships_below_band",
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
    # MuJoCo locomotion: the low end of rl-zoo3's published returns (Hopper 2,300-3,600,
    # HalfCheetah 5,800-9,600 over its PPO/SAC/TD3/TQC agents).
    "Hopper": 2300.0,
    "HalfCheetah": 5800.0,
    # Image task: the optimal controller's mean over the 100 held-out episodes is -2.45.
    "MovingDot-v0": -2.5,
}

#: Trained teachers that may ship below their band, with the mean return they must still
#: reach. Hopper: five recipes on 2 cores got at most 1,801 (rl-zoo3's agents: 2,300-3,600;
#: ``benchmarks/teachers/README.md``); 1,500 is a hopping gait, well above standing still
#: (about 1,000: a thousand steps of the alive bonus). A teacher shipped this way is flagged
#: ``below_band`` in the shipped ``results.json``, :func:`~sail_sb3.teachers.load_teacher`
#: warns when it loads it, and P is measured against it (the teacher actually used).
BELOW_BAND_FLOORS: dict[str, float] = {"Hopper": 1500.0}


def ships_below_band(name: str, mean_return: float) -> bool:
    """Whether a trained teacher of ``name`` (canonical name) with ``mean_return`` on the
    held-out episodes ships below its band: it missed the band and reached the env's floor in
    :data:`BELOW_BAND_FLOORS` (envs without a floor ship only in band)."""
    floor = BELOW_BAND_FLOORS.get(name)
    return floor is not None and floor <= mean_return < TEACHER_BANDS[name]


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
        normalize: rl-zoo3's ``normalize: true``: train inside SB3's ``VecNormalize``
            (observations and rewards); the observation statistics are saved beside the zip
            and applied whenever the teacher acts
            (:class:`~sail_sb3.teachers.trained.ObsNormalizedTeacher`).
    """

    algo: Literal["PPO", "DQN", "SAC", "TD3"]
    n_timesteps: int
    n_envs: int
    hyperparams: dict[str, Any]
    source: str = "rl-zoo3 hyperparams"
    normalize: bool = False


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


def _ppo_mujoco(**hyperparams: Any) -> dict[str, Any]:
    """rl-zoo3's PPO for MuJoCo locomotion: its tuned values plus the shared policy shape."""
    import torch

    return dict(
        n_steps=512,
        **hyperparams,
        policy_kwargs=dict(
            log_std_init=-2,
            ortho_init=False,
            activation_fn=torch.nn.ReLU,
            net_arch=dict(pi=[256, 256], vf=[256, 256]),
        ),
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
    # MuJoCo (the ``mujoco`` extra): PPO with ``normalize: true``, one env, 1e6 steps;
    # HalfCheetah with rl-zoo3's tuned values, Hopper with the PPO paper's.
    "Hopper": TeacherConfig(
        algo="PPO",
        n_timesteps=1_000_000,
        n_envs=1,
        # The PPO paper's MuJoCo settings (Schulman et al. 2017, Table 3), which are SB3's
        # PPO defaults: 2048 steps per rollout, 10 epochs of minibatches of 64, Adam 3e-4,
        # gamma 0.99, GAE 0.95, 2 x 64 tanh networks. rl-zoo3's tuned Hopper recipe got
        # 344, 10 and (gamma 0.99) 710 here; these settings 1,552 (seed 0), still short of
        # the 2,300 band (benchmarks/teachers/README.md).
        hyperparams=dict(
            n_steps=2048,
            batch_size=64,
            n_epochs=10,
            learning_rate=3e-4,
            gamma=0.99,
            gae_lambda=0.95,
            clip_range=0.2,
        ),
        source="PPO paper MuJoCo settings = SB3 PPO defaults (Hopper-v4)",
        normalize=True,
    ),
    "HalfCheetah": TeacherConfig(
        algo="PPO",
        n_timesteps=1_000_000,
        n_envs=1,
        hyperparams=_ppo_mujoco(
            batch_size=64,
            gamma=0.98,
            learning_rate=2.0633e-05,
            ent_coef=0.000401762,
            clip_range=0.1,
            n_epochs=20,
            gae_lambda=0.92,
            max_grad_norm=0.8,
            vf_coef=0.58096,
        ),
        source="rl-zoo3 hyperparams/ppo.yml (HalfCheetah-v4)",
        normalize=True,
    ),
}
