"""One action-space abstraction for every model and the loop: :class:`ActionHead`.

A network of the LfO family (the policy pi, the inverse dynamics model M) outputs the
parameters of an action distribution; the head turns them into Stable-Baselines3's own
distribution objects (:func:`stable_baselines3.common.distributions.make_proba_distribution`:
``CategoricalDistribution`` for ``Discrete``, ``DiagGaussianDistribution`` or
``SquashedDiagGaussianDistribution`` for ``Box``), so losses are log-likelihoods for every
space, as in SB3 and imitation's BC (``policy.evaluate_actions`` -> log-prob).

Actions live in two units:

* **env units**: what the environment takes and what buffers, trajectories and checkpoints
  store (the space's shape and dtype; ``Discrete.start`` included);
* **internal units**: what the networks see: the index ``a - start`` for ``Discrete``, the
  action rescaled to ``[-1, 1]`` and flattened to ``(N, d)`` for a bounded ``Box``.

Sampling draws from an explicit ``torch.Generator`` (the model's), so a run depends on its
seed only. A ``Box`` must have finite bounds: uniform exploration (Algorithm 1 line 5) and the
rescaling need them (wrap an unbounded env in ``gymnasium.wrappers.ClipAction`` /
``RescaleAction`` with the bounds you want).
"""

from __future__ import annotations

import abc
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import (
    CategoricalDistribution,
    DiagGaussianDistribution,
    Distribution,
    SquashedDiagGaussianDistribution,
    make_proba_distribution,
)
from torch.nn import functional as F

#: Action spaces the LfO family supports (SB3's ``supported_action_spaces``).
SUPPORTED_ACTION_SPACES: tuple[type[spaces.Space], ...] = (spaces.Discrete, spaces.Box)

#: Bounds of a Gaussian head's log standard deviation, in internal (``[-1, 1]``) units.
LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def check_action_space(action_space: spaces.Space) -> None:
    """Raise a ``TypeError``/``ValueError`` naming the problem if ``action_space`` is unusable.

    Supported: ``Discrete`` and ``Box`` with finite bounds and a floating dtype.
    """
    if not isinstance(action_space, SUPPORTED_ACTION_SPACES):
        raise TypeError(
            f"action space {action_space} is not supported: this algorithm needs a Discrete "
            "or a Box action space (MultiDiscrete, MultiBinary, Dict and Tuple are not "
            "supported)"
        )
    if isinstance(action_space, spaces.Box):
        if not np.issubdtype(action_space.dtype, np.floating):  # type: ignore[arg-type]
            raise TypeError(
                f"action space {action_space} has dtype {action_space.dtype}: a Box action "
                "space must have a floating dtype"
            )
        low, high = np.asarray(action_space.low), np.asarray(action_space.high)
        if np.isnan(low).any() or np.isnan(high).any():
            raise ValueError(f"action space {action_space} has NaN bounds")
        if not (np.isfinite(low).all() and np.isfinite(high).all()):
            raise ValueError(
                f"action space {action_space} is unbounded: uniform exploration and the "
                "action rescaling need finite bounds; wrap the env in "
                "gymnasium.wrappers.ClipAction/RescaleAction with the bounds to explore"
            )
        if not (high > low).all():
            raise ValueError(f"action space {action_space} has high <= low in some dimension")


