"""GAIfO: Generative Adversarial Imitation from Observation (Torabi, Warnell, Stone, 2019).

GAIfO is GAIL whose discriminator sees state transitions ``(s, s')`` only, never actions. This
module is a thin ``sail_sb3``-shaped constructor around ``imitation``'s
:class:`~imitation.algorithms.adversarial.gail.GAIL` with a state-only reward net::

    BasicRewardNet(obs_space, act_space, use_state=True, use_action=False,
                   use_next_state=True, normalize_input_layer=RunningNorm)

and an SB3 on-policy generator (PPO by default, rl-zoo3's CartPole settings). On image
observations the discriminator is imitation's ``CnnRewardNet`` on ``(s, s')`` instead, and
the generator takes ``"CnnPolicy"``.

``imitation`` is optional (it pins the compat stack: gymnasium 0.29, SB3 2.2): this module
imports without it and :class:`GAIfO` raises an ``ImportError`` naming
``pip install sail-sb3[imitation]`` when constructed.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import weakref
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from sail_sb3.common.compat import imitation_available, resolve_env_id
from sail_sb3.common.images import load_for_space
from sail_sb3.common.zoo import PPO_CARTPOLE
from sail_sb3.demos import StateDemonstrations
from sail_sb3.gaifo.rewards import check_reward, gail_trainer_class

__all__ = ["GAIFO", "GAIfO", "load_generator", "placeholder_transitions"]

SelfGAIfO = TypeVar("SelfGAIfO", bound="GAIfO")

_IMITATION_HINT = (
    "GAIfO is built on the optional 'imitation' package (compat stack: gymnasium 0.29, "
    "Stable-Baselines3 2.2): install it with `pip install sail-sb3[imitation]`"
)

#: Name of the small JSON file added to a saved generator zip (ignored by SB3's ``load``).
_META_NAME = "sail_sb3_gaifo.json"

#: rl-zoo3's PPO hyper-parameters for CartPole-v1 (hyperparams/ppo.yml), used for the generator
#: unless ``gen_kwargs`` overrides them. The linear schedules decay over one ``learn`` call.
DEFAULT_PPO_KWARGS: dict[str, Any] = dict(PPO_CARTPOLE.hyperparams)

#: Default number of parallel generator environments (rl-zoo3's ``n_envs`` for CartPole PPO).
DEFAULT_N_ENVS = PPO_CARTPOLE.n_envs


def _require_imitation() -> None:
    if not imitation_available():
        raise ImportError(_IMITATION_HINT)


def _on_policy_class(gen_algo: Any) -> type[Any]:
    from stable_baselines3 import A2C, PPO
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    names: dict[str, type[Any]] = {"ppo": PPO, "a2c": A2C}
    if isinstance(gen_algo, str):
        if gen_algo.lower() not in names:
            raise ValueError(f"unknown gen_algo {gen_algo!r}; expected one of {sorted(names)}")
        return names[gen_algo.lower()]
    if isinstance(gen_algo, type) and issubclass(gen_algo, OnPolicyAlgorithm):
        return gen_algo
    raise ValueError(
        f"gen_algo must be 'ppo', 'a2c' or an SB3 on-policy algorithm class, got {gen_algo!r}"
    )


def _normalized_policy_kwargs(policy_kwargs: Any, obs_space: Any) -> dict[str, Any]:
    """The generator's ``policy_kwargs`` with imitation's observation-normalising extractor."""
    from imitation.policies.base import NormalizeFeaturesExtractor
    from stable_baselines3.common.preprocessing import is_image_space

    if is_image_space(obs_space, check_channels=False):
        raise ValueError(
            "normalize_obs=True is for vector observations; on images the CNN policy already "
            "scales pixels to [0, 1]"
        )
    kwargs = dict(policy_kwargs or {})
    if "features_extractor_class" in kwargs:
        raise ValueError(
            "normalize_obs=True sets the generator's features_extractor_class "
            "(imitation's NormalizeFeaturesExtractor); pass either normalize_obs=True or "
            f"gen_kwargs['policy_kwargs']['features_extractor_class'], not both "
            f"(got {kwargs['features_extractor_class']!r})"
        )
    kwargs["features_extractor_class"] = NormalizeFeaturesExtractor
    return kwargs


def placeholder_transitions(demos: StateDemonstrations, action_space: Any) -> Any:
    """``imitation`` ``Transitions`` of observation-only demonstrations, with placeholder actions.

    ``imitation``'s ``Transitions`` require ``acts``, and its reward nets preprocess them (a
    ``Discrete`` action is one-hot encoded) even when ``use_action=False``; so every action is
    a valid placeholder, the zero of ``action_space`` (action ``0`` for ``Discrete``). A state-only
    reward net never reads it: the discriminator's input is ``(s, s')`` alone. ``dones`` mark the
    last transition of every terminal trajectory (as ``imitation.data.rollout`` does).

    Args:
        demos: the observation-only demonstrations.
        action_space: the environment's action space.

    Returns:
        ``imitation.data.types.Transitions`` with ``sum_i T_i`` rows.
    """
    _require_imitation()
    from imitation.data import types

    obs, next_obs = demos.transitions()
    n = len(obs)
    shape = tuple(action_space.shape or ())
    acts = np.zeros((n, *shape), dtype=action_space.dtype)
    dones = np.zeros(n, dtype=bool)
    end = np.cumsum([len(o) - 1 for o in demos.observations]) - 1
    dones[end] = np.asarray(demos.terminal, dtype=bool)
    infos = np.array([{}] * n)
    return types.Transitions(obs=obs, acts=acts, infos=infos, next_obs=next_obs, dones=dones)


class GAIfO:
    """GAIfO from observation-only demonstrations: ``imitation``'s GAIL, state-only discriminator.

    Usage mirrors :class:`sail_sb3.SAIL`::

        model = GAIfO("MlpPolicy", "CartPole-v1", demonstrations=demos, seed=0,
                      allow_variable_horizon=True).learn(200_000)
        action, _ = model.predict(obs, deterministic=True)

    **Placeholder actions.** The discriminator's expert data is built from the demonstrations'
    observations with placeholder actions (:func:`placeholder_transitions`): ``imitation`` needs
    ``acts`` in its ``Transitions``, the state-only reward net ignores them. Teacher actions in the
    input (e.g. ``TrajectoryWithRew``) are never read.

    **Variable horizon.** ``imitation`` refuses episodes of different lengths unless
    ``allow_variable_horizon=True``; CartPole, MountainCar, Acrobot and LunarLander all terminate
    early, so they need it. It biases the result: when an episode ends is itself information the
    discriminator never sees, and the learned reward's sign, not the task, decides whether the
    agent wants episodes to end. GAIL's reward (``reward="gail"``, the default)
    ``-log(1 - D(s, s'))`` is always positive, so every extra step pays: a survival bonus. It
    helps where the teacher survives as long as possible (CartPole) and hurts where the teacher
    ends the episode early by reaching a goal (MountainCar, Acrobot, a maze), where prolonging
    the episode is rewarded (see imitation's "variable horizon" documentation).
    ``reward="log-d"`` (``log D(s, s')``, always negative) turns it into a step cost for those
    tasks (see :mod:`sail_sb3.gaifo.rewards`). Absorbing states would remove the bias;
    ``imitation`` does not implement them.

    **Budget.** Training runs in rounds of ``n_envs * n_steps`` generator steps: after each
    rollout the discriminator takes ``n_disc_updates_per_round`` steps on ``demo_batch_size``
    expert and as many generator transitions (exactly ``imitation``'s ``GAIL.train`` round,
    executed from inside one SB3 ``learn`` call so that schedules, callbacks and progress bars
    span the whole budget). Like SB3, ``learn(total_timesteps)`` ends after the first whole
    rollout reaching ``total_timesteps``, so :attr:`num_timesteps` >= ``total_timesteps``.

    Args:
        policy: the generator's SB3 policy (``"MlpPolicy"``; ``"CnnPolicy"`` for images).
        env: env id (``n_envs`` copies are made with ``make_vec_env`` and seeded with
            ``seed``), a gymnasium env or a VecEnv.
        demonstrations: the teacher's demonstrations, anything
            :func:`sail_sb3.demos.load_demonstrations` accepts.
        seed: seed of numpy, torch, the environments and the generator.
        gen_algo: the generator: ``"ppo"`` (default), ``"a2c"`` or an SB3 on-policy class.
        gen_kwargs: keyword arguments of the generator's constructor; for PPO they update
            :data:`DEFAULT_PPO_KWARGS` (rl-zoo3's CartPole settings).
        normalize_obs: standardise the generator policy's observations with running
            statistics (``imitation``'s ``NormalizeFeaturesExtractor`` with ``RunningNorm``, as
            imitation's own MuJoCo GAIL configurations do). rl-zoo3's MuJoCo PPO recipes need
            normalised observations; SB3's ``VecNormalize`` would not do here, because it would
            also change what the discriminator compares with the raw demonstrations. The
            statistics live in the policy, so they are saved with it (loading such a model
            needs ``imitation``). Vector observations only (the CNN policy scales pixels).
        n_envs: parallel generator environments when ``env`` is an id.
        demo_batch_size: expert transitions per discriminator step (as many generator ones are
            added); reduced to the number of demonstration transitions if larger (``imitation``
            refuses a batch larger than its data).
        n_disc_updates_per_round: discriminator steps after each generator rollout.
        gen_replay_buffer_capacity: generator transitions kept for the discriminator
            (``imitation``'s default: one round's worth).
        allow_variable_horizon: let episodes have different lengths (see above).
        reward: the generator's reward as a function of the discriminator's ``D`` (the
            probability that a transition is the teacher's): ``"gail"`` (``-log(1 - D)``,
            positive, imitation's GAIL) or ``"log-d"`` (``log D``, negative); see above and
            :mod:`sail_sb3.gaifo.rewards`.
        disc_opt_kwargs: keyword arguments of the discriminator's Adam optimiser.
        reward_net_kwargs: extra keyword arguments of ``BasicRewardNet`` (e.g. ``hid_sizes``).
        gail_kwargs: extra keyword arguments of ``imitation``'s ``GAIL``.
        verbose: 0 silent; 1 prints SB3's and imitation's log tables.
        tensorboard_log: directory for imitation's and SB3's logs (``None``: a temporary one,
            removed with the model).
        device: torch device of the generator and the discriminator.

    Attributes:
        gen_algo: the SB3 generator (what :meth:`save` writes).
        trainer: ``imitation``'s ``GAIL`` trainer (with ``reward``'s reward).
        reward: the generator's reward, ``"gail"`` or ``"log-d"``.
        reward_net: the state-only ``BasicRewardNet`` (the discriminator's logits).
        last_train_stats: ``discriminator_accuracy``, ``discriminator_loss``,
            ``generator_loss`` (the generator's PPO loss) of the last round.
        train_history: the same, with ``timesteps``, for every round.

    Raises:
        ImportError: if ``imitation`` is not installed.
        ValueError: on an unknown ``gen_algo`` or ``reward``, or missing demonstrations.
    """

    #: Whether the reward net sees actions (``False``: GAIfO). Subclasses that set it ``True``
    #: must override :meth:`_expert_transitions` to provide real actions.
    use_action = False

    def __init__(
        self,
        policy: Any,
        env: Any,
        demonstrations: Any = None,
        *,
        seed: int | None = None,
        gen_algo: Any = "ppo",
        gen_kwargs: Mapping[str, Any] | None = None,
        normalize_obs: bool = False,
        n_envs: int = DEFAULT_N_ENVS,
        demo_batch_size: int = 1024,
        n_disc_updates_per_round: int = 8,
        gen_replay_buffer_capacity: int | None = None,
        allow_variable_horizon: bool = False,
        reward: str = "gail",
        disc_opt_kwargs: Mapping[str, Any] | None = None,
        reward_net_kwargs: Mapping[str, Any] | None = None,
        gail_kwargs: Mapping[str, Any] | None = None,
        verbose: int = 0,
        tensorboard_log: str | None = None,
        device: str = "auto",
    ) -> None:
        _require_imitation()
        from imitation.rewards.reward_nets import BasicRewardNet, CnnRewardNet
        from imitation.util import logger as imit_logger
        from imitation.util.networks import RunningNorm
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.preprocessing import (
            is_image_space,
            is_image_space_channels_first,
        )
        from stable_baselines3.common.utils import set_random_seed
        from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecTransposeImage

        if demonstrations is None:
            raise ValueError(
                "GAIfO needs demonstrations= to train; to only predict, use GAIfO.load(path)"
            )
        algo_cls = _on_policy_class(gen_algo)
        self.reward = check_reward(reward)
        if seed is not None:
            set_random_seed(seed)
        if isinstance(env, str):
            venv = make_vec_env(resolve_env_id(env), n_envs=int(n_envs), seed=seed)
        elif isinstance(env, VecEnv):
            venv = env
        else:
            venv = DummyVecEnv([lambda: env])
        self.env = venv
        self.seed = seed
        self.verbose = int(verbose)
        self.allow_variable_horizon = bool(allow_variable_horizon)
        obs_space = venv.observation_space
        if is_image_space(obs_space) and not is_image_space_channels_first(obs_space):  # type: ignore[arg-type]
            # imitation hands raw buffer frames to the policy: transpose once, up front.
            venv = VecTransposeImage(venv)
            self.env = venv
        self.demonstrations = load_for_space(demonstrations, venv.observation_space)
        expert = self._expert_transitions(demonstrations, venv.action_space)

        kwargs: dict[str, Any] = dict(DEFAULT_PPO_KWARGS) if algo_cls is PPO else {}
        kwargs.update(gen_kwargs or {})
        self.normalize_obs = bool(normalize_obs)
        if self.normalize_obs:
            kwargs["policy_kwargs"] = _normalized_policy_kwargs(
                kwargs.get("policy_kwargs"), venv.observation_space
            )
        self.gen_algo = algo_cls(
            policy, venv, seed=seed, verbose=self.verbose, device=device, **kwargs
        )
        obs_space = venv.observation_space
        if is_image_space(obs_space, check_channels=False):  # channel-first here
            # Frames: imitation's CNN reward net on (s, s'), pixels scaled to [0, 1].
            self.reward_net = CnnRewardNet(
                obs_space,
                venv.action_space,
                use_state=True,
                use_action=self.use_action,
                use_next_state=True,
                hwc_format=False,
                **dict(reward_net_kwargs or {}),
            )
        else:
            net_kwargs: dict[str, Any] = dict(normalize_input_layer=RunningNorm)
            net_kwargs.update(reward_net_kwargs or {})
            self.reward_net = BasicRewardNet(
                obs_space,
                venv.action_space,
                use_state=True,
                use_action=self.use_action,
                use_next_state=True,
                **net_kwargs,
            )
        if tensorboard_log is None:
            folder = tempfile.mkdtemp(prefix="sail_sb3_gaifo_")
            weakref.finalize(self, shutil.rmtree, folder, ignore_errors=True)
        else:
            folder = tensorboard_log
        formats = ["stdout"] if self.verbose else []
        if tensorboard_log is not None:
            formats.append("tensorboard")
        self.demo_batch_size = min(int(demo_batch_size), len(expert))
        self.n_disc_updates_per_round = int(n_disc_updates_per_round)
        self.trainer = gail_trainer_class()(
            reward=self.reward,
            demonstrations=expert,
            demo_batch_size=self.demo_batch_size,
            gen_replay_buffer_capacity=gen_replay_buffer_capacity,
            n_disc_updates_per_round=self.n_disc_updates_per_round,
            venv=venv,
            gen_algo=self.gen_algo,
            reward_net=self.reward_net,
            allow_variable_horizon=self.allow_variable_horizon,
            disc_opt_kwargs=dict(disc_opt_kwargs or {}),
            custom_logger=imit_logger.configure(folder, formats),
            log_dir=folder,
            **dict(gail_kwargs or {}),
        )
        self.last_train_stats: dict[str, float] = {}
        self.train_history: list[dict[str, float]] = []

    # ------------------------------------------------------------------ data
    def _expert_transitions(self, demonstrations: Any, action_space: Any) -> Any:
        """The discriminator's expert data: observations with placeholder actions."""
        assert self.demonstrations is not None
        return placeholder_transitions(self.demonstrations, action_space)

    # ------------------------------------------------------------------ SB3-like API
    @property
    def policy(self) -> Any:
        """The generator's SB3 policy."""
        return self.gen_algo.policy

    @property
    def num_timesteps(self) -> int:
        """Environment steps taken by the generator so far."""
        return int(self.gen_algo.num_timesteps)

    @property
    def observation_space(self) -> Any:
        return self.gen_algo.observation_space

    @property
    def action_space(self) -> Any:
        return self.gen_algo.action_space

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """The generator's action(s), as SB3's ``predict``."""
        return self.gen_algo.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )

    def learn(
        self: SelfGAIfO,
        total_timesteps: int,
        callback: Any = None,
        log_interval: int = 1,
        tb_log_name: str = "GAIfO",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfGAIfO:
        """Alternate generator rollouts and discriminator updates for ``total_timesteps`` steps.

        Args:
            total_timesteps: generator environment steps (rounded up to whole rollouts).
            callback: SB3 callback(s) of the generator's ``learn``; called at every step.
            log_interval: the generator's SB3 log interval (rollouts).
            tb_log_name: name of the run in the log directory.
            reset_num_timesteps: start counting from zero (``False`` continues).
            progress_bar: show SB3's progress bar (needs ``tqdm`` and ``rich``).

        Returns:
            This model.
        """
        from stable_baselines3.common.callbacks import CallbackList, ConvertCallback

        if not isinstance(total_timesteps, int | np.integer) or total_timesteps <= 0:
            raise ValueError(f"total_timesteps must be a positive integer, got {total_timesteps}")
        callbacks = [self.trainer.gen_callback, _discriminator_callback(self)]
        if callback is not None:
            if isinstance(callback, list):
                callbacks.extend(callback)
            elif callable(callback) and not hasattr(callback, "init_callback"):
                callbacks.append(ConvertCallback(callback))
            else:
                callbacks.append(callback)
        self.gen_algo.learn(
            total_timesteps=int(total_timesteps),
            callback=CallbackList(callbacks),
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )
        loss = self.gen_algo.logger.name_to_value.get("train/loss")
        if loss is not None:
            self.last_train_stats["generator_loss"] = float(loss)
        return self

    def _discriminator_round(self) -> None:
        """What ``imitation``'s ``GAIL.train`` does after each generator rollout."""
        from imitation.data import rollout
        from imitation.util import networks

        trainer = self.trainer
        gen_loss = self.gen_algo.logger.name_to_value.get("train/loss")
        trainer._global_step += 1
        gen_trajs, ep_lens = trainer.venv_buffering.pop_trajectories()
        trainer._check_fixed_horizon(ep_lens)
        if gen_trajs:
            trainer._gen_replay_buffer.store(rollout.flatten_trajectories_with_rew(gen_trajs))
        if trainer._gen_replay_buffer.size() == 0:
            return  # no finished episode yet: nothing to compare with the teacher
        stats: Mapping[str, float] = {}
        for _ in range(self.n_disc_updates_per_round):
            with networks.training(trainer.reward_train):
                stats = trainer.train_disc()
        record = {
            "timesteps": float(self.num_timesteps),
            "discriminator_accuracy": float(stats["disc_acc"]),
            "discriminator_loss": float(stats["disc_loss"]),
        }
        if gen_loss is not None:
            record["generator_loss"] = float(gen_loss)
        self.train_history.append(record)
        self.last_train_stats.update({k: v for k, v in record.items() if k != "timesteps"})

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Save the generator as an SB3 zip (the discriminator is not saved).

        The zip is the generator's own SB3 zip (``PPO.load`` reads it) plus a small JSON entry
        naming the algorithm, which :meth:`load` uses.

        Args:
            path: destination; ``.zip`` is added when missing (as SB3 does).

        Returns:
            The path written.
        """
        p = Path(os.fspath(path))
        if p.suffix != ".zip":
            p = p.with_name(p.name + ".zip")
        self.gen_algo.save(p)
        meta = {"gen_algo": type(self.gen_algo).__name__, "algorithm": type(self).__name__}
        with zipfile.ZipFile(p, "a") as archive:
            archive.writestr(_META_NAME, json.dumps(meta))
        return p

    @classmethod
    def load(
        cls, path: str | os.PathLike[str], env: Any = None, device: str = "auto", **kwargs: Any
    ) -> Any:
        """Load a saved generator: the SB3 model, ready to ``predict``.

        Continuing adversarial training from a saved model is not supported (the
        discriminator is not saved); build a new :class:`GAIfO` for that. Does not need
        ``imitation``, unless the model was built with ``normalize_obs=True`` (its policy's
        features extractor is imitation's).

        Args:
            path: the zip written by :meth:`save`.
            env: environment for the loaded SB3 model (optional).
            device: torch device.
            **kwargs: passed to the SB3 algorithm's ``load``.

        Returns:
            The generator (an SB3 ``PPO``/``A2C`` model).
        """
        return load_generator(path, env=env, device=device, **kwargs)


def load_generator(
    path: str | os.PathLike[str], env: Any = None, device: str = "auto", **kwargs: Any
) -> Any:
    """Load the SB3 generator saved by :meth:`GAIfO.save` (see there)."""
    from stable_baselines3 import A2C, PPO

    p = Path(os.fspath(path))
    if not p.is_file() and p.with_name(p.name + ".zip").is_file():
        p = p.with_name(p.name + ".zip")
    if not p.is_file():
        raise FileNotFoundError(f"no saved GAIfO model at {p}")
    with zipfile.ZipFile(p) as archive:
        names = archive.namelist()
        meta = json.loads(archive.read(_META_NAME)) if _META_NAME in names else {}
    classes: dict[str, type[Any]] = {"PPO": PPO, "A2C": A2C}
    algo_cls = classes.get(str(meta.get("gen_algo", "PPO")), PPO)
    return algo_cls.load(p, env=env, device=device, **kwargs)


def _discriminator_callback(model: GAIfO) -> Any:
    """The SB3 callback running a discriminator round after every generator rollout."""
    from stable_baselines3.common.callbacks import BaseCallback

    class DiscriminatorRound(BaseCallback):
        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            model._discriminator_round()

    return DiscriminatorRound()


#: Alias with the capitalisation of ``sail_sb3.SAIL``/``BCO``/``IUPE``.
GAIFO = GAIfO
