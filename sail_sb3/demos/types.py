"""The containers: :class:`Trajectory` (one episode) and :class:`StateDemonstrations` (the
validated observation-only view every LfO algorithm consumes)."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from sail_sb3.demos.errors import DemonstrationError
from sail_sb3.demos.npz import _Record, _write_npz
from sail_sb3.demos.validation import _validate


@dataclasses.dataclass(frozen=True, eq=False)
class Trajectory:
    """One episode, with ``imitation``'s field names; used where ``imitation`` is not installed.

    Equality is identity (numpy fields make ``==`` ambiguous); compare fields with numpy.

    Attributes:
        obs: observations, shape ``(T + 1, *obs_shape)``.
        acts: actions, shape ``(T, *act_shape)``, or ``None`` for observation-only data.
        infos: array of ``T`` info dicts, or ``None``.
        terminal: whether the episode ends in a terminal state (``False``: truncated).
        rews: rewards, shape ``(T,)``, float, or ``None``.
    """

    obs: np.ndarray
    acts: np.ndarray | None = None
    infos: np.ndarray | None = None
    terminal: bool = True
    rews: np.ndarray | None = None

    def __post_init__(self) -> None:
        """Check that ``acts``, ``infos`` and ``rews`` have one entry per transition.

        Raises:
            DemonstrationError: on fewer than 2 observations or mismatched lengths.
        """
        if np.ndim(self.obs) == 0:
            raise DemonstrationError(
                "Trajectory.obs must be an array of shape (T+1, *obs_shape), got a 0-d value"
            )
        n_obs = len(self.obs)
        if n_obs < 2:
            raise DemonstrationError(
                f"Trajectory.obs needs at least 2 observations (one transition), got {n_obs}"
            )
        n = n_obs - 1
        for name in ("acts", "infos", "rews"):
            value = getattr(self, name)
            if value is not None and len(value) != n:
                raise DemonstrationError(
                    f"Trajectory.{name} must have one entry per transition: expected length "
                    f"{n} (len(obs) - 1), got {len(value)}"
                )
        if self.rews is not None:
            rews = np.asarray(self.rews)
            if rews.shape != (n,) or not np.issubdtype(rews.dtype, np.floating):
                raise DemonstrationError(
                    f"Trajectory.rews must be a float array of shape ({n},), got shape "
                    f"{rews.shape} and dtype {rews.dtype}"
                )
        if not isinstance(self.terminal, bool | np.bool_):
            raise DemonstrationError(
                f"Trajectory.terminal must be a bool, got {type(self.terminal).__name__}"
            )

    def __len__(self) -> int:
        """Number of transitions ``T``."""
        return len(self.obs) - 1


@dataclasses.dataclass(frozen=True, eq=False)
class StateDemonstrations:
    """Validated observation-only demonstrations, the input of every LfO algorithm.

    Build it with :func:`load_demonstrations`; constructing it directly validates too (lists are
    accepted and stored as tuples). Equality is identity.

    Attributes:
        observations: one array per trajectory, shape ``(T_i + 1, *obs_shape)``, all with the
            same ``obs_shape`` and dtype (``observation_space.dtype`` when loaded with a space,
            e.g. float32 for Box float spaces), finite.
        terminal: per trajectory, whether it ends in a terminal state (``False``: truncated).

    Raises:
        DemonstrationError: if the data is malformed (see :func:`load_demonstrations`).
    """

    observations: tuple[np.ndarray, ...]
    terminal: tuple[bool, ...]

    def __post_init__(self) -> None:
        """Validate the fields and store them as tuples."""
        observations, terminal = _validate(list(self.observations), self.terminal, None)
        object.__setattr__(self, "observations", observations)
        object.__setattr__(self, "terminal", terminal)

    @property
    def n_trajectories(self) -> int:
        """Number of trajectories."""
        return len(self.observations)

    @property
    def n_transitions(self) -> int:
        """Number of ``(obs, next_obs)`` transitions, ``sum_i T_i``."""
        return sum(len(o) - 1 for o in self.observations)

    @property
    def obs_shape(self) -> tuple[int, ...]:
        """Shape of one observation."""
        return tuple(self.observations[0].shape[1:])

    def transitions(self) -> tuple[np.ndarray, np.ndarray]:
        """All ``(obs, next_obs)`` pairs, never across trajectory borders.

        Returns:
            ``(obs, next_obs)``, each of shape ``(n_transitions, *obs_shape)``; row ``k`` of
            ``next_obs`` is the observation that followed row ``k`` of ``obs``.
        """
        obs = np.concatenate([o[:-1] for o in self.observations], axis=0)
        next_obs = np.concatenate([o[1:] for o in self.observations], axis=0)
        return obs, next_obs

    def save_npz(self, path: str | os.PathLike[str]) -> Path:
        """Write these demonstrations as an ``.npz`` file (see the package docstring).

        Args:
            path: destination file; written exactly there (no suffix is added); parent folders
                are created.

        Returns:
            The path written.
        """
        return _write_npz(
            Path(path),
            [
                _Record(o, None, None, t)
                for o, t in zip(self.observations, self.terminal, strict=True)
            ],
        )