class ActionHead(abc.ABC):
    """An action space seen by the networks: distribution, units, exploration, G's encoding.

    Build one with :func:`make_action_head`.

    Args:
        space: the environment's action space.
    """

    #: Ways pi's action can enter the generator G (first: the default).
    generator_modes: tuple[str, ...] = ()
    #: Behavioural-cloning losses of pi for this space (first: the default).
    bc_losses: tuple[str, ...] = ("nll",)

    def __init__(self, space: spaces.Space) -> None:
        check_action_space(space)
        self.space = space

    @property
    @abc.abstractmethod
    def param_dim(self) -> int:
        """Width of a network output that parameterises the distribution."""

    @property
    @abc.abstractmethod
    def encoding_dim(self) -> int:
        """Width of one action as the generator's input."""

    @property
    @abc.abstractmethod
    def size(self) -> int:
        """``|A|`` of the paper's random-phase length ``|A| x 5000`` (actions, or dimensions)."""

    @abc.abstractmethod
    def distribution(self, params: th.Tensor) -> Distribution:
        """SB3's distribution for a batch of parameters (a fresh object every call)."""

    def log_prob(self, params: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """Log-likelihood of internal ``actions``, shape (N,)."""
        return self.distribution(params).log_prob(actions)

    @abc.abstractmethod
    def mode(self, params: th.Tensor) -> th.Tensor:
        """The most likely internal action."""

    @abc.abstractmethod
    def sample(self, params: th.Tensor, generator: th.Generator) -> th.Tensor:
        """A draw of internal actions from the distribution, using ``generator``."""

    @abc.abstractmethod
    def mean_loss(self, params: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """Regression loss of the distribution's mode against internal ``actions``."""

    @abc.abstractmethod
    def to_internal(self, actions: np.ndarray | th.Tensor, device: th.device) -> th.Tensor:
        """Env-unit actions (N, *shape) -> internal actions."""

    @abc.abstractmethod
    def to_env(self, actions: th.Tensor) -> th.Tensor:
        """Internal actions -> env units, shape (N, *shape), inside the space."""

    @abc.abstractmethod
    def sample_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` env-unit actions drawn uniformly over the space (Algorithm 1 line 5)."""

    @abc.abstractmethod
    def encode(self, actions: th.Tensor) -> th.Tensor:
        """Internal actions as the generator's float input (N, encoding_dim)."""

    @abc.abstractmethod
    def policy_encoding(
        self, params: th.Tensor, mode: str, generator: th.Generator | None = None
    ) -> th.Tensor:
        """pi's action as the generator's input, differentiable in ``params``."""

    @abc.abstractmethod
    def agreement(self, predicted: th.Tensor, target: th.Tensor) -> tuple[str, float]:
        """How well internal ``predicted`` actions match ``target``: (stat name, value)."""

    def clip(self, actions: th.Tensor) -> th.Tensor:
        """Internal actions moved inside the space (identity where they always are)."""
        return actions

    def hold_mean(self, params: th.Tensor) -> th.Tensor:
        """``params`` with the location part detached (``bc_loss="mse"`` fits the spread only
        by likelihood)."""
        raise ValueError("bc_loss='mse' needs a Box action space; Discrete actions use 'nll'")

    def check_bc_loss(self, loss: str | None) -> str:
        """``loss``, or the default for ``None``; a ``ValueError`` if this space has no such
        loss."""
        if loss is None:
            return self.bc_losses[0]
        if loss not in self.bc_losses:
            raise ValueError(
                f"bc_loss={loss!r} needs a Box action space; "
                f"{type(self.space).__name__} actions use {self.bc_losses[0]!r}"
            )
        return loss

    def check_generator_mode(self, mode: str) -> str:
        """Return ``mode`` if G accepts it for this space, else raise a ``ValueError``."""
        if mode not in self.generator_modes:
            allowed = " or ".join(repr(m) for m in self.generator_modes)
            raise ValueError(
                f"generator_action must be {allowed} for a {type(self.space).__name__} action "
                f"space, got {mode!r}"
            )
        return mode

    @property
    def storage(self) -> tuple[tuple[int, ...], np.dtype]:
        """(shape, dtype) of one env-unit action in buffers and checkpoints."""
        return tuple(self.space.shape or ()), np.dtype(self.space.dtype)


class CategoricalHead(ActionHead):
    """``Discrete(n, start)``: logits, SB3's ``CategoricalDistribution``, one-hot into G.

    Generator modes: ``"straight_through"`` (forward pass: one-hot of pi's greedy action;
    backward pass: through softmax(pi)) and ``"soft"`` (softmax(pi) itself).
    """

    generator_modes = ("straight_through", "soft")
    space: spaces.Discrete

    @property
    def n(self) -> int:
        return int(self.space.n)

    @property
    def param_dim(self) -> int:
        return self.n

    @property
    def encoding_dim(self) -> int:
        return self.n

    @property
    def size(self) -> int:
        return self.n

    def distribution(self, params: th.Tensor) -> CategoricalDistribution:
        dist = make_proba_distribution(self.space)
        assert isinstance(dist, CategoricalDistribution)
        return dist.proba_distribution(action_logits=params)

    def mode(self, params: th.Tensor) -> th.Tensor:
        return params.argmax(-1)

    def sample(self, params: th.Tensor, generator: th.Generator) -> th.Tensor:
        return th.multinomial(F.softmax(params, -1), 1, generator=generator).squeeze(-1)

    def mean_loss(self, params: th.Tensor, actions: th.Tensor) -> th.Tensor:
        raise ValueError("bc_loss='mse' needs a Box action space; Discrete actions use 'nll'")

    def to_internal(self, actions: np.ndarray | th.Tensor, device: th.device) -> th.Tensor:
        a = th.as_tensor(np.asarray(actions), device=device).long().reshape(-1)
        return a - int(self.space.start)

    def to_env(self, actions: th.Tensor) -> th.Tensor:
        return actions.long() + int(self.space.start)

    def sample_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return int(self.space.start) + rng.integers(self.n, size=n)

    def encode(self, actions: th.Tensor) -> th.Tensor:
        return F.one_hot(actions.long(), self.n).float()

    def policy_encoding(
        self, params: th.Tensor, mode: str, generator: th.Generator | None = None
    ) -> th.Tensor:
        probs = F.softmax(params, dim=-1)
        if mode == "soft":
            return probs
        hard = self.encode(probs.argmax(-1))
        return hard + probs - probs.detach()

    def agreement(self, predicted: th.Tensor, target: th.Tensor) -> tuple[str, float]:
        return "accuracy", float((predicted == target).float().mean())


class GaussianHead(ActionHead):
    """A bounded ``Box``: mean and log-std per dimension, in ``[-1, 1]`` units.

    The distribution is SB3's ``DiagGaussianDistribution`` (``squash=False``; env actions are
    clipped to the bounds) or ``SquashedDiagGaussianDistribution`` (``squash=True``: tanh keeps
    every action inside the bounds). The standard deviation is state-dependent (the second
    half of the network's output), bounded by :data:`LOG_STD_MIN`/:data:`LOG_STD_MAX`.

    Generator modes: ``"mean"`` (pi's distribution mode) and ``"sample"`` (a reparameterised
    draw); both reach pi's parameters exactly, with no straight-through trick.

    Args:
        space: a bounded ``Box``.
        squash: tanh-squashed Gaussian instead of a clipped one.
    """

    generator_modes = ("mean", "sample")
    #: MSE first: with few, saturated (bang-bang) teacher actions, the Gaussian likelihood
    #: lets pi shrink its spread on easy states and neglect the rest (measured by
    #: ``python -m benchmarks.bc_loss``).
    bc_losses = ("mse", "nll")
    space: spaces.Box

    def __init__(self, space: spaces.Space, *, squash: bool = False) -> None:
        super().__init__(space)
        self.squash = bool(squash)
        self.dim = int(np.prod(self.space.shape))
        self._low = np.asarray(self.space.low, dtype=np.float64).reshape(-1)
        self._high = np.asarray(self.space.high, dtype=np.float64).reshape(-1)

    @property
    def param_dim(self) -> int:
        return 2 * self.dim

    @property
    def encoding_dim(self) -> int:
        return self.dim

    @property
    def size(self) -> int:
        return self.dim

    def _split(self, params: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        mean, log_std = params.split(self.dim, dim=-1)
        return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)

    def distribution(self, params: th.Tensor) -> Distribution:
        mean, log_std = self._split(params)
        dist: DiagGaussianDistribution | SquashedDiagGaussianDistribution
        if self.squash:
            dist = SquashedDiagGaussianDistribution(self.dim)
        else:
            made = make_proba_distribution(self.space)
            assert isinstance(made, DiagGaussianDistribution)
            dist = made
        return dist.proba_distribution(mean, log_std)

    def _squash(self, x: th.Tensor) -> th.Tensor:
        return th.tanh(x) if self.squash else x

    def mode(self, params: th.Tensor) -> th.Tensor:
        return self._squash(self._split(params)[0])

    def sample(self, params: th.Tensor, generator: th.Generator) -> th.Tensor:
        mean, log_std = self._split(params)
        noise = th.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
        return self._squash(mean + log_std.exp() * noise)

    def mean_loss(self, params: th.Tensor, actions: th.Tensor) -> th.Tensor:
        return ((self.mode(params) - actions) ** 2).sum(-1).mean()

    def clip(self, actions: th.Tensor) -> th.Tensor:
        return actions.clamp(-1.0, 1.0)

    def hold_mean(self, params: th.Tensor) -> th.Tensor:
        mean, log_std = params.split(self.dim, dim=-1)
        return th.cat([mean.detach(), log_std], dim=-1)

    def _bounds(self, device: th.device) -> tuple[th.Tensor, th.Tensor]:
        low = th.as_tensor(self._low, dtype=th.float32, device=device)
        high = th.as_tensor(self._high, dtype=th.float32, device=device)
        return low, high

    def to_internal(self, actions: np.ndarray | th.Tensor, device: th.device) -> th.Tensor:
        a = th.as_tensor(np.asarray(actions), dtype=th.float32, device=device)
        a = a.reshape(len(a), self.dim)
        low, high = self._bounds(device)
        return (2.0 * (a - low) / (high - low) - 1.0).clamp(-1.0, 1.0)

    def to_env(self, actions: th.Tensor) -> th.Tensor:
        low, high = self._bounds(actions.device)
        a = low + (actions.clamp(-1.0, 1.0) + 1.0) * 0.5 * (high - low)
        a = th.minimum(th.maximum(a, low), high)  # rounding at the bounds
        return a.reshape(len(a), *self.space.shape)

    def sample_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        a = rng.uniform(self._low, self._high, size=(n, self.dim))
        return a.astype(self.space.dtype).reshape(n, *self.space.shape)

    def encode(self, actions: th.Tensor) -> th.Tensor:
        return actions.float()

    def policy_encoding(
        self, params: th.Tensor, mode: str, generator: th.Generator | None = None
    ) -> th.Tensor:
        if mode == "mean":
            return self.mode(params)
        assert generator is not None, "generator_action='sample' needs a generator"
        return self.sample(params, generator)

    def agreement(self, predicted: th.Tensor, target: th.Tensor) -> tuple[str, float]:
        # Mean absolute difference in [-1, 1] units (0 is perfect, 2 the worst).
        return "mae", float((predicted - target).abs().mean())


def make_action_head(space: spaces.Space, **kwargs: Any) -> ActionHead:
    """The :class:`ActionHead` of ``space`` (``kwargs``: ``squash`` for a ``Box``).

    Raises:
        TypeError: for a space other than ``Discrete`` or ``Box`` (or a non-float ``Box``).
        ValueError: for a ``Box`` with NaN or infinite bounds.
    """
    check_action_space(space)
    if isinstance(space, spaces.Discrete):
        if kwargs.get("squash"):
            raise ValueError("squash_output=True needs a Box action space")
        return CategoricalHead(space)
    return GaussianHead(space, **kwargs)
