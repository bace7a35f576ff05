"""The policy of the LfO family: an SB3 ``BasePolicy`` over ``Discrete`` or ``Box`` actions.

It works wherever an SB3 policy does (``evaluate_policy``, imitation's ``rollout``,
``policy.save``/``load``). Its files hold only tensors and plain values, so they load with
``torch.load(weights_only=True)`` on every supported stack (SB3 2.2's own ``BasePolicy.load``
pickles the constructor arguments and fails under torch >= 2.6's safe default).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import is_image_space, preprocess_obs
from stable_baselines3.common.torch_layers import (
    BaseFeaturesExtractor,
    FlattenExtractor,
    NatureCNN,
)
from stable_baselines3.common.utils import get_device
from torch import nn

from sail_sb3.common.actions import ActionHead, make_action_head
from sail_sb3.common.networks import Normalizer, build_mlp, orthogonal_init

SelfLfOPolicy = TypeVar("SelfLfOPolicy", bound="LfOPolicy")

#: Activations a policy file may name (saved by name, never pickled).
ACTIVATIONS: dict[str, type[nn.Module]] = {
    "ReLU": nn.ReLU,
    "Tanh": nn.Tanh,
    "ELU": nn.ELU,
    "LeakyReLU": nn.LeakyReLU,
    "GELU": nn.GELU,
    "SiLU": nn.SiLU,
}


#: Features extractors a policy file may name (saved by name, never pickled).
FEATURES_EXTRACTORS: dict[str, type[BaseFeaturesExtractor]] = {
    "FlattenExtractor": FlattenExtractor,
    "NatureCNN": NatureCNN,
}


def space_to_dict(space: spaces.Space) -> dict[str, Any]:
    """A ``Box`` or ``Discrete`` space as plain values (no pickling, numpy-version free).

    A ``Box`` whose bounds are each one value (an image space: 0 and 255) is stored as those
    scalars and its shape, not as one number per pixel.
    """
    if isinstance(space, spaces.Box):
        low, high = np.asarray(space.low), np.asarray(space.high)
        if low.size > 1 and (low == low.flat[0]).all() and (high == high.flat[0]).all():
            return {
                "type": "Box",
                "low": low.flat[0].item(),
                "high": high.flat[0].item(),
                "shape": list(space.shape),
                "dtype": str(space.dtype),
            }
        return {
            "type": "Box",
            "low": space.low.tolist(),
            "high": space.high.tolist(),
            "dtype": str(space.dtype),
        }
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    raise TypeError(f"cannot serialise space {space}")


def space_from_dict(d: dict[str, Any]) -> spaces.Space:
    """Inverse of :func:`space_to_dict`."""
    if d["type"] == "Box":
        dtype = np.dtype(d["dtype"])
        shape = tuple(d["shape"]) if "shape" in d else None
        low, high = np.array(d["low"], dtype=dtype), np.array(d["high"], dtype=dtype)
        if shape is not None:
            low, high = np.full(shape, low, dtype=dtype), np.full(shape, high, dtype=dtype)
        return spaces.Box(low=low, high=high, dtype=dtype)  # type: ignore[arg-type]
    if d["type"] == "Discrete":
        return spaces.Discrete(d["n"], start=d["start"])
    raise ValueError(f"unknown space type {d['type']!r}")


class LfOPolicy(BasePolicy):
    """pi(s_t): SB3's features extractor, an MLP with the paper's gated residual blocks, and an
    action head.

    The network outputs the parameters of SB3's action distribution for the space
    (:mod:`sail_sb3.common.actions`): logits of a categorical for ``Discrete``, mean and
    log-std of a diagonal Gaussian (in ``[-1, 1]`` units) for a bounded ``Box``.

    Observations go through SB3's own pipeline: ``preprocess_obs`` (images scaled to
    ``[0, 1]`` when ``normalize_images``), then the features extractor (``FlattenExtractor``
    here, ``NatureCNN`` in :class:`LfOCnnPolicy`). Vector observations are also standardised
    with statistics of the teacher's states (:meth:`fit_input_normalizer`, set once, saved with
    the policy); image observations are not (``obs_norm`` is ``None``): a CNN learns on pixels
    in ``[0, 1]``, as SB3's do.

    Args:
        observation_space: a ``Box`` observation space (vectors, or images: ``uint8``,
            channel-first after SB3's ``VecTransposeImage``).
        action_space: a ``Discrete`` or bounded ``Box`` action space.
        lr_schedule: learning-rate schedule for the optimizer (SB3 convention).
        net_arch: hidden layer widths after the features extractor (paper: ``[32, 32]``).
        activation_fn: activation class (one of :data:`ACTIVATIONS`).
        gated_residual: add the paper's "self-attention" (gated residual) block after each
            hidden layer.
        features_extractor_class: SB3 features extractor (``FlattenExtractor``, ``NatureCNN``
            or any ``BaseFeaturesExtractor``; :meth:`save` supports the first two).
        features_extractor_kwargs: its keyword arguments (e.g. ``features_dim``).
        normalize_images: divide image observations by 255 (SB3's ``preprocess_obs``).
        optimizer_class: optimizer class.
        optimizer_kwargs: extra optimizer arguments.
        squash_output: ``Box`` only: a tanh-squashed Gaussian (SB3's
            ``SquashedDiagGaussianDistribution``) instead of a Gaussian whose actions are
            clipped to the bounds.
        ortho_init: initialise the MLP as SB3's ``ActorCriticPolicy`` does
            (:func:`~sail_sb3.common.networks.orthogonal_init`: orthogonal weights, gain
            ``sqrt(2)`` in the hidden layers and 0.01 on the output, zero biases) instead of
            PyTorch's default. Off by default (the published results were made without it);
            cloning actions a thousandth of the action range needs it (InvertedPendulum,
            ``benchmarks/results/bc_loss.md``).
    """

    action_head: ActionHead
    features_extractor: BaseFeaturesExtractor
    obs_norm: Normalizer | None

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any = None,
        net_arch: Sequence[int] = (32, 32),
        activation_fn: type[nn.Module] = nn.ReLU,
        gated_residual: bool = True,
        features_extractor_class: type[BaseFeaturesExtractor] = FlattenExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        squash_output: bool = False,
        ortho_init: bool = False,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            normalize_images=normalize_images,
        )
        if activation_fn not in ACTIVATIONS.values():
            raise ValueError(
                f"activation_fn must be one of {sorted(ACTIVATIONS)}, got {activation_fn!r}"
            )
        self.net_arch = [int(w) for w in net_arch]
        self.activation_fn = activation_fn
        self.gated_residual = gated_residual
        self.squash_output_actions = bool(squash_output)
        self.action_head = make_action_head(action_space, squash=self.squash_output_actions)
        self.image_observations = is_image_space(observation_space, check_channels=False)
        obs_dim = int(np.prod(observation_space.shape or ()))
        self.obs_norm = None if self.image_observations else Normalizer(obs_dim)
        self.features_extractor = self.make_features_extractor()
        self.net = build_mlp(
            self.features_extractor.features_dim,
            self.net_arch,
            self.action_head.param_dim,
            activation_fn=activation_fn,
            gated_residual=gated_residual,
        )
        self.ortho_init = bool(ortho_init)
        if self.ortho_init:
            orthogonal_init(self.net)
        lr = lr_schedule(1.0) if lr_schedule is not None else 5e-4
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.parameters(), lr=lr, **self.optimizer_kwargs
        )

    def fit_input_normalizer(self, obs: np.ndarray | th.Tensor) -> None:
        """Set the input standardisation from states of shape (N, ...) (vector observations;
        a no-op for images, which are only scaled to ``[0, 1]``)."""
        if self.obs_norm is not None:
            x = th.as_tensor(obs, dtype=th.float32)
            self.obs_norm.fit(x.reshape(len(x), -1))

    def disable_input_normalizer(self) -> None:
        """Feed vector observations to the network as they are (mean 0, std 1; saved so)."""
        if self.obs_norm is not None:
            self.obs_norm.set_identity()

    @property
    def input_normalizer_fitted(self) -> bool:
        """Whether the input standardisation is set (always ``True`` for images)."""
        return self.obs_norm is None or bool(self.obs_norm.fitted)

    def reset_parameters(self) -> None:
        """Draw the network's weights afresh, as at construction (from torch's global RNG;
        ``ortho_init`` honoured), and a new optimiser. The input standardisation is kept."""
        for module in [*self.features_extractor.modules(), *self.net.modules()]:
            reset = getattr(module, "reset_parameters", None)
            if callable(reset):
                reset()
        if self.ortho_init:
            orthogonal_init(self.net)
        lr = self.optimizer.param_groups[0]["lr"]
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.parameters(), lr=lr, **self.optimizer_kwargs
        )

    def _last_hidden(self, obs: th.Tensor) -> th.Tensor:
        """The input of the output layer (``net[-1]``) for a batch of observations."""
        x = preprocess_obs(obs, self.observation_space, normalize_images=self.normalize_images)
        assert isinstance(x, th.Tensor)
        if self.obs_norm is not None:
            x = self.obs_norm(x.reshape(len(x), -1))
            if not isinstance(self.features_extractor, FlattenExtractor):
                x = x.reshape(len(x), *(self.observation_space.shape or ()))
        return self.net[:-1](self.features_extractor(x))

    def action_params(self, obs: th.Tensor) -> th.Tensor:
        """Parameters of the action distribution for a batch of observations (logits for
        ``Discrete``; mean and log-std for ``Box``)."""
        return self.net[-1](self._last_hidden(obs))

    def action_params_and_output_only(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """:meth:`action_params`, and the same values computed from the *detached* last hidden
        layer: a loss on the second reaches the output layer's weights alone, never the
        features the other outputs share (``std_fit="output"`` fits the log-std this way)."""
        hidden = self._last_hidden(obs)
        return self.net[-1](hidden), self.net[-1](hidden.detach())

    def get_distribution(self, obs: th.Tensor) -> Distribution:
        """SB3's action distribution pi(.|obs) (internal units, see
        :mod:`sail_sb3.common.actions`)."""
        return self.action_head.distribution(self.action_params(obs))

    def evaluate_actions(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """Log-likelihood of env-unit ``actions`` under pi, shape (N,)."""
        internal = self.action_head.to_internal(actions, self.device)
        return self.action_head.log_prob(self.action_params(obs), internal)

    def forward(self, obs: th.Tensor, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def _predict(  # type: ignore[override]
        self, observation: th.Tensor, deterministic: bool = False
    ) -> th.Tensor:
        params = self.action_params(observation)
        if deterministic:
            return self.action_head.to_env(self.action_head.mode(params))
        # Draws from torch's global RNG, as SB3's own policies do in predict().
        return self.action_head.to_env(self.action_head.distribution(params).sample())

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            net_arch=self.net_arch,
            activation_fn=self.activation_fn,
            gated_residual=self.gated_residual,
            squash_output=self.squash_output_actions,
            ortho_init=self.ortho_init,
        )
        return data

    def _extractor_name(self) -> str:
        for name, cls in FEATURES_EXTRACTORS.items():
            if self.features_extractor_class is cls:
                return name
        raise TypeError(
            f"LfOPolicy.save stores only {sorted(FEATURES_EXTRACTORS)} features extractors by "
            f"name, not {self.features_extractor_class.__name__}: save the whole model with "
            "model.save(path) instead"
        )

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save weights and constructor arguments as tensors and plain values only."""
        data = {
            "observation_space": space_to_dict(self.observation_space),
            "action_space": space_to_dict(self.action_space),
            "net_arch": list(self.net_arch),
            "activation_fn": self.activation_fn.__name__,
            "gated_residual": bool(self.gated_residual),
            "squash_output": self.squash_output_actions,
            "ortho_init": self.ortho_init,
            "features_extractor_class": self._extractor_name(),
            "features_extractor_kwargs": dict(self.features_extractor_kwargs),
            "normalize_images": bool(self.normalize_images),
        }
        th.save(
            {"state_dict": self.state_dict(), "data": data, "format": "sail_sb3.LfOPolicy"}, path
        )

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfLfOPolicy], path: str | os.PathLike[str], device: th.device | str = "auto"
    ) -> SelfLfOPolicy:
        """Load a policy saved by :meth:`save` (``torch.load(weights_only=True)``)."""
        device = get_device(device)
        saved = th.load(path, map_location=device, weights_only=True)
        if not isinstance(saved, dict) or saved.get("format") != "sail_sb3.LfOPolicy":
            raise ValueError(f"{os.fspath(path)!r} is not a sail_sb3 policy file")
        d = saved["data"]
        policy = cls(
            space_from_dict(d["observation_space"]),
            space_from_dict(d["action_space"]),
            net_arch=d["net_arch"],
            activation_fn=ACTIVATIONS[d["activation_fn"]],
            gated_residual=d["gated_residual"],
            squash_output=bool(d.get("squash_output", False)),
            ortho_init=bool(d.get("ortho_init", False)),
            features_extractor_class=FEATURES_EXTRACTORS[
                d.get("features_extractor_class", "FlattenExtractor")
            ],
            features_extractor_kwargs=d.get("features_extractor_kwargs") or None,
            normalize_images=bool(d.get("normalize_images", True)),
        )
        policy.load_state_dict(saved["state_dict"])
        return policy.to(device)


class LfOCnnPolicy(LfOPolicy):
    """:class:`LfOPolicy` on image observations: SB3's ``NatureCNN`` features extractor and,
    as in SB3's CNN policies, no hidden layer after it by default (``net_arch=()``).

    Args:
        observation_space: an image ``Box`` (``uint8``, channel-first after SB3's
            ``VecTransposeImage``, which the algorithms apply to channel-last envs).
        action_space: a ``Discrete`` or bounded ``Box`` action space.
        lr_schedule: learning-rate schedule.
        net_arch: hidden widths after the CNN.
        features_extractor_class: the CNN (``NatureCNN``).
        **kwargs: the other arguments of :class:`LfOPolicy`.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any = None,
        net_arch: Sequence[int] = (),
        features_extractor_class: type[BaseFeaturesExtractor] = NatureCNN,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            features_extractor_class=features_extractor_class,
            **kwargs,
        )


MlpPolicy = LfOPolicy
CnnPolicy = LfOCnnPolicy
