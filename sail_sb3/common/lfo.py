"""The learning-from-observation loop shared by SAIL and its baselines (BCO, IUPE).

One loop, with the SAIL paper's Algorithm 1 line numbers:

* line 5: I^s <- transitions of a uniform-random policy;
* line 7: fit the inverse dynamics model M on I^s;
* line 8: label every teacher state pair with M (a draw from M's distribution, or its mode);
* line 9: behavioural cloning of pi on those labels (+ whatever loss a subclass adds);
* lines 10-11: roll pi out, keep complete student trajectories;
* line 12: append to I^s the student transitions a subclass selects (all, by default).

Every action-space-specific step (uniform exploration, M's and pi's distributions, labels,
rollout actions, G's action input) goes through one :class:`~sail_sb3.common.actions.ActionHead`
built on SB3's distributions, so the loop has a single code path for ``Discrete`` and ``Box``.

Subclasses add only what is their own through three hooks: :meth:`_policy_aux_loss` (extra
terms of the policy update), :meth:`_after_rollouts` (e.g. a discriminator update) and
:meth:`_select_transitions` (which student transitions feed M).
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
import zipfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm, maybe_make_env
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.torch_layers import NatureCNN
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import safe_mean

from sail_sb3.common.actions import (
    SUPPORTED_ACTION_SPACES,
    ActionHead,
    check_action_space,
    make_action_head,
)
from sail_sb3.common.buffers import StudentTrajectory, TrajectoryBuffer, TransitionBuffer
from sail_sb3.common.checkpoints import (
    BUFFERS_FILE,
    CHECKPOINT_FORMAT,
    check_checkpoint_format,
    check_model_zip,
    plain_objects,
    read_buffers,
    same_space,
    saved_data,
)
from sail_sb3.common.images import env_frame_processing, is_video_source, load_for_space
from sail_sb3.common.networks import InverseDynamicsModel
from sail_sb3.common.policies import LfOCnnPolicy, LfOPolicy, space_to_dict
from sail_sb3.common.selection import POLICY_SELECTIONS, PolicySelector
from sail_sb3.common.validation import (
    check_finite,
    check_positive_int,
    check_positive_number,
    check_probability,
)
from sail_sb3.demos import StateDemonstrations
from sail_sb3.version import __version__

__all__ = [
    "BUFFERS_FILE",
    "CHECKPOINT_FORMAT",
    "LfOAlgorithm",
    "check_finite",
    "check_positive_int",
    "check_positive_number",
    "check_probability",
    "same_space",
]

SelfLfO = TypeVar("SelfLfO", bound="LfOAlgorithm")

#: What to write instead of the keyword arguments that code moved over from imitation's BC or
#: GAIL passes (the swap-in guide's lines); ``{cls}`` is the class the user called.
IMITATION_HABITS: dict[str, str] = {
    "rng": "pass seed=<int> (every random source is seeded from it) instead of imitation's rng=",
    "venv": 'pass the environment as env=, the second argument: {cls}("MlpPolicy", venv, ...)',
    "observation_space": (
        'the spaces are read from the environment: pass it as env= ({cls}("MlpPolicy", venv, '
        "...)) instead of observation_space= / action_space="
    ),
    "demo_batch_size": "{cls} has no discriminator batch of demonstrations (a GAIL argument)",
    "gen_algo": "{cls} trains its own policy: drop gen_algo= (a GAIL argument)",
    "reward_net": "{cls} learns no reward: drop reward_net= (a GAIL argument)",
    "allow_variable_horizon": "{cls} accepts episodes of any length: drop allow_variable_horizon=",
}
IMITATION_HABITS["action_space"] = IMITATION_HABITS["observation_space"]


class LfOAlgorithm(BaseAlgorithm):
    """Base class of the LfO family: random exploration, inverse dynamics, BC, rollouts.

    Args:
        policy: policy class or name (``"MlpPolicy"``; ``"CnnPolicy"`` for image observations).
        env: the environment: an env id, a gymnasium env or a VecEnv (``Box`` observations:
            vectors or ``uint8`` images, channel-last ones transposed by SB3's
            ``VecTransposeImage``; ``Discrete`` or bounded ``Box`` actions).
        demonstrations: the teacher's demonstrations in any form
            :func:`sail_sb3.demos.load_demonstrations` accepts. Teacher actions are never read.
            May be ``None`` for a model that only predicts; required by :meth:`learn`.
        learning_rate: learning rate of the policy (and of SAIL's generator): a constant or
            an SB3 schedule of the remaining progress (1 to 0 over ``learn``'s
            ``total_timesteps``), read at each iteration's behavioural cloning.
        idm_learning_rate: learning rate of the inverse dynamics model M.
        n_random_steps: environment steps of the uniform-random phase (Algorithm 1 line 5);
            ``None`` gives the paper's ``|A| x 5000`` (``|A|``: the number of actions of a
            ``Discrete`` space, the number of dimensions of a ``Box``).
        n_steps: environment steps per sub-environment of each rollout phase.
        batch_size: minibatch size of the policy update.
        idm_batch_size: minibatch size of the inverse-model update.
        policy_gradient_steps: policy gradient steps per iteration.
        idm_gradient_steps: inverse-model gradient steps per iteration.
        sample_labels: label teacher pairs with a draw from M's distribution (``True``, the
            paper's softmax sampling) or with its mode (``False``, argmax).
        stochastic_rollouts: roll pi out by sampling its actions (``True``) or with its mode.
        bc_loss: pi's behavioural-cloning loss: ``"nll"`` (negative log-likelihood of the
            labels) or ``"mse"`` (``Box`` only: squared error of pi's mean; its standard
            deviation is still fitted by likelihood, with the mean held fixed). ``None``: the
            action head's default, ``"nll"`` for ``Discrete`` (the paper's cross-entropy),
            ``"mse"`` for ``Box`` (measured: ``python -m benchmarks.bc_loss``).
        std_fit: ``bc_loss="mse"`` only: which of pi's weights the log-std's likelihood
            trains. ``"shared"`` (default): all of them, the layers the mean shares included;
            ``"output"``: the output layer alone (the log-std computed from pi's detached
            last hidden layer), so the mean's features see only the squared error. Where the
            teacher's actions are tiny the likelihood's gradient is the larger by orders of
            magnitude and, shared, moves the mean (InvertedPendulum: see the continuous
            guide).
        policy_obs_norm: states pi's input standardisation is fitted on: ``"teacher"`` (the
            teacher's states) or ``"teacher+random"`` (the teacher's and the random phase's:
            needed where the teacher holds the state almost still, e.g. InvertedPendulum's
            LQR teacher, whose tiny spread would blow every other state up), or ``"none"``
            (raw observations, as SB3's and imitation's MLP policies take them).
        idm_buffer_size: capacity of I^s in transitions (oldest dropped); ``None``: 1,000,000
            for vector observations, 50,000 for images (two ``uint8`` frames per transition:
            at 64x64x4 about 1.6 GB when full).
        replay_buffer_size: capacity of the student replay buffer RB in transitions; ``None``:
            100,000 for vectors, 20,000 for images.
        idm_holdout: random transitions held out of M's training to measure its accuracy.
        idm_net_arch: hidden widths of M (paper: ``[32, 32]``).
        idm_input: M's input, ``"delta"`` (``[s, s'-s]``) or ``"concat"`` (``[s, s']``).
        idm_features_dim: image observations only: width of M's CNN encoder phi (SB3's
            ``NatureCNN``), the state features SAIL's G and D work on.
        policy_averaging: weight ``a`` in ``[0, 1)`` of a running average of pi's weights
            over iterations (Polyak averaging of the iterates): after each iteration's
            behavioural cloning the policy that acts, predicts and is saved is
            ``avg <- a * avg + (1 - a) * pi``, while pi's next update starts from its own
            trained weights. ``0`` (default): no averaging, the paper's loop. It damps the
            iteration-to-iteration swings of pi that M's changing labels cause. A loaded model
            restarts the average from its saved (averaged) weights.
        policy_reset: re-initialise pi (fresh weights drawn from the seeded generators, a new
            optimiser; its input standardisation kept) before each iteration's behavioural
            cloning, so pi is cloned from scratch on the current labels, as DAgger retrains
            its policy on all its data; give ``policy_gradient_steps`` enough for a fit from
            scratch. ``False`` (default): pi continues from the previous iteration's weights
            (the paper's loop). Not with ``policy_averaging``.
        policy_selection: which iterate of pi ``learn`` leaves in the model. ``"last"``
            (default): the final one (the paper's loop). ``"energy"``: of the iterates that
            were rolled out in this ``learn`` call, the one whose rollout states are closest to
            the teacher's states in energy distance (standardised by the teacher's and I^s's
            states; :mod:`sail_sb3.common.selection`). No reward is read. The last iterate
            has no rollout of its own and is not a candidate; with no rollouts at all (BCO
            without ``alpha``) the last iterate stays. Vector observations only. Pooled
            states do not show how long an episode lasts. ``"energy_time"``: the same on
            ``(state, t)``, each state with its time step in its episode, so episodes that
            end too early score worse; states after the teacher's longest trajectory are
            left out. It ranks iterates better than ``"energy"`` on InvertedPendulum and
            LunarLanderContinuous; on the latter neither beats the last iterate (the
            continuous-control guide).
        policy_kwargs: extra arguments of the policy class.
        stats_window_size: episodes averaged in ``rollout/`` logs.
        tensorboard_log: tensorboard log directory (``None``: none).
        verbose: 0 silent, 1 training info.
        seed: seed of every random source (numpy, torch, environments, sampling).
        device: torch device (``"auto"``, ``"cpu"``, ``"cuda"``).
        **unexpected: ``_init_setup_model=False``, passed by SB3's ``load`` (networks built
            later); any other keyword is a ``TypeError`` naming the class and, for imitation's
            BC/GAIL arguments, what to write instead.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": LfOPolicy,
        "CnnPolicy": LfOCnnPolicy,
    }
    supported_action_spaces: ClassVar[tuple[type[spaces.Space], ...]] = SUPPORTED_ACTION_SPACES
    policy: LfOPolicy
    action_space: spaces.Space
    observation_space: spaces.Box

    def __init__(
        self,
        policy: str | type[LfOPolicy],
        env: GymEnv | str | None = None,
        demonstrations: Any = None,
        *,
        learning_rate: float | Schedule = 5e-4,
        idm_learning_rate: float = 5e-3,
        n_random_steps: int | None = None,
        n_steps: int = 2048,
        batch_size: int = 128,
        idm_batch_size: int = 128,
        policy_gradient_steps: int = 500,
        idm_gradient_steps: int = 500,
        sample_labels: bool = True,
        stochastic_rollouts: bool = True,
        bc_loss: str | None = None,
        std_fit: str = "shared",
        policy_obs_norm: str = "teacher",
        idm_buffer_size: int | None = None,
        replay_buffer_size: int | None = None,
        idm_holdout: int = 1000,
        idm_net_arch: Sequence[int] = (32, 32),
        idm_input: str = "delta",
        idm_features_dim: int = 128,
        policy_averaging: float = 0.0,
        policy_reset: bool = False,
        policy_selection: str = "last",
        policy_kwargs: dict[str, Any] | None = None,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        **unexpected: Any,
    ) -> None:
        # SB3's load() builds the networks after restoring the attributes (private, unlisted).
        init_setup_model = bool(unexpected.pop("_init_setup_model", True))
        if unexpected:
            raise self._unexpected_arguments(unexpected)
        if isinstance(policy, str) and policy not in self.policy_aliases:
            raise ValueError(f"unknown policy {policy!r}; known: {sorted(self.policy_aliases)}")
        if hasattr(env, "observation_space"):  # fail before SB3's own, vaguer checks
            self._check_spaces(env.observation_space, env.action_space)  # type: ignore[union-attr]
        super().__init__(
            policy=policy,
            env=env,
            learning_rate=learning_rate,
            policy_kwargs=policy_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device=device,
            support_multi_env=True,
            seed=seed,
            supported_action_spaces=self.supported_action_spaces,
        )
        if getattr(self, "observation_space", None) is not None:  # unset while load() rebuilds
            self._check_spaces(self.observation_space, self.action_space)
        self.idm_learning_rate = check_positive_number("idm_learning_rate", idm_learning_rate)
        if not callable(learning_rate):
            check_positive_number("learning_rate", learning_rate)
        if n_random_steps is not None:
            check_positive_int("n_random_steps", n_random_steps)
        self.n_random_steps = n_random_steps
        self.n_steps = check_positive_int("n_steps", n_steps)
        self.batch_size = check_positive_int("batch_size", batch_size)
        self.idm_batch_size = check_positive_int("idm_batch_size", idm_batch_size)
        self.policy_gradient_steps = check_positive_int(
            "policy_gradient_steps", policy_gradient_steps
        )
        self.idm_gradient_steps = check_positive_int("idm_gradient_steps", idm_gradient_steps)
        self.sample_labels = bool(sample_labels)
        self.stochastic_rollouts = bool(stochastic_rollouts)
        if bc_loss not in (None, "nll", "mse"):
            raise ValueError(f"bc_loss must be 'nll', 'mse' or None, got {bc_loss!r}")
        self.bc_loss = bc_loss
        if std_fit not in ("shared", "output"):
            raise ValueError(f"std_fit must be 'shared' or 'output', got {std_fit!r}")
        self.std_fit = std_fit
        if policy_obs_norm not in ("teacher", "teacher+random", "none"):
            raise ValueError(
                "policy_obs_norm must be 'teacher', 'teacher+random' or 'none', got "
                f"{policy_obs_norm!r}"
            )
        self.policy_obs_norm = policy_obs_norm
        self.idm_buffer_size = (
            None
            if idm_buffer_size is None
            else check_positive_int("idm_buffer_size", idm_buffer_size)
        )
        self.replay_buffer_size = (
            None
            if replay_buffer_size is None
            else check_positive_int("replay_buffer_size", replay_buffer_size)
        )
        if not isinstance(idm_holdout, int) or idm_holdout < 0:
            raise ValueError(f"idm_holdout must be a non-negative integer, got {idm_holdout!r}")
        self.idm_holdout = idm_holdout
        self.idm_net_arch = [check_positive_int("idm_net_arch width", w) for w in idm_net_arch]
        if idm_input not in ("delta", "concat"):
            raise ValueError(f"idm_input must be 'delta' or 'concat', got {idm_input!r}")
        self.idm_input = idm_input
        self.idm_features_dim = check_positive_int("idm_features_dim", idm_features_dim)
        self.policy_averaging = check_probability("policy_averaging", policy_averaging)
        if self.policy_averaging == 1.0:
            raise ValueError("policy_averaging must be below 1 (1 would never update pi)")
        self.policy_reset = bool(policy_reset)
        if self.policy_reset and self.policy_averaging > 0.0:
            raise ValueError(
                "policy_reset=True and policy_averaging>0 do not combine: an average of "
                "iterates cloned from different initialisations is not a policy"
            )
        if policy_selection not in POLICY_SELECTIONS:
            raise ValueError(
                f"policy_selection must be one of {POLICY_SELECTIONS}, got {policy_selection!r}"
            )
        self.policy_selection = policy_selection
        self._selector: PolicySelector | None = None
        self._rollout_states: list[np.ndarray] = []
        self._rollout_times: list[np.ndarray] = []
        self._episode_steps: np.ndarray | None = None  # per env: steps since its last reset
        self._iteration = 0
        self.demonstrations: StateDemonstrations | None = None
        if init_setup_model:
            self._setup_model()
        if demonstrations is not None:
            self.set_demonstrations(demonstrations)

    # ------------------------------------------------------------------ set-up
    @classmethod
    def _unexpected_arguments(cls, unexpected: dict[str, Any]) -> TypeError:
        """A ``TypeError`` naming the class the user called and, for arguments of imitation's
        BC and GAIL, what to write instead."""
        name = cls.__name__
        lines = [f"{name}() got unexpected keyword argument(s) {sorted(unexpected)}"]
        hints = {IMITATION_HABITS[k].format(cls=name) for k in unexpected if k in IMITATION_HABITS}
        lines += sorted(hints)
        if set(unexpected) - set(IMITATION_HABITS):
            lines.append(f"see help(sail_sb3.{name}) for its arguments")
        return TypeError("; ".join(lines))

    def train(self, *args: Any, **kwargs: Any) -> None:
        """Not a method of this API: ``learn(total_timesteps)`` trains, as in SB3.

        Raises:
            TypeError: always, saying what to call instead (imitation's BC and GAIL train with
                ``train(n_epochs=...)`` / ``train(total_timesteps=...)``).
        """
        raise TypeError(
            f"{type(self).__name__} trains with learn(total_timesteps), as SB3's algorithms do, "
            "not imitation's train(): total_timesteps counts environment steps, the random "
            "phase included"
        )

    @staticmethod
    def _check_spaces(observation_space: spaces.Space, action_space: spaces.Space) -> None:
        check_action_space(action_space)
        if not isinstance(observation_space, spaces.Box):
            raise TypeError(
                f"observation space {observation_space} is not supported: this algorithm needs "
                "a Box observation space"
            )

    @property
    def obs_dim(self) -> int:
        """Flattened observation size."""
        return int(np.prod(self.observation_space.shape))

    @property
    def image_observations(self) -> bool:
        """Whether observations are images (``uint8`` frames, stored as ``uint8``)."""
        return is_image_space(self.observation_space, check_channels=False)

    @property
    def state_dim(self) -> int:
        """Width of the states the forward model and discriminator see: the flattened
        observation for vectors, M's encoder features for images."""
        return int(self.idm.features_dim)

    @property
    def _obs_dtype(self) -> type[np.generic]:
        """dtype observations are stored in (buffers, trajectories): the image's ``uint8``, or
        ``float32`` for vectors."""
        return np.uint8 if self.image_observations else np.float32

    @property
    def action_head(self) -> ActionHead:
        """pi's view of the action space (distribution, units, exploration)."""
        return self.policy.action_head

    def _n_random(self) -> int:
        """Length of the random phase: ``n_random_steps`` or the paper's ``|A| x 5000``."""
        return self.n_random_steps or self.action_head.size * 5000

    def _setup_model(self) -> None:
        self._setup_lr_schedule()
        self.set_random_seed(self.seed)
        seed = (
            self.seed
            if isinstance(self.seed, int)
            else int(
                np.random.SeedSequence().entropy % 2**31  # type: ignore[operator]
            )
        )
        self._np_rng = np.random.default_rng(seed)
        self._th_gen = th.Generator(device=self.device).manual_seed(seed)
        self.policy = self.policy_class(  # type: ignore[assignment]
            self.observation_space, self.action_space, self.lr_schedule, **self.policy_kwargs
        ).to(self.device)
        self.bc_loss = self.action_head.check_bc_loss(self.bc_loss)
        if self.std_fit == "output" and self.bc_loss != "mse":
            raise ValueError(
                f"std_fit='output' applies to bc_loss='mse' (the mean fitted by squared error, "
                f"the log-std by likelihood), got bc_loss={self.bc_loss!r}"
            )
        if self.policy_selection != "last" and self.image_observations:
            raise ValueError(
                f"policy_selection={self.policy_selection!r} compares state vectors; it does "
                "not take image observations (use policy_selection='last')"
            )
        # M's own head: an unsquashed distribution over the same space.
        self.idm_head = make_action_head(self.action_space)
        encoder = (
            NatureCNN(self.observation_space, features_dim=self.idm_features_dim)
            if self.image_observations
            else None
        )
        self.idm = InverseDynamicsModel(
            self.obs_dim,
            self.idm_head.param_dim,
            net_arch=self.idm_net_arch,
            input_mode=self.idm_input,
            encoder=encoder,
        ).to(self.device)
        self.idm_optimizer = th.optim.Adam(self.idm.parameters(), lr=self.idm_learning_rate)
        act_shape, act_dtype = self.action_head.storage
        image = self.image_observations
        self.idm_buffer = TransitionBuffer(
            self.idm_buffer_size or (50_000 if image else 1_000_000),
            self.observation_space.shape,
            act_shape,
            act_dtype,
            obs_dtype=self._obs_dtype,
        )
        self.replay_buffer = TrajectoryBuffer(
            self.replay_buffer_size or (20_000 if image else 100_000)
        )
        self._idm_holdout_data: tuple[th.Tensor, th.Tensor, th.Tensor] | None = None
        # policy_averaging: pi's own trained weights and their running average
        self._policy_trained: list[th.Tensor] | None = None
        self._policy_average: list[th.Tensor] | None = None
        self._open: list[tuple[list[np.ndarray], list[np.ndarray], float]] = []

    def _excluded_save_params(self) -> list[str]:
        # Nothing numpy-pickled is saved, so a zip loads under numpy 1 and 2 alike.
        return [
            *super()._excluded_save_params(),
            "demonstrations",
            "idm_buffer",
            "replay_buffer",
            "_idm_holdout_data",
            "_policy_trained",
            "_policy_average",
            "_selector",
            "_rollout_states",
            "_rollout_times",
            "_episode_steps",
            "_open",
            "_np_rng",
            "_th_gen",
            "idm_head",
            "_teacher",
            "_teacher_feature_cache",
            "_last_obs",
            "_last_episode_starts",
            "_last_original_obs",
        ]

    def save(
        self,
        path: Any,
        exclude: Any = None,
        include: Any = None,
        *,
        include_buffers: bool = False,
    ) -> None:
        """Save to SB3's zip, atomically: a crash mid-save leaves the previous file intact.

        Args:
            path: file path (``.zip`` is added when it has no suffix) or a file-like object.
            exclude: extra attribute names not to save.
            include: attribute names to save although excluded by default.
            include_buffers: also store I^s, its held-out part and the replay buffer RB (as
                plain arrays, :data:`BUFFERS_FILE` inside the zip), so that
                ``learn(reset_num_timesteps=False)`` after :meth:`load` continues with them.
        """
        self.algorithm = type(self).__name__  # checked by load()
        self.checkpoint_format = CHECKPOINT_FORMAT  # checked by load()
        self.saved_with = {"sail_sb3": __version__}
        # The spaces are also stored as plain values, see checkpoints.plain_objects.
        self.spaces = {
            "observation_space": space_to_dict(self.observation_space),
            "action_space": space_to_dict(self.action_space),
        }
        if not isinstance(path, (str, os.PathLike)):
            super().save(path, exclude=exclude, include=include)
            return
        final = Path(path)
        if final.suffix == "":
            final = final.with_suffix(".zip")
        tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
        try:
            super().save(tmp, exclude=exclude, include=include)
            if include_buffers:
                with zipfile.ZipFile(tmp, "a") as archive, archive.open(BUFFERS_FILE, "w") as f:
                    np.savez(f, **self._buffer_arrays())  # type: ignore[arg-type]
            os.replace(tmp, final)
        finally:
            if tmp.exists():
                tmp.unlink()

    def _buffer_arrays(self) -> dict[str, np.ndarray]:
        arrays = {**self.idm_buffer.state("idm_"), **self.replay_buffer.state("rb_")}
        if self._idm_holdout_data is not None:
            for name, t in zip(("obs", "acts", "next_obs"), self._idm_holdout_data, strict=True):
                arrays[f"holdout_{name}"] = t.cpu().numpy()
        return arrays

    def _restore_buffers(self, arrays: dict[str, np.ndarray]) -> None:
        self.idm_buffer.restore(arrays, "idm_")
        self.replay_buffer.restore(arrays, "rb_")
        if "holdout_obs" in arrays:
            self._idm_holdout_data = (
                th.as_tensor(arrays["holdout_obs"], device=self.device),
                th.as_tensor(arrays["holdout_acts"], device=self.device),
                th.as_tensor(arrays["holdout_next_obs"], device=self.device),
            )

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "policy.optimizer", "idm", "idm_optimizer"], []

    def set_demonstrations(self, demonstrations: Any) -> None:
        """Validate ``demonstrations`` against the observation space and use them for training.

        The policy's input standardisation is fitted on the teacher's states the first time
        demonstrations are set (a loaded model keeps its own). Image demonstrations may come
        channel-last, as rendered (the env's layout before SB3's ``VecTransposeImage``): they
        are transposed the way the env's observations are. Videos (a file, or a directory of
        one file per episode) become observations with the env's own
        :class:`~sail_sb3.envs.pixels.FrameProcessing` when it is a pixel env (resize,
        grayscale, frame stack), so they match its frames.
        """
        frames = env_frame_processing(self.env) if is_video_source(demonstrations) else None
        demos = load_for_space(demonstrations, self.observation_space, frames=frames)
        self.demonstrations = demos
        obs, next_obs = demos.transitions()
        # float32 vectors (MuJoCo: float64), uint8 images
        self._teacher = (self._states(obs), self._states(next_obs))
        self._teacher_feature_cache: tuple[th.Tensor, th.Tensor] | None = None
        if not self.policy.input_normalizer_fitted:
            if self.policy_obs_norm == "none":
                self.policy.disable_input_normalizer()
            else:
                self.policy.fit_input_normalizer(self._teacher[0])
        self._on_demonstrations_set()

    def _on_demonstrations_set(self) -> None:
        """Hook: called after new demonstrations are validated."""

    @contextlib.contextmanager
    def _seeded_torch_rng(self) -> Iterator[None]:
        """Torch's global RNG (which dropout draws from) seeded from the model's generator.

        The caller's global state is restored afterwards: runs depend on the model's seed only,
        and do not disturb the user's own random streams.
        """
        seed = int(th.randint(0, 2**62, (1,), generator=self._th_gen))
        devices = [] if self.device.type == "cpu" else [self.device]
        with th.random.fork_rng(devices=devices):
            th.manual_seed(seed)
            yield

    def set_env(self, env: GymEnv, force_reset: bool = True) -> None:
        """Set a new environment (spaces must match) and forget open rollout episodes."""
        if same_space(self.observation_space, env.observation_space):
            self.observation_space = env.observation_space  # type: ignore[assignment]
        super().set_env(env, force_reset=force_reset)
        self._open = []
        self._episode_steps = None

    # ----------------------------------------------------------- algorithm hooks
    def _policy_aux_loss(
        self, obs: th.Tensor, next_obs: th.Tensor, params: th.Tensor, idx: th.Tensor
    ) -> tuple[th.Tensor | None, dict[str, float]]:
        """Hook: extra loss of the policy update on a teacher minibatch (none by default);
        ``params``: pi's action-distribution parameters on ``obs``; ``idx``: the minibatch's
        rows of the teacher pairs (e.g. to index :meth:`_teacher_features`)."""
        return None, {}

    def _after_rollouts(self, trajectories: list[StudentTrajectory]) -> dict[str, float]:
        """Hook: called with the episodes completed by the last rollout phase."""
        return {}

    def _select_transitions(self, trajectories: list[StudentTrajectory]) -> list[np.ndarray]:
        """Hook: boolean mask per trajectory of the transitions appended to I^s (all)."""
        return [np.ones(len(t), dtype=bool) for t in trajectories]

    def _wants_rollouts(self) -> bool:
        """Hook: whether the loop rolls pi out after training (BCO(0) does not)."""
        return True

    def _policy_optimizers(self) -> list[th.optim.Optimizer]:
        """Optimizers stepped by the policy update (subclasses add their generator's)."""
        return [self.policy.optimizer]

    # ---------------------------------------------------------------- the loop
    def _states(self, x: np.ndarray) -> th.Tensor:
        """A batch of observations as the models' input: flattened ``float32`` vectors, or
        ``uint8`` images in their shape (scaled to ``[0, 1]`` by the models themselves)."""
        if self.image_observations:
            return th.as_tensor(np.asarray(x, dtype=np.uint8), device=self.device)
        return th.as_tensor(x, dtype=th.float32, device=self.device).reshape(len(x), -1)

    def _features(self, states: th.Tensor) -> th.Tensor:
        """States as the forward model and discriminator see them (no gradient into M):
        the vector itself, or M's encoder features phi(s) of an image."""
        if not self.image_observations:
            return states
        with th.no_grad():
            return self.idm.encode(states)

    def _teacher_features(self) -> tuple[th.Tensor, th.Tensor]:
        """:meth:`_features` of every teacher pair ``(s_t, s_t+1)``; for images computed once
        per fit of M (M, hence phi, is fixed between two fits) instead of per minibatch."""
        if not self.image_observations:
            return self._teacher
        if self._teacher_feature_cache is None:
            self._teacher_feature_cache = tuple(  # type: ignore[assignment]
                th.cat([self._features(chunk) for chunk in x.split(1024)]) for x in self._teacher
            )
        assert self._teacher_feature_cache is not None
        return self._teacher_feature_cache

    def _collect_random(self, callback: BaseCallback, n_steps: int) -> bool:
        """Algorithm 1, line 5: I^s <- transitions of a uniform-random policy."""
        assert self.env is not None and self._last_obs is not None
        n_envs = self.env.num_envs
        collected: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        for _ in range(-(-n_steps // n_envs)):
            acts = self.action_head.sample_uniform(self._np_rng, n_envs)
            new_obs, _, dones, infos = self.env.step(acts)
            self.num_timesteps += n_envs
            self._count_episode_steps(dones)
            next_obs = self._true_next_obs(np.asarray(new_obs), dones, infos)
            collected.append((np.asarray(self._last_obs), acts, next_obs))
            self._last_obs = np.asarray(new_obs)
            callback.update_locals(locals())
            if not callback.on_step():
                return False
        obs, acts, next_obs = (np.concatenate(x) for x in zip(*collected, strict=False))
        obs, next_obs = obs.astype(self._obs_dtype), next_obs.astype(self._obs_dtype)
        if not self.image_observations:
            self.idm.fit_normalizers(obs.reshape(len(obs), -1), next_obs.reshape(len(obs), -1))
        self._on_random_data(obs, acts, next_obs)
        if self.policy_obs_norm == "teacher+random" and self.demonstrations is not None:
            teacher_obs = self._teacher[0].cpu().numpy()
            self.policy.fit_input_normalizer(
                np.concatenate([teacher_obs, obs.reshape(len(obs), -1)])
            )
        # Hold out some random transitions to measure M's accuracy on data it never fits.
        n_hold = min(self.idm_holdout, len(obs) // 10)
        perm = self._np_rng.permutation(len(obs))
        hold, train = perm[:n_hold], perm[n_hold:]
        if n_hold:
            self._idm_holdout_data = (
                self._states(obs[hold]),
                th.as_tensor(acts[hold], device=self.device),  # env units
                self._states(next_obs[hold]),
            )
        self.idm_buffer.add(obs[train], acts[train], next_obs[train])
        self._open = [([o], [], 0.0) for o in np.asarray(self._last_obs)]
        return True

    def _on_random_data(self, obs: np.ndarray, acts: np.ndarray, next_obs: np.ndarray) -> None:
        """Hook: called once with the random-phase transitions (e.g. to fit normalisers)."""

    @staticmethod
    def _true_next_obs(new_obs: np.ndarray, dones: np.ndarray, infos: list[dict]) -> np.ndarray:
        next_obs = np.array(new_obs, copy=True)
        for i, done in enumerate(dones):
            if done:
                next_obs[i] = infos[i]["terminal_observation"]
        return next_obs

    def _fit_idm(self) -> dict[str, float]:
        """Algorithm 1, line 7: improve M by supervised learning on I^s."""
        self._teacher_feature_cache = None  # phi changes with M
        self.idm.train()
        losses = []
        for _ in range(self.idm_gradient_steps):
            obs, acts, next_obs = self.idm_buffer.sample(self.idm_batch_size, self._np_rng)
            params = self.idm(self._states(obs), self._states(next_obs))
            # before SB3's distribution refuses NaN parameters with a vaguer error
            check_finite("M", self._iteration, idm_output=params.detach().sum())
            target = self.idm_head.to_internal(acts, self.device)
            loss = -self.idm_head.log_prob(params, target).mean()
            self.idm_optimizer.zero_grad()
            loss.backward()
            self.idm_optimizer.step()
            losses.append(loss.item())
        check_finite("M", self._iteration, idm_loss=float(np.mean(losses)))
        self.idm.eval()
        stats = {"idm_loss": float(np.mean(losses))}
        if self._idm_holdout_data is not None:
            h_obs, h_acts, h_next = self._idm_holdout_data
            with th.no_grad():
                pred = self.idm_head.mode(self.idm(h_obs, h_next))
            name, value = self.idm_head.agreement(
                pred, self.idm_head.to_internal(h_acts, self.device)
            )
            stats[f"idm_{name}"] = value
        return stats

    @th.no_grad()
    def _label_teacher(self) -> th.Tensor:
        """Algorithm 1, line 8: predict the teacher's actions with M (a draw, or the mode).

        Labels are internal actions (see :mod:`sail_sb3.common.actions`), inside the space.
        """
        obs, next_obs = self._teacher
        params = self.idm(obs, next_obs)
        if self.sample_labels:
            return self.idm_head.clip(self.idm_head.sample(params, self._th_gen))
        return self.idm_head.mode(params)

    def _behavioural_cloning(self, labels: th.Tensor) -> dict[str, float]:
        """Algorithm 1, line 9: improve pi (and a subclass's generator) on the labels."""
        obs, next_obs = self._teacher
        self._restore_trained_policy()
        if self.policy_reset:
            cuda = [self.device.index or 0] if self.device.type == "cuda" else []
            with th.random.fork_rng(devices=cuda):  # seeded by the run's own generator
                th.manual_seed(int(self._np_rng.integers(2**31)))
                self.policy.reset_parameters()
        self.policy.set_training_mode(True)
        self._update_learning_rate(self._policy_optimizers())
        bc_losses: list[float] = []
        aux_stats: dict[str, list[float]] = {}
        for _ in range(self.policy_gradient_steps):
            idx = th.as_tensor(
                self._np_rng.integers(len(obs), size=self.batch_size), device=self.device
            )
            if self.std_fit == "output":
                params, output_only = self.policy.action_params_and_output_only(obs[idx])
            else:
                params = output_only = self.policy.action_params(obs[idx])
            check_finite("pi", self._iteration, policy_output=params.detach().sum())
            loss = self._bc_loss(params, labels[idx], spread_params=output_only)
            bc_losses.append(loss.item())
            aux, stats = self._policy_aux_loss(obs[idx], next_obs[idx], params, idx)
            if aux is not None:
                loss = loss + aux
            for key, value in stats.items():
                aux_stats.setdefault(key, []).append(value)
            for opt in self._policy_optimizers():
                opt.zero_grad()
            loss.backward()
            for opt in self._policy_optimizers():
                opt.step()
        self.policy.set_training_mode(False)
        out = {"policy_loss": float(np.mean(bc_losses))}
        out.update({k: float(np.mean(v)) for k, v in aux_stats.items()})
        check_finite("pi", self._iteration, policy_loss=out["policy_loss"])
        with th.no_grad():
            name, value = self.action_head.agreement(
                self.action_head.mode(self.policy.action_params(obs)), labels
            )
        out[f"policy_label_{'agreement' if name == 'accuracy' else name}"] = value
        self._average_policy()
        return out

    @th.no_grad()
    def _restore_trained_policy(self) -> None:
        """policy_averaging: pi's update continues from its own weights, not the average."""
        if self.policy_averaging == 0.0:
            return
        if self._policy_trained is not None:
            for p, trained in zip(self.policy.parameters(), self._policy_trained, strict=True):
                p.copy_(trained)
        elif self._iteration > 1:  # a loaded model: its saved weights are the average so far
            self._policy_average = [p.detach().clone() for p in self.policy.parameters()]

    @th.no_grad()
    def _average_policy(self) -> None:
        """policy_averaging: keep pi's trained weights, put their running average in pi."""
        if self.policy_averaging == 0.0:
            return
        params = list(self.policy.parameters())
        self._policy_trained = [p.detach().clone() for p in params]
        if self._policy_average is None:  # the first iterate
            self._policy_average = [p.detach().clone() for p in params]
            return
        a = self.policy_averaging
        for p, avg in zip(params, self._policy_average, strict=True):
            avg.mul_(a).add_(p.detach(), alpha=1.0 - a)
            p.copy_(avg)

    def _bc_loss(
        self, params: th.Tensor, labels: th.Tensor, spread_params: th.Tensor | None = None
    ) -> th.Tensor:
        """pi's BC loss on internal labels: NLL, or (Box) MSE of the mean + NLL of the std.

        ``spread_params``: where the MSE loss reads the log-std from (``std_fit="output"``:
        the output layer alone); ``None``: ``params``.
        """
        head = self.action_head
        if self.bc_loss == "nll":
            return -head.log_prob(params, labels).mean()
        held = head.hold_mean(params if spread_params is None else spread_params)
        return head.mean_loss(params, labels) - head.log_prob(held, labels).mean()

    def _act(self, obs: np.ndarray) -> np.ndarray:
        """Rollout actions of pi, in env units (sampled or the mode)."""
        with th.no_grad():
            params = self.policy.action_params(self._states(obs))
            if self.stochastic_rollouts:
                acts = self.action_head.sample(params, self._th_gen)
            else:
                acts = self.action_head.mode(params)
            return self.action_head.to_env(acts).cpu().numpy()

    def _collect_rollouts(
        self, callback: BaseCallback, n_steps: int
    ) -> tuple[bool, list[StudentTrajectory]]:
        """Algorithm 1, lines 10-11: roll pi out; return the episodes completed meanwhile."""
        assert self.env is not None and self._last_obs is not None
        done_trajs: list[StudentTrajectory] = []
        callback.on_rollout_start()
        for _ in range(n_steps):
            if self._selector is not None:  # the states pi acts in, for policy_selection
                self._rollout_states.append(np.array(self._last_obs, copy=True))
                assert self._episode_steps is not None  # each state's time step in its episode
                self._rollout_times.append(self._episode_steps.copy())
            acts = self._act(np.asarray(self._last_obs))
            step_obs, rewards, dones, infos = self.env.step(acts)
            new_obs = np.asarray(step_obs)
            self.num_timesteps += self.env.num_envs
            self._count_episode_steps(dones)
            self._update_info_buffer(infos, dones)
            next_obs = self._true_next_obs(new_obs, dones, infos)
            for i in range(self.env.num_envs):
                obs_list, act_list, ret = self._open[i]
                obs_list.append(next_obs[i])
                act_list.append(acts[i])
                ret += float(rewards[i])
                if dones[i]:
                    done_trajs.append(
                        StudentTrajectory(
                            obs=np.asarray(obs_list, dtype=self._obs_dtype),
                            acts=self._stack_actions(act_list),
                            episode_return=ret,
                            terminated=not infos[i].get("TimeLimit.truncated", False),
                        )
                    )
                    self._open[i] = ([new_obs[i]], [], 0.0)
                else:
                    self._open[i] = (obs_list, act_list, ret)
            self._last_obs = new_obs
            callback.update_locals(locals())
            if not callback.on_step():
                callback.on_rollout_end()
                return False, done_trajs
        callback.on_rollout_end()
        return True, done_trajs

    def _count_episode_steps(self, dones: np.ndarray) -> None:
        """Advance each env's step count in its episode (0 again where one ended)."""
        assert self._episode_steps is not None
        self._episode_steps += 1
        self._episode_steps[np.asarray(dones, dtype=bool)] = 0

    def _stack_actions(self, actions: list[np.ndarray]) -> np.ndarray:
        shape, dtype = self.action_head.storage
        return np.asarray(actions, dtype=dtype).reshape(len(actions), *shape)

    def _append_to_idm_data(self, trajectories: list[StudentTrajectory]) -> int:
        """Algorithm 1, line 12: append the selected student transitions to I^s."""
        masks = self._select_transitions(trajectories)
        n = 0
        for traj, mask in zip(trajectories, masks, strict=False):
            if mask.any():
                self.idm_buffer.add(traj.obs[:-1][mask], traj.acts[mask], traj.obs[1:][mask])
                n += int(mask.sum())
        return n

    def _check_ready(self) -> None:
        if self.demonstrations is None:
            raise ValueError(
                "no demonstrations: pass demonstrations= to the constructor, to load(), or "
                "call set_demonstrations() before learn()"
            )
        if self.env is None:
            raise ValueError("no environment: pass env= to load() or call set_env() first")

    def learn(
        self: SelfLfO,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "run",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfLfO:
        """Train for ``total_timesteps`` environment steps (random phase and rollouts).

        Args:
            total_timesteps: environment steps to take, the random phase included.
            callback: SB3 callback(s); called at every environment step.
            log_interval: log every this many iterations.
            tb_log_name: name of the tensorboard run.
            reset_num_timesteps: start counting from zero (``False`` continues).
            progress_bar: show a progress bar (needs ``tqdm`` and ``rich``).

        Returns:
            The trained model.
        """
        check_positive_int("total_timesteps", total_timesteps)
        check_positive_int("log_interval", log_interval)
        self._check_ready()
        total_timesteps, callback = self._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )
        if reset_num_timesteps or not self._open:
            self._open = []
        assert self.env is not None
        if reset_num_timesteps or self._episode_steps is None:  # SB3 has just reset the env
            self._episode_steps = np.zeros(self.env.num_envs, dtype=np.int64)
        callback.on_training_start(locals(), globals())
        keep_going = True
        if len(self.idm_buffer) == 0:
            n_random = self._n_random()
            remaining = total_timesteps - self.num_timesteps
            if remaining < n_random:
                raise ValueError(
                    f"total_timesteps leaves {remaining} environment steps, fewer than the "
                    f"random phase needs (n_random_steps={n_random})"
                )
            keep_going = self._collect_random(callback, n_random)
        if not self._open:
            self._open = [([o], [], 0.0) for o in np.asarray(self._last_obs)]
        if self.policy_selection != "last":
            n_ref = min(len(self.idm_buffer), 10_000)
            self._selector = PolicySelector(
                self._teacher[0].cpu().numpy(),
                self.idm_buffer.obs[:n_ref],
                teacher_times=self._teacher_times()
                if self.policy_selection == "energy_time"
                else None,
            )
        while keep_going:
            self._iteration += 1
            # SB3's schedules (learning_rate=LinearSchedule(...), rl-zoo3's lin_<value>) read it
            self._update_current_progress_remaining(self.num_timesteps, self._total_timesteps)
            stats = self._fit_idm()  # line 7
            labels = self._label_teacher()  # line 8
            stats.update(self._behavioural_cloning(labels))  # line 9
            remaining = total_timesteps - self.num_timesteps
            if remaining > 0 and self._wants_rollouts():
                n_steps = min(self.n_steps, -(-remaining // self.env.num_envs))
                self._rollout_states, self._rollout_times = [], []
                keep_going, trajectories = self._collect_rollouts(callback, n_steps)  # 10-11
                if self._selector is not None and self._rollout_states:
                    stats["selection_score"] = self._selector.offer(
                        self.policy,
                        self._iteration,
                        np.concatenate(self._rollout_states),
                        np.concatenate(self._rollout_times),
                    )
                for traj in trajectories:
                    self.replay_buffer.add(traj)
                stats.update(self._after_rollouts(trajectories))
                stats["appended_transitions"] = self._append_to_idm_data(trajectories)  # 12
                stats["completed_episodes"] = len(trajectories)
            else:
                keep_going = False
            if self._iteration % log_interval == 0 or not keep_going:
                self._log(stats)
        self._select_policy()
        callback.on_training_end()
        return self

    def _teacher_times(self) -> np.ndarray:
        """Each teacher state's time step in its trajectory, row for row with its pairs."""
        assert self.demonstrations is not None
        return np.concatenate([np.arange(len(o) - 1) for o in self.demonstrations.observations])

    def _select_policy(self) -> None:
        """policy_selection: leave the chosen iterate in the model (and say which it was)."""
        selector, self._selector = self._selector, None
        self._rollout_states, self._rollout_times = [], []
        if selector is None or not selector.restore(self.policy):
            return
        self.last_train_stats = {
            **getattr(self, "last_train_stats", {}),
            "selected_iteration": float(selector.best_iteration or 0),
            "selected_score": selector.best_score,
        }
        if self.verbose >= 1:
            print(
                f"policy_selection: iteration {selector.best_iteration} of {self._iteration} "
                f"(energy distance {selector.best_score:.4f})"
            )

    def _log(self, stats: dict[str, float]) -> None:
        self.last_train_stats = {**getattr(self, "last_train_stats", {}), **stats}
        elapsed = max((time.time_ns() - self.start_time) / 1e9, sys.float_info.epsilon)
        self.logger.record("time/iterations", self._iteration, exclude="tensorboard")
        self.logger.record(
            "time/fps", int((self.num_timesteps - self._num_timesteps_at_start) / elapsed)
        )
        self.logger.record("time/time_elapsed", int(elapsed), exclude="tensorboard")
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        if self.ep_info_buffer is not None and len(self.ep_info_buffer) > 0:
            self.logger.record(
                "rollout/ep_rew_mean", safe_mean([ep["r"] for ep in self.ep_info_buffer])
            )
            self.logger.record(
                "rollout/ep_len_mean", safe_mean([ep["l"] for ep in self.ep_info_buffer])
            )
        self.logger.record("train/idm_buffer_size", len(self.idm_buffer))
        for key, value in stats.items():
            self.logger.record(f"train/{key}", value)
        self.logger.dump(step=self.num_timesteps)

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfLfO],
        path: Any,
        env: GymEnv | str | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        demonstrations: Any = None,
        **kwargs: Any,
    ) -> SelfLfO:
        """Load a saved model; pass ``env`` and ``demonstrations`` to continue training.

        Args:
            path: path of the saved zip.
            env: environment (or env id) to continue training on (spaces must match the saved
                ones).
            device: torch device.
            custom_objects: SB3's replacements for saved objects.
            print_system_info: print the saving and the current system's versions.
            force_reset: reset the environment before the next ``learn``.
            demonstrations: demonstrations to continue training with.
            **kwargs: attributes to override on the loaded model.
        """
        check_model_zip(path)
        data = saved_data(path)
        saved_algo = data.get("algorithm")
        if saved_algo is not None and saved_algo != cls.__name__:
            raise ValueError(
                f"{os.fspath(path)!r} holds a {saved_algo} model, not {cls.__name__}: load it "
                f"with sail_sb3.{saved_algo.upper()}.load"
            )
        check_checkpoint_format(path, data)
        if isinstance(env, str):  # like the constructor (SB3's load wants an env object)
            env = maybe_make_env(env, 0)
        plain = plain_objects(data)
        if env is not None and same_space(plain.get("observation_space"), env.observation_space):
            plain["observation_space"] = env.observation_space  # bounds spelled another way
        custom_objects = {**plain, **(custom_objects or {})}
        model = super().load(
            path,
            env=env,
            device=device,
            custom_objects=custom_objects,
            print_system_info=print_system_info,
            force_reset=force_reset,
            **kwargs,
        )
        buffers = read_buffers(path)
        if buffers is not None:
            model._restore_buffers(buffers)
        if demonstrations is not None:
            model.set_demonstrations(demonstrations)
        return model
