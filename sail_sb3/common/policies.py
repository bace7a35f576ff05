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
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.utils import get_device
from torch import nn

from sail_sb3.common.actions import ActionHead, make_action_head
from sail_sb3.common.networks import Normalizer, build_mlp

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


def space_to_dict(space: spaces.Space) -> dict[str, Any]:
    """A ``Box`` or ``Discrete`` space as plain values (no pickling, numpy-version free)."""
    if isinstance(space, spaces.Box):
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
        return spaces.Box(
            low=np.array(d["low"], dtype=dtype),
            high=np.array(d["high"], dtype=dtype),
            dtype=dtype,  # type: ignore[arg-type]
        )
    if d["type"] == "Discrete":
        return spaces.Discrete(d["n"], start=d["start"])
    raise ValueError(f"unknown space type {d['type']!r}")


class LfOPolicy(BasePolicy):
    """pi(s_t): an MLP with the paper's gated residual blocks and an action head.

    The network outputs the parameters of SB3's action distribution for the space
    (:mod:`sail_sb3.common.actions`): logits of a categorical for ``Discrete``, mean and
    log-std of a diagonal Gaussian (in ``[-1, 1]`` units) for a bounded ``Box``.
    Observations are flattened and standardised with statistics of the teacher's states
    (set once, saved with the policy).

    Args:
        observation_space: a ``Box`` observation space.
        action_space: a ``Discrete`` or bounded ``Box`` action space.
        lr_schedule: learning-rate schedule for the optimizer (SB3 convention).
        net_arch: hidden layer widths (paper: ``[32, 32]``).
        activation_fn: activation class (one of :data:`ACTIVATIONS`).
        gated_residual: add the paper's "self-attention" (gated residual) block after each
            hidden layer.
        optimizer_class: optimizer class.
        optimizer_kwargs: extra optimizer arguments.
        squash_output: ``Box`` only: a tanh-squashed Gaussian (SB3's
            ``SquashedDiagGaussianDistribution``) instead of a Gaussian whose actions are
            clipped to the bounds.
    """

    action_head: ActionHead

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Any = None,
        net_arch: Sequence[int] = (32, 32),
        activation_fn: type[nn.Module] = nn.ReLU,
        gated_residual: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        squash_output: bool = False,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            features_extractor_class=FlattenExtractor,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            normalize_images=False,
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
        obs_dim = int(np.prod(observation_space.shape or ()))
        self.obs_norm = Normalizer(obs_dim)
        self.net = build_mlp(
            obs_dim,
            self.net_arch,
            self.action_head.param_dim,
            activation_fn=activation_fn,
            gated_residual=gated_residual,
        )
        lr = lr_schedule(1.0) if lr_schedule is not None else 5e-4
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.parameters(), lr=lr, **self.optimizer_kwargs
        )

    def action_params(self, obs: th.Tensor) -> th.Tensor:
        """Parameters of the action distribution for a batch of observations (logits for
        ``Discrete``; mean and log-std for ``Box``)."""
        x = obs.float().reshape(len(obs), -1)
        return self.net(self.obs_norm(x))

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
        )
        return data

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save weights and constructor arguments as tensors and plain values only."""
        data = {
            "observation_space": space_to_dict(self.observation_space),
            "action_space": space_to_dict(self.action_space),
            "net_arch": list(self.net_arch),
            "activation_fn": self.activation_fn.__name__,
            "gated_residual": bool(self.gated_residual),
            "squash_output": self.squash_output_actions,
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
        )
        policy.load_state_dict(saved["state_dict"])
        return policy.to(device)


MlpPolicy = LfOPolicy
