"""Neural networks of the LfO family: inverse dynamics, forward model (generator), discriminator.

Default sizes follow the SAIL paper (Section V-A). The paper's "self-attention" modules act on
a sequence of length one: the softmax over a single key is always 1, so each module reduces to
its value projection added to its input through a learned gate that starts at zero. We
implement exactly that, under its honest name, :class:`GatedResidualLinear`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence


class GatedResidualLinear(nn.Module):
    """``y = x + g * W x`` with a learned scalar gate ``g`` initialised at 0.

    This is what a self-attention block over a sequence of length one computes (softmax of a
    single score is 1, so attention returns the value projection ``W x``).

    Args:
        dim: input and output width.
    """

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.linear = nn.Linear(dim, dim)
        self.gate = nn.Parameter(th.zeros(1))

    def reset_parameters(self) -> None:
        """The gate back to 0 (``linear`` resets itself)."""
        nn.init.zeros_(self.gate)

    def forward(self, x: th.Tensor) -> th.Tensor:
        return x + self.gate * self.linear(x)


def orthogonal_init(net: nn.Module, hidden_gain: float = 2**0.5, output_gain: float = 0.01) -> None:
    """Stable-Baselines3's initialisation of a policy MLP (``ActorCriticPolicy(ortho_init=True)``).

    Every ``nn.Linear`` of ``net`` but the last gets orthogonal weights with ``hidden_gain``
    (SB3: ``sqrt(2)``), the last (the action parameters) with ``output_gain`` (SB3: 0.01);
    every bias is zero. The first actions are then close to the distribution's centre and
    small targets are fitted in a few steps (PyTorch's default initialisation leaves a
    1e-3-sized regression target below Adam's noise floor: measured on InvertedPendulum, see
    ``benchmarks/results/bc_loss.md``).

    Args:
        net: the module to initialise in place.
        hidden_gain: gain of the hidden layers.
        output_gain: gain of the output layer.
    """
    linears = [m for m in net.modules() if isinstance(m, nn.Linear)]
    for i, layer in enumerate(linears):
        nn.init.orthogonal_(
            layer.weight, gain=output_gain if i == len(linears) - 1 else hidden_gain
        )
        if layer.bias is not None:
            nn.init.zeros_(layer.bias)


def build_mlp(
    in_dim: int,
    net_arch: Sequence[int],
    out_dim: int,
    *,
    activation_fn: type[nn.Module] = nn.ReLU,
    gated_residual: bool = False,
    layer_norm: bool = False,
) -> nn.Sequential:
    """An MLP ``in_dim -> net_arch... -> out_dim``.

    Args:
        in_dim: input width.
        net_arch: hidden layer widths.
        out_dim: output width.
        activation_fn: activation class after each hidden layer.
        gated_residual: add a :class:`GatedResidualLinear` after each hidden layer (the paper's
            "self-attention" module).
        layer_norm: add a ``LayerNorm`` after each hidden layer (the paper's M).
    """
    layers: list[nn.Module] = []
    last = in_dim
    for width in net_arch:
        layers += [nn.Linear(last, width), activation_fn()]
        if gated_residual:
            layers.append(GatedResidualLinear(width))
        if layer_norm:
            layers.append(nn.LayerNorm(width))
        last = width
    layers.append(nn.Linear(last, out_dim))
    return nn.Sequential(*layers)


class Normalizer(nn.Module):
    """Fixed per-feature standardisation ``(x - mean) / std``, stored in the state dict.

    Statistics are set once from data (:meth:`fit`) and saved with the model, so a loaded model
    predicts without the data it was fitted on.

    Args:
        dim: number of features.
    """

    mean: th.Tensor
    std: th.Tensor
    fitted: th.Tensor

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.register_buffer("mean", th.zeros(dim))
        self.register_buffer("std", th.ones(dim))
        self.register_buffer("fitted", th.zeros((), dtype=th.bool))

    @th.no_grad()
    def fit(self, data: np.ndarray | th.Tensor) -> None:
        """Set the statistics from ``data`` of shape (N, dim); constant features get std 1."""
        x = th.as_tensor(data, dtype=th.float32, device=self.mean.device)
        std = x.std(dim=0, unbiased=False) if len(x) > 1 else th.ones_like(self.std)
        self.mean.copy_(x.mean(dim=0))
        self.std.copy_(th.where(std > 1e-6, std, th.ones_like(std)))
        self.fitted.fill_(True)

    @th.no_grad()
    def set_identity(self) -> None:
        """Mark the statistics as set to mean 0 and std 1: the input passes unchanged."""
        self.mean.zero_()
        self.std.fill_(1.0)
        self.fitted.fill_(True)

    def forward(self, x: th.Tensor) -> th.Tensor:
        return (x - self.mean) / self.std

    def inverse(self, z: th.Tensor) -> th.Tensor:
        """Undo the standardisation."""
        return z * self.std + self.mean


class InverseDynamicsModel(nn.Module):
    """M(s_t, s_t+1): parameters of the distribution of the action that caused the transition.

    Its output is read by an :class:`~sail_sb3.common.actions.ActionHead` (logits for
    ``Discrete``, mean and log-std for ``Box``).

    Vector observations: the input is ``[s_t, s_t+1 - s_t]``, each part standardised with
    statistics of the random interaction data (``input_mode="delta"``, the default), or
    ``[s_t, s_t+1]`` (``input_mode="concat"``).

    Image observations (``encoder`` given): both frames go through the same CNN ``encoder``
    (a siamese encoder phi, as in ICM's inverse model, Pathak et al. 2017) and the MLP reads
    ``[phi(s_t), phi(s_t+1) - phi(s_t)]`` (or ``[phi(s_t), phi(s_t+1)]``). phi is trained by
    M's loss only; :meth:`encode` gives the state features that SAIL's generator and
    discriminator work on for images (features shaped by what actions change, so G cannot
    collapse them to a constant).

    Args:
        obs_dim: flattened observation size (the encoder's ``features_dim`` when ``encoder``
            is given).
        out_dim: width of the distribution parameters (``ActionHead.param_dim``).
        net_arch: hidden layer widths (paper: two layers of 32).
        activation_fn: activation class.
        gated_residual: the paper's "self-attention" modules (see :class:`GatedResidualLinear`).
        layer_norm: the paper's LayerNorm layers.
        input_mode: ``"delta"`` or ``"concat"``.
        encoder: a features extractor for image observations (e.g. SB3's ``NatureCNN``, which
            takes pixels in ``[0, 1]``); ``None`` for vector observations.
    """

    def __init__(
        self,
        obs_dim: int,
        out_dim: int,
        *,
        net_arch: Sequence[int] = (32, 32),
        activation_fn: type[nn.Module] = nn.ReLU,
        gated_residual: bool = True,
        layer_norm: bool = True,
        input_mode: str = "delta",
        encoder: BaseFeaturesExtractor | None = None,
    ) -> None:
        super().__init__()
        if input_mode not in ("delta", "concat"):
            raise ValueError(f"input_mode must be 'delta' or 'concat', got {input_mode!r}")
        self.input_mode = input_mode
        self.encoder = encoder
        if encoder is not None:
            obs_dim = encoder.features_dim
        self.features_dim = obs_dim
        self.obs_norm = Normalizer(obs_dim)
        self.second_norm = Normalizer(obs_dim)
        self.net = build_mlp(
            2 * obs_dim,
            net_arch,
            out_dim,
            activation_fn=activation_fn,
            gated_residual=gated_residual,
            layer_norm=layer_norm,
        )

    def _second(self, obs: th.Tensor, next_obs: th.Tensor) -> th.Tensor:
        return next_obs - obs if self.input_mode == "delta" else next_obs

    def encode(self, obs: th.Tensor) -> th.Tensor:
        """State features: phi(s) for images (``uint8`` frames scaled to ``[0, 1]``), the
        flattened float state for vectors."""
        if self.encoder is None:
            return obs.float().reshape(len(obs), -1)
        return self.encoder(obs.float() / 255.0)

    def fit_normalizers(self, obs: np.ndarray, next_obs: np.ndarray) -> None:
        """Set input statistics from (random-policy) transitions (vectors only: an image
        encoder's features change as it learns, so they are not standardised)."""
        if self.encoder is not None:
            return
        o, n = th.as_tensor(obs, dtype=th.float32), th.as_tensor(next_obs, dtype=th.float32)
        self.obs_norm.fit(o)
        self.second_norm.fit(self._second(o, n))

    def forward(self, obs: th.Tensor, next_obs: th.Tensor) -> th.Tensor:
        if self.encoder is not None:
            f, f_next = self.encode(obs), self.encode(next_obs)
            return self.net(th.cat([f, self._second(f, f_next)], dim=-1))
        x = th.cat([self.obs_norm(obs), self.second_norm(self._second(obs, next_obs))], dim=-1)
        return self.net(x)


class ForwardModel(nn.Module):
    """The generator G(s_t, a) -> s_t+1: a forward dynamics model.

    ``a`` is an action encoded by an :class:`~sail_sb3.common.actions.ActionHead` (a one-hot
    or the policy's straight-through action for ``Discrete``; the action in ``[-1, 1]`` units
    for ``Box``). G predicts the standardised state change; :meth:`loss` is the MSE
    in that standardised space (the paper writes its Eq. 2 as a cross-entropy, which is not
    defined for real-valued states; MSE is its natural regression counterpart).

    For image observations G works on M's encoder features, whose scale drifts as M learns:
    there (``standardize=False``) no statistics are fitted and :meth:`loss` is the MSE of the
    change divided by the batch's variance of the true change (a normalised MSE, about 1 for
    a G that predicts no change), so G's weight in pi's update does not depend on the scale
    of the features.

    Args:
        obs_dim: flattened observation size (or feature width).
        action_dim: width of an encoded action (``ActionHead.encoding_dim``).
        net_arch: hidden layer widths; ``None`` gives the paper's two layers of
            ``2 * (obs_dim + 1)``.
        activation_fn: activation class.
        standardize: fit fixed input/output standardisations on random-phase data (vector
            states); ``False``: the normalised MSE above (image features).
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        *,
        net_arch: Sequence[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        standardize: bool = True,
    ) -> None:
        super().__init__()
        if net_arch is None:
            net_arch = (2 * (obs_dim + 1),) * 2
        self.standardize = bool(standardize)
        self.obs_norm = Normalizer(obs_dim)
        self.delta_norm = Normalizer(obs_dim)
        self.net = build_mlp(obs_dim + action_dim, net_arch, obs_dim, activation_fn=activation_fn)

    def fit_normalizers(self, obs: np.ndarray, next_obs: np.ndarray) -> None:
        """Set input and output statistics from (random-policy) transitions."""
        self.obs_norm.fit(obs)
        self.delta_norm.fit(np.asarray(next_obs) - np.asarray(obs))

    def predict_delta(self, obs: th.Tensor, action: th.Tensor) -> th.Tensor:
        """Standardised predicted change ``(s_t+1 - s_t - mean) / std``."""
        return self.net(th.cat([self.obs_norm(obs), action], dim=-1))

    def forward(self, obs: th.Tensor, action: th.Tensor) -> th.Tensor:
        """Predicted next state, in observation units."""
        return obs + self.delta_norm.inverse(self.predict_delta(obs, action))

    def loss(self, obs: th.Tensor, action: th.Tensor, next_obs: th.Tensor) -> th.Tensor:
        """MSE between predicted and observed next states, in standardised delta space."""
        target = self.delta_norm(next_obs - obs)
        mse = ((self.predict_delta(obs, action) - target) ** 2).mean()
        if self.standardize:
            return mse
        return mse / (target.var(dim=0, unbiased=False).mean().detach() + 1e-8)


class SequenceDiscriminator(nn.Module):
    """D over state sequences: logit that a sequence comes from the teacher.

    An LSTM (paper: 2 layers x 32, dropout 0.5) reads the standardised states; a linear head on
    the last valid step's hidden state gives the logit. Padded steps are packed away, so padding
    never reaches the LSTM nor the loss.

    Args:
        obs_dim: flattened observation size.
        hidden_size: LSTM width.
        num_layers: LSTM layers.
        dropout: dropout between LSTM layers.
    """

    def __init__(
        self, obs_dim: int, *, hidden_size: int = 32, num_layers: int = 2, dropout: float = 0.5
    ) -> None:
        super().__init__()
        self.obs_norm = Normalizer(obs_dim)
        self.lstm = nn.LSTM(
            obs_dim,
            hidden_size,
            num_layers=num_layers,
            batch_first=True,
            dropout=dropout if num_layers > 1 else 0.0,
        )
        self.head = nn.Linear(hidden_size, 1)

    def forward(self, seqs: th.Tensor, lengths: th.Tensor) -> th.Tensor:
        """Logits of shape (B,) for padded sequences (B, L, obs_dim) of the given lengths."""
        packed = pack_padded_sequence(
            self.obs_norm(seqs), lengths.cpu(), batch_first=True, enforce_sorted=False
        )
        _, (h_n, _) = self.lstm(packed)
        return self.head(h_n[-1]).squeeze(-1)
