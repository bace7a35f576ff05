"""SAIL: Self-Supervised Adversarial Imitation Learning (Monteiro, Gavenski, Meneguzzi, Barros).

SAIL is the LfO loop of :mod:`sail_sb3.common.lfo` (inverse dynamics M, label sampling,
behavioural cloning, rollouts) plus two models:

* a generator G(s_t, a) -> s_t+1, trained with MSE on the teacher's next states while fed pi's
  action, so its loss back-propagates into pi (paper Eq. 2, Algorithm 1 line 9);
* a sequence discriminator D (LSTM) that tells teacher state sequences from G's one-step
  reconstructions of the student's; its adversarial loss (paper Eq. 1) flows through G into
  pi, and it decides which student transitions are appended to I^s (Algorithm 1 line 12).

Where this implementation departs from the paper's text (always with a switch):

* G is also fitted on the agent's own transitions I^s with the actions actually taken
  (``generator_on_interactions``). A teacher's next state is a function of its current state
  alone, so a G trained only on ``(s_t, pi(s_t)) -> s_t+1`` can ignore its action input and pass
  no useful gradient to pi; anchoring it on real actions makes it the forward dynamics model
  the paper describes.
* For ``Discrete`` actions pi's action reaches G as a straight-through one-hot
  (``generator_action="straight_through"``: forward pass one-hot of pi's greedy action,
  backward pass through softmax(pi)), so G always sees the kind of input it was fitted on;
  ``"soft"`` feeds softmax(pi) itself. For ``Box`` actions G takes pi's action itself, in
  ``[-1, 1]`` units: its mean (``"mean"``) or a reparameterised draw (``"sample"``), so the G
  and adversarial gradients reach pi exactly.
* The adversarial loss uses the non-saturating form ``-log D(G(...))`` of Eq. 1's
  ``log(1 - D(G(...)))`` (same fixed point, usable gradients early on).

Redesigns for the ablation, each behind a switch whose default is the paper's behaviour:
``filter_weighting="soft"`` (line 12 as sampling weights instead of a hard cut),
``discriminator_input="real"`` (D judges the student's real windows; G's reconstructions only
carry the gradient into pi) and ``imagination_horizon=k`` (MGAIL-style k-step rollouts of G
under pi in the adversarial loss). ``diagnostics=True`` measures each part
(:mod:`sail_sb3.sail.diagnostics`); ``preset="paper"`` pins the paper's configuration.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, Concatenate, ParamSpec, TypeVar

import numpy as np
import torch as th
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from torch.nn import functional as F

from sail_sb3.common.buffers import StudentTrajectory
from sail_sb3.common.lfo import LfOAlgorithm
from sail_sb3.common.networks import ForwardModel, SequenceDiscriminator
from sail_sb3.common.policies import LfOPolicy
from sail_sb3.common.validation import (
    check_finite,
    check_positive_int,
    check_positive_number,
    check_probability,
)
from sail_sb3.sail import diagnostics as diag

SelfSAIL = TypeVar("SelfSAIL", bound="SAIL")
_P = ParamSpec("_P")

#: Values of ``filter_weighting`` (first: the default, the paper's line 12).
FILTER_WEIGHTINGS = ("hard", "soft")
#: Values of ``discriminator_input`` (first: the default, the paper's Eq. 1 and line 12).
DISCRIMINATOR_INPUTS = ("generated", "real")

#: Named configurations of ``SAIL(preset=...)``: the arguments each sets (explicit keyword
#: arguments win). ``"paper"``: the paper's Algorithm 1 and hyper-parameters as this
#: implementation reads them (they are today's defaults; the paper gives no weight for the
#: adversarial term: ``adversarial_coef=0.1`` is this implementation's).
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "learning_rate": 5e-4,
        "idm_learning_rate": 5e-3,
        "batch_size": 128,
        "idm_batch_size": 128,
        "sample_labels": True,
        "generator_loss": True,
        "adversarial_loss": True,
        "discriminator_filter": True,
        "filter_threshold": 0.5,
        "filter_weighting": "hard",
        "discriminator_input": "generated",
        "imagination_horizon": 1,
        "generator_coef": 1.0,
        "adversarial_coef": 0.1,
        "disc_hidden_size": 32,
        "disc_layers": 2,
        "disc_dropout": 0.5,
        "disc_batch_size": 8,
    },
    # The iterated inverse-model cloning alone (IUPE without a goal filter): G's loss, the
    # adversarial loss and D's filter off. It measured as good as the paper's configuration
    # or better on the four discrete envs (benchmarks/results/ablation.md, 10 seeds) and on
    # MiniGrid-Empty (report-images-variants.md, 5 seeds).
    "loop-only": {
        "generator_loss": False,
        "adversarial_loss": False,
        "discriminator_filter": False,
    },
}


def _check_choice(name: str, value: Any, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise a ``ValueError`` naming it."""
    if not isinstance(value, str) or value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
    return value


