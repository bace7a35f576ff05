"""The policy of the LfO family: an SB3 ``BasePolicy`` over discrete actions.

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
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.utils import get_device
from torch import nn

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
    """pi(s_t): a categorical policy, MLP with the paper's gated residual blocks.

    Observations are flattened and standardised with statistics of the teacher's states
    (set once, saved with the policy).

    Args:
        observation_space: a ``Box`` observation space.
        action_space: a ``Discrete`` action space.
        lr_schedule: learning-rate schedule for the optimizer (SB3 convention).
        net_arch: hidden layer widths (paper: ``[32, 32]``).
        activation_fn: activation class (one of :data:`ACTIVATIONS`).
        gated_residual: add the paper's "self-attention" (gated residual) block after each
            hidden layer.
        optimizer_class: optimizer class.
        optimizer_kwargs: extra optimizer arguments.
    """

    action_space: spaces.Discrete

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
        if not isinstance(action_space, spaces.Discrete):
            raise TypeError(f"LfOPolicy needs a Discrete action space, got {action_space}")
        obs_dim = int(np.prod(observation_space.shape or ()))
        self.obs_norm = Normalizer(obs_dim)
        self.net = build_mlp(
            obs_dim,
            self.net_arch,
            int(action_space.n),
            activation_fn=activation_fn,
            gated_residual=gated_residual,
        )
        lr = lr_schedule(1.0) if lr_schedule is not None else 5e-4
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.parameters(), lr=lr, **self.optimizer_kwargs
        )

    def logits(self, obs: th.Tensor) -> th.Tensor:
        """Unnormalised action log-probabilities for a batch of observations."""
        x = obs.float().reshape(len(obs), -1)
        return self.net(self.obs_norm(x))

    def forward(self, obs: th.Tensor, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def _predict(  # type: ignore[override]
        self, observation: th.Tensor, deterministic: bool = False
    ) -> th.Tensor:
        logits = self.logits(observation)
        if deterministic:
            return logits.argmax(dim=-1)
        return th.distributions.Categorical(logits=logits).sample()

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            net_arch=self.net_arch,
            activation_fn=self.activation_fn,
            gated_residual=self.gated_residual,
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
        )
        policy.load_state_dict(saved["state_dict"])
        return policy.to(device)


MlpPolicy = LfOPolicy