def _records_explicit_arguments(
    init: Callable[Concatenate[Any, _P], None],
) -> Callable[Concatenate[Any, _P], None]:
    """Let ``__init__`` know which keyword arguments the caller passed (a preset sets only
    the others)."""

    @functools.wraps(init)
    def wrapper(self: Any, *args: _P.args, **kwargs: _P.kwargs) -> None:
        self._explicit_arguments = frozenset(kwargs)
        init(self, *args, **kwargs)

    return wrapper


def pad_windows(windows: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Stack variable-length state windows into a zero-padded (B, L, *state_shape) array and
    lengths (``float32`` for vector states, ``uint8`` kept for image frames)."""
    lengths = np.array([len(w) for w in windows], dtype=np.int64)
    dtype = np.uint8 if windows[0].dtype == np.uint8 else np.float32
    out = np.zeros((len(windows), int(lengths.max()), *windows[0].shape[1:]), dtype=dtype)
    for i, w in enumerate(windows):
        out[i, : len(w)] = w
    return out, lengths


class SAIL(LfOAlgorithm):
    """Self-Supervised Adversarial Imitation Learning from state-only demonstrations.

    Args:
        policy: policy class or name (``"MlpPolicy"``).
        env: env id, gymnasium env or VecEnv (``Box`` observations, ``Discrete`` or bounded
            ``Box`` actions).
        demonstrations: teacher demonstrations in any form
            :func:`sail_sb3.demos.load_demonstrations` accepts (teacher actions are never read);
            ``None`` for a model that only predicts.
        learning_rate: learning rate of pi, G and D (paper: 5e-4).
        idm_learning_rate: learning rate of M (paper: 5e-3).
        generator_loss: back-propagate G's loss into pi (Eq. 2 into pi); ``False`` still trains
            G, without gradient into pi.
        adversarial_loss: back-propagate D's adversarial loss (Eq. 1) through G into pi.
        discriminator_filter: append to I^s only the student transitions whose sequence D
            judges "teacher" (line 12); ``False`` appends every student transition.
        filter_threshold: D's teacher probability at or above which a window is appended.
        generator_coef: weight of G's loss in pi's update.
        adversarial_coef: weight of the adversarial loss in pi's update.
        generator_action: how pi's action enters G: ``"straight_through"`` or ``"soft"`` for
            ``Discrete`` actions, ``"mean"`` or ``"sample"`` for ``Box``; ``None``: the first
            of these (``"straight_through"``, ``"mean"``).
        generator_on_interactions: also fit G on I^s with the actions actually taken.
        generator_net_arch: G's hidden widths (``None``: the paper's two of ``2(|s|+1)``).
        disc_hidden_size: D's LSTM width (paper: 32).
        disc_layers: D's LSTM layers (paper: 2).
        disc_dropout: D's dropout between LSTM layers (paper: 0.5).
        disc_batch_size: teacher and student sequences per D minibatch (paper: 8).
        disc_seq_len: transitions per D sequence window.
        disc_gradient_steps: D (and adversarial) updates per iteration.
        filter_weighting: how D's verdict selects student transitions for I^s (line 12, with
            ``discriminator_filter`` on): ``"hard"`` appends those whose window's teacher
            probability is at least ``filter_threshold`` (the paper); ``"soft"`` appends every
            transition with that probability as its sampling weight in I^s (M's and G's
            minibatches draw in proportion to it, so rare states are down-weighted, not lost;
            the random phase's transitions weigh 1).
        discriminator_input: the student sequences D trains on and the filter scores:
            ``"generated"``, G's reconstructions along the student's windows (the paper's
            ``D(G(r', pi(r')))``); ``"real"``, the student's real state windows, G's
            reconstructions then only carry the adversarial gradient into pi.
        imagination_horizon: steps of G's reconstructions: 1 (the paper), every predicted
            state from the real previous one; ``k > 1``, MGAIL-style (Baram et al. 2017): from
            every k-th real state of a window G rolls k steps under pi, its prediction fed back
            as the next state, so D's gradient reaches pi through k steps of G (``k`` at least
            the window length: one open-loop rollout from the window's first state). Vector
            observations only (for images G predicts features pi cannot read).
        diagnostics: measure where the parts fail (:mod:`sail_sb3.sail.diagnostics`: D's
            held-out accuracies, gradient norms and cosines of the terms of pi's update, G's
            one-step errors) in each iteration's stats, and keep every logged iteration's
            stats in ``train_history``. Training is unchanged except that
            ``DISC_HOLDOUT_FRACTION`` (20%, at least 1) of the teacher trajectories, when
            there are 2 or more, are held out of D's training (and of its input
            standardisation); pi, M and G still use them.
        preset: a named configuration (:data:`PRESETS`); explicit keyword arguments override
            it. ``"paper"`` sets ``learning_rate=5e-4``, ``idm_learning_rate=5e-3``,
            ``batch_size=128``, ``idm_batch_size=128``, ``sample_labels=True``,
            ``generator_loss=True``, ``adversarial_loss=True``, ``discriminator_filter=True``,
            ``filter_threshold=0.5``, ``filter_weighting="hard"``,
            ``discriminator_input="generated"``, ``imagination_horizon=1``,
            ``generator_coef=1.0``, ``adversarial_coef=0.1`` (the paper states no weight of the
            adversarial term; this is this implementation's), ``disc_hidden_size=32``,
            ``disc_layers=2``, ``disc_dropout=0.5``, ``disc_batch_size=8``: today these are
            the defaults. It leaves the rest (``generator_action``,
            ``generator_on_interactions``, ``disc_seq_len``, ``disc_gradient_steps``, ...),
            which the paper does not fix, to their defaults. ``"loop-only"`` sets
            ``generator_loss=False``, ``adversarial_loss=False``,
            ``discriminator_filter=False``: the loop of M and pi alone, which measured as good
            as the paper's configuration or better in the ablation (``benchmarks/results/
            ablation.md``). ``None``: no preset.
        **kwargs: the shared LfO arguments of :class:`sail_sb3.common.lfo.LfOAlgorithm`
            (``n_random_steps``, ``n_steps``, ``batch_size``, ``idm_batch_size``,
            ``policy_gradient_steps``, ``idm_gradient_steps``, ``sample_labels``,
            ``stochastic_rollouts``, buffer sizes, ``policy_kwargs``, ``seed``, ``device``, ...).
    """

    #: Defaults of the attributes added after the first release, for models saved before them
    #: (SB3's ``load`` restores only the attributes a zip holds).
    filter_weighting: str = "hard"
    discriminator_input: str = "generated"
    imagination_horizon: int = 1
    diagnostics: bool = False
    preset: str | None = None
    presets: ClassVar[dict[str, dict[str, Any]]] = PRESETS

    @_records_explicit_arguments
    def __init__(
        self,
        policy: str | type[LfOPolicy],
        env: GymEnv | str | None = None,
        demonstrations: Any = None,
        *,
        learning_rate: float | Schedule = 5e-4,
        idm_learning_rate: float = 5e-3,
        generator_loss: bool = True,
        adversarial_loss: bool = True,
        discriminator_filter: bool = True,
        filter_threshold: float = 0.5,
        generator_coef: float = 1.0,
        adversarial_coef: float = 0.1,
        generator_action: str | None = None,
        generator_on_interactions: bool = True,
        generator_net_arch: Sequence[int] | None = None,
        disc_hidden_size: int = 32,
        disc_layers: int = 2,
        disc_dropout: float = 0.5,
        disc_batch_size: int = 8,
        disc_seq_len: int = 32,
        disc_gradient_steps: int = 10,
        filter_weighting: str = "hard",
        discriminator_input: str = "generated",
        imagination_horizon: int = 1,
        diagnostics: bool = False,
        preset: str | None = None,
        **kwargs: Any,
    ) -> None:
        explicit: frozenset[str] = self.__dict__.pop("_explicit_arguments", frozenset())
        # Every argument a preset may set, by name; the preset fills those not passed.
        args: dict[str, Any] = {
            "learning_rate": learning_rate,
            "idm_learning_rate": idm_learning_rate,
            "generator_loss": generator_loss,
            "adversarial_loss": adversarial_loss,
            "discriminator_filter": discriminator_filter,
            "filter_threshold": filter_threshold,
            "generator_coef": generator_coef,
            "adversarial_coef": adversarial_coef,
            "disc_hidden_size": disc_hidden_size,
            "disc_layers": disc_layers,
            "disc_dropout": disc_dropout,
            "disc_batch_size": disc_batch_size,
            "filter_weighting": filter_weighting,
            "discriminator_input": discriminator_input,
            "imagination_horizon": imagination_horizon,
        }
        if preset is not None:
            if not isinstance(preset, str) or preset not in self.presets:
                raise ValueError(
                    f"unknown preset {preset!r}; known presets: {sorted(self.presets)} (or None)"
                )
            for name, value in self.presets[preset].items():
                if name not in explicit:
                    (args if name in args else kwargs)[name] = value
        if generator_action is not None and not isinstance(generator_action, str):
            raise ValueError(f"generator_action must be a string or None, got {generator_action!r}")
        self.preset = preset
        self.generator_loss = bool(args["generator_loss"])
        self.adversarial_loss = bool(args["adversarial_loss"])
        self.discriminator_filter = bool(args["discriminator_filter"])
        self.filter_threshold = check_probability("filter_threshold", args["filter_threshold"])
        self.generator_coef = check_positive_number(
            "generator_coef", args["generator_coef"], allow_zero=True
        )
        self.adversarial_coef = check_positive_number(
            "adversarial_coef", args["adversarial_coef"], allow_zero=True
        )
        self.generator_action = generator_action
        self.generator_on_interactions = bool(generator_on_interactions)
        self.generator_net_arch = (
            None
            if generator_net_arch is None
            else [check_positive_int("generator_net_arch width", w) for w in generator_net_arch]
        )
        self.disc_hidden_size = check_positive_int("disc_hidden_size", args["disc_hidden_size"])
        self.disc_layers = check_positive_int("disc_layers", args["disc_layers"])
        self.disc_dropout = check_probability("disc_dropout", args["disc_dropout"])
        self.disc_batch_size = check_positive_int("disc_batch_size", args["disc_batch_size"])
        self.disc_seq_len = check_positive_int("disc_seq_len", disc_seq_len)
        self.disc_gradient_steps = check_positive_int("disc_gradient_steps", disc_gradient_steps)
        self.filter_weighting = _check_choice(
            "filter_weighting", args["filter_weighting"], FILTER_WEIGHTINGS
        )
        self.discriminator_input = _check_choice(
            "discriminator_input", args["discriminator_input"], DISCRIMINATOR_INPUTS
        )
        self.imagination_horizon = check_positive_int(
            "imagination_horizon", args["imagination_horizon"]
        )
        if not isinstance(diagnostics, (bool, np.bool_)):
            raise ValueError(f"diagnostics must be True or False, got {diagnostics!r}")
        self.diagnostics = bool(diagnostics)
        #: With ``diagnostics``: the stats of every logged iteration (``iteration`` and
        #: ``timesteps`` included), oldest first; empty otherwise.
        self.train_history: list[dict[str, float]] = []
        super().__init__(
            policy,
            env,
            demonstrations,
            learning_rate=args["learning_rate"],
            idm_learning_rate=args["idm_learning_rate"],
            **kwargs,
        )

    # ------------------------------------------------------------------ set-up
    def _setup_model(self) -> None:
        super()._setup_model()
        head = self.action_head
        if self.generator_action is None:
            self.generator_action = head.generator_modes[0]
        head.check_generator_mode(self.generator_action)
        if self.image_observations and self.imagination_horizon > 1:
            raise ValueError(
                f"imagination_horizon={self.imagination_horizon} needs vector observations: for "
                "images G predicts M's features phi(s), which pi cannot read back; use "
                "imagination_horizon=1"
            )
        # The diagnostics' own random streams (the training streams are never touched).
        diag_seed = (
            self.seed
            if isinstance(self.seed, int)
            else int(np.random.SeedSequence().entropy % 2**31)  # type: ignore[operator]
        )
        self._diag_seed = diag_seed
        self._diag_rng = np.random.default_rng([diag_seed, 0xD1A6])
        self._diag_th_gen = th.Generator(device=self.device).manual_seed(diag_seed + 0xD1A6)
        self._diag_labels: th.Tensor | None = None
        self._diag_step = 0
        self._filter_probs: list[np.ndarray] | None = None
        self._pending_stats: dict[str, float] = {}
        lr = self.lr_schedule(1.0)
        # G and D work on states: the vector itself, or M's image features phi(s)
        # (LfOAlgorithm._features).
        self.generator = ForwardModel(
            self.state_dim,
            head.encoding_dim,
            net_arch=self.generator_net_arch,
            standardize=not self.image_observations,
        ).to(self.device)
        self.generator_optimizer = th.optim.Adam(self.generator.parameters(), lr=lr)
        self.discriminator = SequenceDiscriminator(
            self.state_dim,
            hidden_size=self.disc_hidden_size,
            num_layers=self.disc_layers,
            dropout=self.disc_dropout,
        ).to(self.device)
        self.discriminator_optimizer = th.optim.Adam(self.discriminator.parameters(), lr=lr)

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        names, variables = super()._get_torch_save_params()
        return [
            *names,
            "generator",
            "generator_optimizer",
            "discriminator",
            "discriminator_optimizer",
        ], variables

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "_teacher_trajs",
            "_disc_train_trajs",
            "_disc_heldout_trajs",
            "_diag_seed",
            "_diag_rng",
            "_diag_th_gen",
            "_diag_labels",
            "_diag_step",
            "_filter_probs",
            "_pending_stats",
            "train_history",
        ]

    def _on_demonstrations_set(self) -> None:
        assert self.demonstrations is not None
        self._teacher_trajs = [self._window_states(o) for o in self.demonstrations.observations]
        # diagnostics: some teacher trajectories never reach D's training (held-out accuracy)
        train, heldout = (
            diag.split_teacher(len(self._teacher_trajs), np.random.default_rng(self._diag_seed))
            if self.diagnostics
            else (list(range(len(self._teacher_trajs))), [])
        )
        self._disc_train_trajs = [self._teacher_trajs[i] for i in train]
        self._disc_heldout_trajs = [self._teacher_trajs[i] for i in heldout]
        # Image features change as M learns: only vector states get fixed standardisations.
        if not self.image_observations and not bool(self.discriminator.obs_norm.fitted):
            self.discriminator.obs_norm.fit(np.concatenate(self._disc_train_trajs))

    def _window_states(self, obs: np.ndarray) -> np.ndarray:
        """A trajectory's observations as windows hold them: flattened vectors, or frames."""
        return obs if self.image_observations else obs.reshape(len(obs), -1)

    def _on_random_data(self, obs: np.ndarray, acts: np.ndarray, next_obs: np.ndarray) -> None:
        if not self.image_observations and not bool(self.generator.obs_norm.fitted):
            self.generator.fit_normalizers(
                obs.reshape(len(obs), -1), next_obs.reshape(len(obs), -1)
            )

    def _policy_optimizers(self) -> list[th.optim.Optimizer]:
        return [self.policy.optimizer, self.generator_optimizer]

    # ------------------------------------------------------------- generator G
    def action_input(self, params: th.Tensor, generator: th.Generator | None = None) -> th.Tensor:
        """pi's action as G's input (``generator_action``), differentiable in pi's
        distribution parameters ``params``; ``generator``: the torch generator of a drawn
        action (``"sample"``; default: the training stream)."""
        assert self.generator_action is not None
        return self.action_head.policy_encoding(
            params, self.generator_action, self._th_gen if generator is None else generator
        )

    def generator_policy_loss(
        self,
        obs: th.Tensor,
        next_obs: th.Tensor,
        params: th.Tensor | None = None,
        features: tuple[th.Tensor, th.Tensor] | None = None,
    ) -> th.Tensor:
        """Eq. 2 on teacher pairs: MSE of G(s_t, pi(s_t)) against the teacher's s_t+1.

        The gradient reaches pi only when ``generator_loss`` is on. ``features``: the pairs'
        state features when already computed (images: phi(s_t), phi(s_t+1)).
        """
        if params is None:
            params = self.policy.action_params(obs)
        action = self.action_input(params)
        if not self.generator_loss:
            action = action.detach()
        f_obs, f_next = features or (self._features(obs), self._features(next_obs))
        return self.generator.loss(f_obs, action, f_next)

    def _policy_aux_loss(
        self, obs: th.Tensor, next_obs: th.Tensor, params: th.Tensor, idx: th.Tensor
    ) -> tuple[th.Tensor | None, dict[str, float]]:
        # Algorithm 1 line 9: pi and G improve together; Eq. 2's loss flows into pi.
        f_obs, f_next = self._teacher_features()
        g_loss = self.generator_policy_loss(obs, next_obs, params, (f_obs[idx], f_next[idx]))
        loss = self.generator_coef * g_loss
        stats = {"generator_loss": g_loss.item()}
        if self.diagnostics:
            if self._diag_step % diag.GRAD_EVERY == 0 and self._diag_labels is not None:
                bc = self._bc_loss(params, self._diag_labels[idx])  # the update's own BC term
                stats.update(diag.bc_gradient_stats(self, bc, loss))
            self._diag_step += 1
        if self.generator_on_interactions:
            i_obs, i_acts, i_next = self.idm_buffer.sample(self.batch_size, self._np_rng)
            act = self.action_head.encode(self.action_head.to_internal(i_acts, self.device))
            g_int = self.generator.loss(
                self._features(self._states(i_obs)), act, self._features(self._states(i_next))
            )
            loss = loss + g_int
            stats["generator_interaction_loss"] = g_int.item()
        check_finite("G", self._iteration, generator_loss=stats["generator_loss"])
        return loss, stats

    def _behavioural_cloning(self, labels: th.Tensor) -> dict[str, float]:
        # Line 9; the diagnostics need this iteration's labels for pi's BC gradient.
        if self.diagnostics:
            self._diag_labels, self._diag_step = labels, 0
        return super()._behavioural_cloning(labels)

    # --------------------------------------------------------- discriminator D
    def _teacher_windows(self, n: int) -> list[np.ndarray]:
        out = []
        for i in self._np_rng.integers(len(self._disc_train_trajs), size=n):
            traj = self._disc_train_trajs[i]
            start = self._np_rng.integers(max(1, len(traj) - self.disc_seq_len))
            out.append(traj[start : start + self.disc_seq_len + 1])
        return out

    def _student_windows(self, n: int) -> list[np.ndarray]:
        out = []
        for traj in self.replay_buffer.sample(n, self._np_rng):
            obs = self._window_states(traj.obs)
            start = self._np_rng.integers(max(1, len(obs) - self.disc_seq_len))
            out.append(obs[start : start + self.disc_seq_len + 1])
        return out

    def reconstruct(
        self,
        windows: Sequence[np.ndarray],
        horizon: int | None = None,
        generator: th.Generator | None = None,
    ) -> tuple[th.Tensor, th.Tensor]:
        """G's reconstructions along student state windows, padded, with lengths.
        Differentiable in pi and G.

        ``horizon`` 1 (the paper): one step from each real state, ``[s_0, G(s_0, pi(s_0)),
        ..., G(s_L-1, pi(s_L-1))]``. ``horizon`` k > 1 (MGAIL-style): from every k-th real
        state ``s_jk`` G rolls k steps under pi, each prediction fed back as the next input,
        ``s^_jk+i = G(s^_jk+i-1, pi(s^_jk+i-1))`` with ``s^_jk = s_jk``, so the state at
        ``jk + i`` carries a gradient through i steps of G and pi.

        Args:
            windows: student state windows (as :meth:`_student_windows` returns them).
            horizon: steps per rollout; ``None``: ``imagination_horizon``.
            generator: torch generator of pi's drawn actions (``generator_action="sample"``);
                ``None``: the training stream.

        For images (horizon 1 only) pi reads the frames and G and D their features phi(s)
        (see :meth:`~sail_sb3.common.lfo.LfOAlgorithm._features`)."""
        k = self.imagination_horizon if horizon is None else horizon
        if k != 1:
            return self._imagine(windows, check_positive_int("horizon", k), generator)
        states, lengths = pad_windows(windows)
        s = th.as_tensor(states, device=self.device)
        b, length = s.shape[:2]
        frames = s.reshape(b * length, *s.shape[2:])
        feats = self._features(frames).reshape(b, length, -1)
        prev = frames.reshape(b, length, *s.shape[2:])[:, :-1].reshape(-1, *s.shape[2:])
        action = self.action_input(self.policy.action_params(prev), generator)
        pred = self.generator(feats[:, :-1].reshape(b * (length - 1), -1), action)
        recon = th.cat([feats[:, :1], pred.reshape(b, length - 1, -1)], dim=1)
        return recon, th.as_tensor(lengths)

    def _imagine(
        self, windows: Sequence[np.ndarray], k: int, generator: th.Generator | None
    ) -> tuple[th.Tensor, th.Tensor]:
        """:meth:`reconstruct` with horizon ``k > 1`` (vector states: pi reads G's output)."""
        if self.image_observations:
            raise ValueError("imagination_horizon > 1 needs vector observations")
        states, lengths = pad_windows(windows)
        s = th.as_tensor(states, device=self.device)  # (B, T, d)
        b, length, dim = s.shape
        starts = th.arange(0, length - 1, k, device=self.device)  # real states s_jk
        cur = s[:, starts].reshape(-1, dim)
        steps = []
        for _ in range(k):  # step i predicts positions jk + i for every j at once
            cur = self.generator(cur, self.action_input(self.policy.action_params(cur), generator))
            steps.append(cur.reshape(b, len(starts), dim))
        # (B, J, k, d) -> positions 1 .. Jk in order; beyond the window: cut
        pred = th.stack(steps, dim=2).reshape(b, len(starts) * k, dim)[:, : length - 1]
        return th.cat([s[:, :1], pred], dim=1), th.as_tensor(lengths)

    def _window_features(self, windows: Sequence[np.ndarray]) -> tuple[th.Tensor, th.Tensor]:
        """Real state windows as D reads them (padded features, lengths), no gradient."""
        states, lengths = pad_windows(windows)
        s = th.as_tensor(states, device=self.device)
        b, length = s.shape[:2]
        feats = self._features(s.reshape(b * length, *s.shape[2:])).reshape(b, length, -1)
        return feats, th.as_tensor(lengths)

    def _student_sequences(
        self, windows: Sequence[np.ndarray], generator: th.Generator | None = None
    ) -> tuple[th.Tensor, th.Tensor]:
        """The student sequences D trains on and the filter scores (``discriminator_input``):
        G's reconstructions (``"generated"``) or the real windows (``"real"``)."""
        if self.discriminator_input == "real":
            return self._window_features(windows)
        return self.reconstruct(windows, generator=generator)

    def _teacher_batch(self) -> tuple[th.Tensor, th.Tensor]:
        return self._window_features(self._teacher_windows(self.disc_batch_size))

    def discriminator_step(self) -> dict[str, float]:
        """One D update on a few teacher and student sequences (Eq. 1, max over D).

        pi and G receive no gradient from it.
        """
        t_seq, t_len = self._teacher_batch()
        with th.no_grad():
            s_seq, s_len = self._student_sequences(self._student_windows(self.disc_batch_size))
        self.discriminator.train()
        with self._seeded_torch_rng():  # D's dropout
            logits_t = self.discriminator(t_seq, t_len)
            logits_s = self.discriminator(s_seq, s_len)
        loss = F.binary_cross_entropy_with_logits(
            logits_t, th.ones_like(logits_t)
        ) + F.binary_cross_entropy_with_logits(logits_s, th.zeros_like(logits_s))
        self.discriminator_optimizer.zero_grad()
        loss.backward()
        self.discriminator_optimizer.step()
        acc = 0.5 * ((logits_t > 0).float().mean() + (logits_s <= 0).float().mean())
        return {"discriminator_loss": loss.item(), "discriminator_accuracy": acc.item()}

    def adversarial_policy_loss(self, windows: Sequence[np.ndarray]) -> th.Tensor:
        """Eq. 1, min over pi and G: ``-log D(G(r', pi(r')))`` on student windows (G's
        reconstructions of ``imagination_horizon`` steps, whatever ``discriminator_input``)."""
        self.discriminator.eval()
        recon, lengths = self.reconstruct(windows)
        logits = self.discriminator(recon, lengths)
        return F.binary_cross_entropy_with_logits(logits, th.ones_like(logits))

    def _after_rollouts(self, trajectories: list[StudentTrajectory]) -> dict[str, float]:
        if len(self.replay_buffer) == 0:
            return {}
        stats: dict[str, list[float]] = {}
        if self.diagnostics:  # before D trains on this iteration's episodes
            for key, value in diag.iteration_stats(self, trajectories).items():
                stats[key] = [value]
        self.policy.set_training_mode(True)
        for _ in range(self.disc_gradient_steps):
            for key, value in self.discriminator_step().items():
                stats.setdefault(key, []).append(value)
            if not self.adversarial_loss and self.diagnostics:
                for key, value in diag.adversarial_gradient_stats(self, None).items():
                    stats.setdefault(key, []).append(value)
            if self.adversarial_loss:
                adv = self.adversarial_coef * self.adversarial_policy_loss(
                    self._student_windows(self.disc_batch_size)
                )
                if self.diagnostics:
                    for key, value in diag.adversarial_gradient_stats(self, adv).items():
                        stats.setdefault(key, []).append(value)
                for opt in self._policy_optimizers():
                    opt.zero_grad()
                adv.backward()
                for opt in self._policy_optimizers():
                    opt.step()
                stats.setdefault("adversarial_loss", []).append(adv.item())
        self.policy.set_training_mode(False)
        out = {k: float(np.mean(v)) for k, v in stats.items()}
        check_finite("D", self._iteration, discriminator_loss=out["discriminator_loss"])
        return out

    @th.no_grad()
    def teacher_probability(self, trajectory: StudentTrajectory) -> np.ndarray:
        """D's (eval mode) teacher probability for each transition of a student trajectory.

        The trajectory is cut into consecutive windows of ``disc_seq_len`` transitions; every
        transition gets the probability of its window's sequence: G-reconstructed
        (``discriminator_input="generated"``) or real (``"real"``).
        """
        obs = self._window_states(trajectory.obs)
        starts = range(0, len(trajectory), self.disc_seq_len)
        windows = [obs[k : k + self.disc_seq_len + 1] for k in starts]
        self.discriminator.eval()
        seqs, lengths = self._student_sequences(windows)
        probs = th.sigmoid(self.discriminator(seqs, lengths)).cpu().numpy()
        return np.repeat(probs, lengths.numpy() - 1)

    def _select_transitions(self, trajectories: list[StudentTrajectory]) -> list[np.ndarray]:
        # Algorithm 1 line 12: keep what D could not tell from the teacher.
        if not self.discriminator_filter:
            self._filter_probs = None
            return super()._select_transitions(trajectories)
        probs = [self.teacher_probability(t) for t in trajectories]
        self._filter_probs = probs
        if self.filter_weighting == "soft":  # all of them, weighted in _append_to_idm_data
            return [np.ones(len(p), dtype=bool) for p in probs]
        return [p >= self.filter_threshold for p in probs]

    def _append_to_idm_data(self, trajectories: list[StudentTrajectory]) -> int:
        # Line 12; filter_weighting="soft": every transition, D's probability its weight in I^s.
        if self.discriminator_filter and self.filter_weighting == "soft":
            self._select_transitions(trajectories)
            assert self._filter_probs is not None
            n = 0
            for traj, probs in zip(trajectories, self._filter_probs, strict=True):
                if len(traj):
                    self.idm_buffer.add(traj.obs[:-1], traj.acts, traj.obs[1:], weights=probs)
                    n += len(traj)
        else:
            n = super()._append_to_idm_data(trajectories)
        self._pending_stats = self._filter_stats()
        return n

    def _filter_stats(self) -> dict[str, float]:
        """The D filter's verdict on this iteration's episodes (free: line 12 computed it):
        ``filter_kept_fraction``, the fraction of student transitions whose teacher
        probability reaches ``filter_threshold`` (those ``"hard"`` appends), and
        ``filter_mean_teacher_prob`` (the mean weight ``"soft"`` gives them)."""
        if not self.discriminator_filter or not self._filter_probs:
            return {}
        probs = np.concatenate(self._filter_probs)
        if len(probs) == 0:
            return {}
        return {
            "filter_kept_fraction": float(np.mean(probs >= self.filter_threshold)),
            "filter_mean_teacher_prob": float(np.mean(probs)),
        }

    def _log(self, stats: dict[str, float]) -> None:
        stats = {**stats, **self._pending_stats}
        self._pending_stats = {}
        super()._log(stats)
        if self.diagnostics:
            self.train_history.append(
                {"iteration": self._iteration, "timesteps": self.num_timesteps, **stats}
            )

    def learn(
        self: SelfSAIL,
        total_timesteps: int,
        callback: Any = None,
        log_interval: int = 1,
        tb_log_name: str = "SAIL",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfSAIL:
        """Train SAIL for ``total_timesteps`` environment steps (see
        :meth:`sail_sb3.common.lfo.LfOAlgorithm.learn`)."""
        return super().learn(
            total_timesteps, callback, log_interval, tb_log_name, reset_num_timesteps, progress_bar
        )
