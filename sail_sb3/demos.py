"""Demonstrations for learning from observation (LfO).

LfO algorithms never read the teacher's actions: what they consume is a
:class:`StateDemonstrations`, the validated observation-only view built by
:func:`load_demonstrations` from any of the accepted sources:

* an existing :class:`StateDemonstrations`;
* a sequence of trajectories: ``imitation``'s ``Trajectory`` / ``TrajectoryWithRew`` or this
  module's :class:`Trajectory` (for example the output of :func:`collect_trajectories` or
  :func:`observation_only`);
* ``imitation``'s ``Transitions`` (split into trajectories at ``dones``);
* a path to a directory written by ``imitation.data.serialize.save`` (HuggingFace ``datasets``
  format; needs ``imitation``) or to an ``.npz`` file in the format below;
* a sequence of per-episode observation arrays, each ``(T_i + 1, *obs_shape)`` (observation-only
  input, e.g. video frames turned into vectors); such episodes count as terminal.

Every input is checked, and a bad one raises :class:`DemonstrationError` naming the problem.
Nothing is silently dropped, reshaped or cast: the only conversion is the ``same_kind`` cast of
the observations to ``observation_space.dtype`` when a space is given (e.g. float64 to float32).
Without a space, observations keep their dtype.

The core works without ``imitation``; everything ``imitation``-specific is imported lazily.

``.npz`` format
---------------
Written by :func:`save_demonstrations` (``format="npz"``) and
:meth:`StateDemonstrations.save_npz`:

* ``obs``: the observations of all trajectories concatenated along axis 0,
  shape ``(sum_i (T_i + 1), *obs_shape)``;
* ``lengths``: int array, the number of *observations* ``T_i + 1`` of each trajectory;
* ``terminal`` (optional, default all ``True``): bool array, one flag per trajectory: whether
  it ends in a terminal state (``False``: truncated);
* ``acts`` (optional): the actions concatenated along axis 0, ``sum_i T_i`` rows;
* ``rews`` (optional): the rewards concatenated, ``sum_i T_i`` values.

``infos`` are not stored. :func:`load_demonstrations` also reads

* an ``.npz`` holding ``obs`` alone (no ``lengths``): a single trajectory;
* an ``.npz`` holding only per-episode arrays named ``obs_0, obs_1, ...`` or ``arr_0, arr_1,
  ...`` (what ``np.savez(path, *episodes)`` writes): one trajectory per array, in numeric order;
* ``imitation``'s legacy ``.npz`` (``obs`` with ``indices``).
"""

from __future__ import annotations

import dataclasses
import os
import re
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np

from sail_sb3.common.compat import imitation_available, resolve_env_id
from sail_sb3.evaluation import EVAL_SEED

__all__ = [
    "DemonstrationError",
    "StateDemonstrations",
    "Trajectory",
    "collect_trajectories",
    "load_demonstrations",
    "observation_only",
    "save_demonstrations",
]

#: Human-readable list of what :func:`load_demonstrations` accepts, for error messages.
ACCEPTED_SOURCES = (
    "a StateDemonstrations; a sequence of imitation Trajectory/TrajectoryWithRew or "
    "sail_sb3.demos.Trajectory objects; imitation Transitions; a path (str or PathLike) to a "
    "directory saved by imitation.data.serialize.save or to an .npz file; a sequence of "
    "per-episode observation arrays of shape (T+1, *obs_shape)"
)

#: File formats :func:`load_demonstrations` reads, for error messages.
ACCEPTED_FILES = (
    "an .npz file with an 'obs' array (and 'lengths'), an .npz of per-episode arrays "
    "('obs_0', 'obs_1', ... or 'arr_0', 'arr_1', ...), or a directory written by "
    "imitation.data.serialize.save"
)

_IMITATION_HINT = "install it with `pip install sail-sb3[imitation]`"

_EPISODE_KEY = re.compile(r"^(obs|arr)_(\d+)$")


class DemonstrationError(ValueError):
    """Demonstrations are malformed: the message names the argument, trajectory and problem."""


# --------------------------------------------------------------------------------------------
# Containers
# --------------------------------------------------------------------------------------------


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
        """Write these demonstrations as an ``.npz`` file (see the module docstring).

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


@dataclasses.dataclass(frozen=True)
class _Record:
    """One trajectory's fields as extracted for saving."""

    obs: np.ndarray
    acts: np.ndarray | None
    rews: np.ndarray | None
    terminal: bool
    infos: Any = None
    original: Any = None


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def _is_real_numeric(dtype: np.dtype) -> bool:
    return bool(np.issubdtype(dtype, np.integer) or np.issubdtype(dtype, np.floating))


def _is_dict_obs(obs: Any) -> bool:
    return isinstance(obs, Mapping) or (hasattr(obs, "unwrap") and hasattr(obs, "dict_len"))


def _check_space(observation_space: Any) -> gym.spaces.Box | None:
    if observation_space is None:
        return None
    if not isinstance(observation_space, gym.spaces.Space):
        raise TypeError(
            "observation_space must be a gymnasium.spaces.Space or None, got "
            f"{type(observation_space).__name__}"
        )
    if not isinstance(observation_space, gym.spaces.Box):
        raise DemonstrationError(
            f"observation_space is {observation_space!r}: only Box observations are supported"
        )
    return observation_space


def _as_array(obs: Any, index: int) -> np.ndarray:
    if _is_dict_obs(obs):
        raise DemonstrationError(
            f"trajectory {index} has dict observations: only Box observations are supported"
        )
    try:
        return np.asarray(obs)
    except (ValueError, TypeError) as exc:
        raise DemonstrationError(
            f"trajectory {index}: its observations do not form one array of shape "
            f"(T+1, *obs_shape) ({exc})"
        ) from exc


def _as_terminal(value: Any, index: int) -> bool:
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if not isinstance(value, bool | np.bool_):
        raise DemonstrationError(
            f"terminal flag of trajectory {index} must be a bool, got {value!r} "
            f"({type(value).__name__})"
        )
    return bool(value)


def _validate(
    observations: Sequence[Any],
    terminal: Sequence[Any],
    space: gym.spaces.Box | None,
) -> tuple[tuple[np.ndarray, ...], tuple[bool, ...]]:
    """Check per-trajectory observation arrays; cast to ``space.dtype`` when a space is given."""
    if len(observations) == 0:
        raise DemonstrationError("no trajectories: the demonstrations are empty")
    if isinstance(terminal, np.ndarray):
        terminal = list(terminal)
    if len(terminal) != len(observations):
        raise DemonstrationError(
            f"terminal must have one flag per trajectory: expected {len(observations)}, got "
            f"{len(terminal)}"
        )
    flags = tuple(_as_terminal(t, i) for i, t in enumerate(terminal))
    arrays: list[np.ndarray] = []
    ref_shape: tuple[int, ...] | None = None
    ref_dtype: np.dtype | None = None
    for i, raw in enumerate(observations):
        arr = _as_array(raw, i)
        if not _is_real_numeric(arr.dtype):
            raise DemonstrationError(
                f"trajectory {i} has observations of dtype {arr.dtype}: expected a real numeric "
                "(integer or floating) dtype"
            )
        if arr.ndim == 0:
            raise DemonstrationError(
                f"trajectory {i} is a 0-d array: expected shape (T+1, *obs_shape)"
            )
        if len(arr) < 2:
            raise DemonstrationError(
                f"trajectory {i} has {len(arr)} observation(s): at least 2 are needed "
                "(one transition)"
            )
        shape = tuple(arr.shape[1:])
        if 0 in shape:
            raise DemonstrationError(
                f"trajectory {i} has empty observations of shape {shape}: every observation "
                "needs at least one value"
            )
        if ref_shape is None:
            ref_shape, ref_dtype = shape, arr.dtype
        elif shape != ref_shape:
            raise DemonstrationError(
                f"trajectory {i} has observation shape {shape}, expected {ref_shape} "
                "(the shape of trajectory 0)"
            )
        if space is not None:
            if shape != tuple(space.shape):
                raise DemonstrationError(
                    f"trajectory {i} has observation shape {shape}, but observation_space.shape "
                    f"is {tuple(space.shape)}"
                )
            if not np.can_cast(arr.dtype, space.dtype, casting="same_kind"):
                raise DemonstrationError(
                    f"trajectory {i} has observations of dtype {arr.dtype}, which cannot be cast "
                    f"to observation_space.dtype {space.dtype} (same_kind casting)"
                )
            with np.errstate(all="ignore"):
                arr = arr.astype(space.dtype, copy=False)
        elif arr.dtype != ref_dtype:
            raise DemonstrationError(
                f"trajectory {i} has observations of dtype {arr.dtype}, expected {ref_dtype} "
                "(the dtype of trajectory 0); pass observation_space to cast them to its dtype"
            )
        if np.issubdtype(arr.dtype, np.inexact):
            bad = ~np.isfinite(arr)
            if bad.any():
                t = int(np.argwhere(bad)[0][0])
                value = arr.reshape(len(arr), -1)[t][bad.reshape(len(arr), -1)[t]][0]
                cast_note = "" if space is None else f" (after casting to {space.dtype})"
                raise DemonstrationError(
                    f"trajectory {i} contains a non-finite value ({value}) at time step {t}"
                    f"{cast_note}"
                )
        arrays.append(arr)
    return tuple(arrays), flags


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------


def _is_trajectory_like(obj: Any) -> bool:
    return hasattr(obj, "obs") and hasattr(obj, "terminal")


def _imitation_types() -> Any:
    """``imitation.data.types`` or ``None`` when imitation is not installed."""
    if not imitation_available():
        return None
    from imitation.data import types

    return types


def load_demonstrations(
    source: Any,
    *,
    observation_space: gym.spaces.Space | None = None,
    action_space: gym.spaces.Space | None = None,
) -> StateDemonstrations:
    """Validated observation-only demonstrations from any accepted source.

    Args:
        source: a :class:`StateDemonstrations`; a sequence of ``imitation`` ``Trajectory`` /
            ``TrajectoryWithRew`` or :class:`Trajectory` objects; ``imitation`` ``Transitions``
            (in trajectory order; split at ``dones``, a trailing segment without ``done`` is a
            truncated trajectory); a path (``str`` or ``PathLike``) to an ``.npz`` file (see the
            module docstring) or to a directory saved by ``imitation.data.serialize.save``; or a
            sequence of per-episode observation arrays of shape ``(T_i + 1, *obs_shape)``
            (counted as terminal episodes). A bare ``np.ndarray`` is refused as ambiguous: wrap
            one episode as ``[obs]``.
        observation_space: when given, a ``Box`` the observations must match: same shape, and a
            numeric dtype castable to its dtype with ``same_kind`` casting (they are cast).
        action_space: when given, the source's actions are checked too, for code that uses
            them (LfO algorithms never do, and do not pass it): every trajectory must carry
            one action per transition that belongs to this space. Checked for sequences of
            trajectories and ``.npz`` files; other sources carry no actions.

    Returns:
        The :class:`StateDemonstrations`.

    Raises:
        DemonstrationError: on malformed data: no trajectories, a trajectory with fewer than 2
            observations, NaN or inf, mixed shapes or dtypes, a shape or dtype not matching
            ``observation_space``, a non-Box ``observation_space``, ``Transitions`` not in
            trajectory order, a file that is not a demonstrations dataset, or (with
            ``action_space``) missing actions or actions outside ``action_space``.
        FileNotFoundError: if ``source`` is a path that does not exist.
        ImportError: if ``source`` is an ``imitation`` directory and ``imitation`` (or its
            ``datasets`` backend) cannot be imported.
        TypeError: if ``source`` (or ``observation_space``) has an unsupported type.
    """
    space = _check_space(observation_space)
    observations: Sequence[Any]
    terminal: Sequence[Any]
    if isinstance(source, StateDemonstrations):
        observations, terminal = source.observations, source.terminal
    elif isinstance(source, str | os.PathLike):
        observations, terminal = _read_path(source)
    elif isinstance(source, np.ndarray):
        raise TypeError(
            "a bare np.ndarray is ambiguous as demonstrations: pass [obs] for one episode of shape "
            f"(T+1, *obs_shape) or list(array) for stacked episodes. Accepted: {ACCEPTED_SOURCES}"
        )
    elif _is_transitions_like(source):
        observations, terminal = _split_transitions(source)
    elif isinstance(source, Sequence) and not isinstance(source, bytes | bytearray):
        observations, terminal = _from_sequence(source)
    else:
        raise TypeError(
            f"unsupported demonstrations source of type {type(source).__name__}. Accepted: "
            f"{ACCEPTED_SOURCES}"
        )
    arrays, flags = _validate(observations, terminal, space)
    if action_space is not None:
        _check_actions(_actions_of(source), [len(o) - 1 for o in arrays], action_space)
    return StateDemonstrations(observations=arrays, terminal=flags)


def _actions_of(source: Any) -> list[Any]:
    """Per-trajectory actions of a source (``None`` where a trajectory has none)."""
    if isinstance(source, str | os.PathLike) and Path(os.fspath(source)).is_file():
        with np.load(os.fspath(source), allow_pickle=False) as data:
            if "acts" not in data.files:
                return [None] * (len(data["lengths"]) if "lengths" in data.files else 1)
            acts = np.asarray(data["acts"])
            if "lengths" not in data.files:
                return [acts]
            bounds = np.cumsum(np.asarray(data["lengths"]) - 1)[:-1]
            return list(np.split(acts, bounds))
    if isinstance(source, Sequence) and not isinstance(source, str | bytes | bytearray):
        return [getattr(item, "acts", None) for item in source]
    raise DemonstrationError(
        f"action_space was given, but a {type(source).__name__} source carries no actions to "
        "check: pass trajectories or an .npz file with 'acts'"
    )


def _check_actions(actions: list[Any], n_transitions: list[int], space: gym.spaces.Space) -> None:
    for i, (acts, n) in enumerate(zip(actions, n_transitions, strict=True)):
        if acts is None:
            raise DemonstrationError(f"trajectory {i} has no actions, but action_space was given")
        arr = np.asarray(acts)
        if np.issubdtype(arr.dtype, np.floating) and arr.size and np.isnan(arr).all():
            raise DemonstrationError(
                f"trajectory {i} has only NaN placeholder actions (observation-only data), but "
                "action_space was given"
            )
        expected = (n, *(space.shape or ()))
        if arr.shape != expected:
            raise DemonstrationError(
                f"trajectory {i}: actions of shape {arr.shape}, expected {expected} (one action "
                f"of shape {space.shape} per transition, for action_space {space})"
            )
        t = _first_outside(arr, space)
        if t is not None:
            raise DemonstrationError(
                f"trajectory {i}, step {t}: action {arr[t]!r} is not in action_space {space}"
            )


def _first_outside(actions: np.ndarray, space: gym.spaces.Space) -> int | None:
    """Index of the first action not in ``space``, or ``None``."""
    if isinstance(space, gym.spaces.Discrete):
        if not np.issubdtype(actions.dtype, np.number) or np.issubdtype(
            actions.dtype, np.complexfloating
        ):
            return 0 if len(actions) else None
        a = actions.astype(np.float64)
        ok = np.isfinite(a) & (a == np.round(a)) & (a >= space.start) & (a < space.start + space.n)
        bad = np.flatnonzero(~ok)
        return int(bad[0]) if len(bad) else None
    for t, action in enumerate(actions):
        try:
            inside = space.contains(
                np.asarray(action, dtype=space.dtype) if space.dtype else action
            )
        except (TypeError, ValueError):
            inside = False
        if not inside:
            return t
    return None


def _from_sequence(source: Sequence[Any]) -> tuple[list[Any], list[Any]]:
    observations: list[Any] = []
    terminal: list[Any] = []
    for i in range(len(source)):
        item = source[i]
        if _is_trajectory_like(item):
            observations.append(item.obs)
            terminal.append(item.terminal)
        else:
            observations.append(item)
            terminal.append(True)
    return observations, terminal


def _is_transitions_like(source: Any) -> bool:
    types = _imitation_types()
    if types is None:
        return False
    if isinstance(source, types.Transitions):
        return True
    if isinstance(source, types.TransitionsMinimal):
        raise TypeError(
            f"{type(source).__name__} has no next_obs and cannot be split into trajectories: "
            f"pass imitation Transitions or the trajectories. Accepted: {ACCEPTED_SOURCES}"
        )
    return False


def _split_transitions(transitions: Any) -> tuple[list[np.ndarray], list[bool]]:
    if _is_dict_obs(transitions.obs):
        raise DemonstrationError(
            "Transitions have dict observations: only Box observations are supported"
        )
    obs = np.asarray(transitions.obs)
    next_obs = np.asarray(transitions.next_obs)
    dones = np.asarray(transitions.dones, dtype=bool)
    n = len(obs)
    if n == 0:
        raise DemonstrationError("no trajectories: the Transitions are empty")
    if obs.shape != next_obs.shape or dones.shape != (n,):
        raise DemonstrationError(
            f"Transitions fields disagree: obs {obs.shape}, next_obs {next_obs.shape}, dones "
            f"{dones.shape}"
        )
    if not (_is_real_numeric(obs.dtype) and _is_real_numeric(next_obs.dtype)):
        raise DemonstrationError(
            f"Transitions observations have dtype {obs.dtype}/{next_obs.dtype}: expected a real "
            "numeric (integer or floating) dtype"
        )
    if n > 1:
        a, b = next_obs[:-1].reshape(n - 1, -1), obs[1:].reshape(n - 1, -1)
        differ = a != b
        if np.issubdtype(a.dtype, np.inexact) and np.issubdtype(b.dtype, np.inexact):
            differ &= ~(np.isnan(a) & np.isnan(b))
        broken = differ.any(axis=1) & ~dones[:-1]
        if broken.any():
            i = int(np.flatnonzero(broken)[0])
            raise DemonstrationError(
                f"the transitions are not in trajectory order: dones[{i}] is False but "
                f"next_obs[{i}] != obs[{i + 1}]. (Flattened truncated episodes look like this "
                "too, as dones only marks terminal ends: pass the trajectories instead.)"
            )
    observations: list[np.ndarray] = []
    terminal: list[bool] = []
    start = 0
    for end in np.flatnonzero(dones):
        observations.append(np.concatenate([obs[start : end + 1], next_obs[end : end + 1]]))
        terminal.append(True)
        start = int(end) + 1
    if start < n:
        observations.append(np.concatenate([obs[start:], next_obs[n - 1 :]]))
        terminal.append(False)
    return observations, terminal


def _read_path(path: str | os.PathLike[str]) -> tuple[list[np.ndarray], list[Any]]:
    p = Path(os.fspath(path))
    if not p.exists():
        raise FileNotFoundError(f"demonstrations path {str(p)!r} does not exist")
    if p.is_dir():
        return _read_imitation_dir(p)
    return _read_npz(p)


def _not_a_dataset(p: Path, why: str) -> DemonstrationError:
    return DemonstrationError(
        f"{str(p)!r} is not a demonstrations dataset ({why}). Accepted formats: {ACCEPTED_FILES}"
    )


def _read_npz(p: Path) -> tuple[list[np.ndarray], list[Any]]:
    try:
        data = np.load(p, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise _not_a_dataset(p, f"cannot be read as .npz: {exc}") from exc
    if isinstance(data, np.ndarray):
        raise _not_a_dataset(p, "it holds a single .npy array, not an .npz archive")
    with data:
        keys = list(data.files)

        def get(key: str) -> np.ndarray:
            try:
                return np.asarray(data[key])
            except (ValueError, OSError, zipfile.BadZipFile) as exc:
                raise _not_a_dataset(p, f"array {key!r} cannot be read: {exc}") from exc

        if "obs" in keys:
            obs = get("obs")
            if obs.ndim == 0:
                raise _not_a_dataset(p, "its 'obs' array is 0-d")
            if "lengths" in keys:
                lengths = get("lengths")
                observations = _split_by_lengths(p, obs, lengths)
            elif "indices" in keys:  # imitation's legacy npz format
                indices = get("indices").astype(np.int64)
                observations = np.split(obs, indices + np.arange(len(indices)) + 1)
            else:
                observations = [obs]
            n_traj = len(observations)
            if "terminal" in keys:
                term = get("terminal")
                if term.shape != (n_traj,) or term.dtype != np.bool_:
                    raise _not_a_dataset(
                        p,
                        f"'terminal' must be a bool array of shape ({n_traj},), got dtype "
                        f"{term.dtype} and shape {term.shape}",
                    )
                terminal: list[Any] = list(term)
            else:
                terminal = [True] * n_traj
            n_transitions = sum(len(o) for o in observations) - n_traj
            for key in ("acts", "rews"):
                if key in keys:
                    got = len(get(key))
                    if got != n_transitions:
                        raise _not_a_dataset(
                            p,
                            f"'{key}' has {got} rows, expected {n_transitions} (one per "
                            "transition)",
                        )
            return observations, terminal
        episodes = [(_EPISODE_KEY.match(k), k) for k in keys]
        if keys and all(m is not None for m, _ in episodes):
            prefixes = {m.group(1) for m, _ in episodes if m is not None}
            if len(prefixes) == 1:
                ordered = sorted(episodes, key=lambda mk: int(mk[0].group(2)) if mk[0] else 0)
                return [get(k) for _, k in ordered], [True] * len(ordered)
        raise _not_a_dataset(p, f"it holds arrays {keys} but no 'obs' array")


def _split_by_lengths(p: Path, obs: np.ndarray, lengths: np.ndarray) -> list[np.ndarray]:
    if lengths.ndim != 1 or not np.issubdtype(lengths.dtype, np.integer):
        raise _not_a_dataset(
            p,
            f"'lengths' must be a 1-d integer array, got dtype {lengths.dtype} and shape "
            f"{lengths.shape}",
        )
    if (lengths < 0).any():
        raise _not_a_dataset(
            p, f"'lengths' has a negative entry at index {int(np.flatnonzero(lengths < 0)[0])}"
        )
    if int(lengths.sum()) != len(obs):
        raise _not_a_dataset(
            p, f"'lengths' sums to {int(lengths.sum())} but 'obs' has {len(obs)} rows"
        )
    if len(lengths) == 0:
        return []
    return np.split(obs, np.cumsum(lengths)[:-1])


def _imitation_serialize(what: str) -> Any:
    """``imitation.data.serialize``, with a clear error when its ``datasets`` backend is broken."""
    try:
        from imitation.data import serialize
    except ImportError as exc:
        raise ImportError(
            f"{what} needs imitation.data.serialize, which failed to import ({exc}); check that "
            "the installed 'datasets' and 'pyarrow' work with the installed numpy"
        ) from exc
    return serialize


def _read_imitation_dir(p: Path) -> tuple[list[np.ndarray], list[Any]]:
    if not imitation_available():
        raise ImportError(
            f"{str(p)!r} is a directory, read as imitation's format, which needs the optional "
            f"'imitation' package: {_IMITATION_HINT}"
        )
    serialize = _imitation_serialize(f"reading {str(p)!r}")
    try:
        trajectories = serialize.load(p)
    except (FileNotFoundError, ValueError, KeyError, OSError) as exc:
        raise _not_a_dataset(
            p, f"not a dataset saved by imitation.data.serialize.save: {exc}"
        ) from exc
    stored_dtype = _stored_obs_dtype(trajectories)
    observations: list[np.ndarray] = []
    terminal: list[Any] = []
    for i in range(len(trajectories)):
        traj = trajectories[i]
        if _is_dict_obs(traj.obs):
            raise DemonstrationError(
                f"trajectory {i} has dict observations: only Box observations are supported"
            )
        obs = np.asarray(traj.obs)
        if stored_dtype is not None and obs.dtype != stored_dtype:
            # HuggingFace hands float32 data back as float64: restore the dtype it was saved in.
            obs = obs.astype(stored_dtype)
        observations.append(obs)
        terminal.append(traj.terminal)
    return observations, terminal


def _stored_obs_dtype(trajectories: Any) -> np.dtype | None:
    """The dtype the observations were saved with, from the dataset's features."""
    try:
        feature = trajectories.dataset.features["obs"]
        while hasattr(feature, "feature"):
            feature = feature.feature
        dtype = np.dtype(feature.dtype)
    except (AttributeError, KeyError, TypeError):
        return None
    return dtype if _is_real_numeric(dtype) else None


# --------------------------------------------------------------------------------------------
# Saving
# --------------------------------------------------------------------------------------------


def _records(trajectories: Any) -> list[_Record]:
    if (
        isinstance(trajectories, Sequence)
        and not isinstance(trajectories, str | bytes)
        and len(trajectories) > 0
        and all(_is_trajectory_like(t) for t in trajectories)
    ):
        items = list(trajectories)
        arrays, flags = _validate([t.obs for t in items], [t.terminal for t in items], None)
        return [
            _Record(
                obs=o,
                acts=None if getattr(t, "acts", None) is None else np.asarray(t.acts),
                rews=None if getattr(t, "rews", None) is None else np.asarray(t.rews),
                terminal=f,
                infos=getattr(t, "infos", None),
                original=t,
            )
            for o, f, t in zip(arrays, flags, items, strict=True)
        ]
    demos = load_demonstrations(trajectories)
    return [
        _Record(o, None, None, t) for o, t in zip(demos.observations, demos.terminal, strict=True)
    ]


def _all_or_none(records: list[_Record], field: str) -> bool:
    present = [getattr(r, field) is not None for r in records]
    if any(present) and not all(present):
        i = present.index(False) if present[0] else present.index(True)
        raise DemonstrationError(
            f"trajectory {i} {'lacks' if present[0] else 'has'} {field} while trajectory 0 "
            f"{'has them' if present[0] else 'does not'}: all trajectories or none must have "
            f"{field}"
        )
    return all(present)


def _write_npz(path: Path, records: list[_Record]) -> Path:
    arrays: dict[str, np.ndarray] = {
        "obs": np.concatenate([r.obs for r in records], axis=0),
        "lengths": np.array([len(r.obs) for r in records], dtype=np.int64),
        "terminal": np.array([r.terminal for r in records], dtype=bool),
    }
    for field in ("acts", "rews"):
        if _all_or_none(records, field):
            parts = [np.asarray(getattr(r, field)) for r in records]
            try:
                joined = np.concatenate(parts, axis=0)
            except ValueError as exc:
                raise DemonstrationError(
                    f"{field} of the trajectories cannot be joined: {exc}"
                ) from exc
            if not _is_real_numeric(joined.dtype) and joined.dtype != np.bool_:
                raise DemonstrationError(
                    f"{field} of dtype {joined.dtype} cannot be stored in .npz (numeric only)"
                )
            arrays[field] = joined
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        np.savez_compressed(f, **arrays)  # type: ignore[arg-type]
    return path


def _write_imitation(path: Path, records: list[_Record]) -> Path:
    from imitation.data import types

    serialize = _imitation_serialize(f"saving {str(path)!r} in imitation's format")
    with_rews = _all_or_none(records, "rews")
    trajectories: list[Any] = []
    for r in records:
        original = r.original
        if isinstance(original, types.TrajectoryWithRew) or (
            isinstance(original, types.Trajectory) and not with_rews
        ):
            trajectories.append(original)
            continue
        acts = r.acts if r.acts is not None else np.full(len(r.obs) - 1, np.nan, np.float32)
        infos = None if r.infos is None else np.asarray(r.infos)
        if with_rews:
            rews = np.asarray(r.rews)
            trajectories.append(types.TrajectoryWithRew(r.obs, acts, infos, r.terminal, rews))
        else:
            trajectories.append(types.Trajectory(r.obs, acts, infos, r.terminal))
    try:
        serialize.save(path, trajectories)
    except (ValueError, TypeError) as exc:
        raise DemonstrationError(
            f"cannot save the trajectories in imitation's format: {exc}"
        ) from exc
    return path


def save_demonstrations(
    trajectories: Any,
    path: str | os.PathLike[str],
    *,
    format: Literal["auto", "npz", "imitation"] = "auto",
) -> Path:
    """Save trajectories as an ``.npz`` file or in ``imitation``'s directory format.

    Args:
        trajectories: a sequence of ``imitation`` or :class:`Trajectory` objects (their
            observations, terminal flags and, if every trajectory has them, actions and rewards
            are stored; ``infos`` only in ``imitation``'s format), or anything
            :func:`load_demonstrations` accepts (observations and terminal flags are stored).
        path: destination: a file for ``npz`` (written exactly there, parents created), a
            directory for ``imitation``.
        format: ``"npz"`` (always available, see the module docstring), ``"imitation"`` (a
            directory written by ``imitation.data.serialize.save``; needs ``imitation``), or
            ``"auto"``: ``npz`` if ``path`` ends with ``.npz``, else ``imitation``. Observation-
            only trajectories get NaN actions in ``imitation``'s format (see
            :func:`observation_only`).

    Returns:
        The path written.

    Raises:
        DemonstrationError: if the trajectories are malformed, or only some have actions or
            rewards.
        ImportError: if the ``imitation`` format is requested and ``imitation`` is missing.
        ValueError: on an unknown ``format``.
    """
    if format not in ("auto", "npz", "imitation"):
        raise ValueError(f"format must be 'auto', 'npz' or 'imitation', got {format!r}")
    p = Path(os.fspath(path))
    if format == "auto":
        format = "npz" if p.suffix.lower() == ".npz" else "imitation"
    if format == "imitation" and not imitation_available():
        raise ImportError(
            f"saving {str(p)!r} in imitation's format needs the optional 'imitation' package: "
            f"{_IMITATION_HINT}, or save to a path ending in .npz"
        )
    records = _records(trajectories)
    if format == "npz":
        return _write_npz(p, records)
    return _write_imitation(p, records)


# --------------------------------------------------------------------------------------------
# Building trajectories
# --------------------------------------------------------------------------------------------


def observation_only(
    observations: Sequence[Any],
    *,
    terminal: bool | Sequence[bool] = True,
) -> list[Any]:
    """Observation-only trajectories (e.g. from videos) in ``imitation``'s trajectory types.

    ``imitation``'s types require actions, so every trajectory gets ``acts`` = a float32 array of
    NaN of length ``T``: code that wrongly trains on these actions fails loudly (NaN losses)
    instead of learning from made-up actions. The same NaN actions are used without
    ``imitation``, so the result looks the same on every stack; ``infos`` and rewards are
    ``None``. :func:`load_demonstrations` and :func:`save_demonstrations` accept the result.

    Args:
        observations: per-episode observation arrays, each ``(T_i + 1, *obs_shape)``, finite,
            real numeric, with one ``obs_shape`` and dtype.
        terminal: whether the episodes end in a terminal state: one flag for all, or one per
            episode.

    Returns:
        A list of ``imitation.data.types.Trajectory`` when ``imitation`` is installed, else of
        :class:`Trajectory`.

    Raises:
        DemonstrationError: on malformed observations or a ``terminal`` of the wrong length.
    """
    if isinstance(observations, np.ndarray) or not isinstance(observations, Sequence):
        raise TypeError(
            "observations must be a sequence of per-episode arrays, got "
            f"{type(observations).__name__} (wrap a single episode as [obs])"
        )
    flags: Sequence[Any]
    if isinstance(terminal, bool | np.bool_):
        flags = [bool(terminal)] * len(observations)
    else:
        flags = terminal
    arrays, checked = _validate(observations, flags, None)
    types = _imitation_types()
    out: list[Any] = []
    for obs, term in zip(arrays, checked, strict=True):
        acts = np.full(len(obs) - 1, np.nan, dtype=np.float32)
        if types is not None:
            out.append(types.Trajectory(obs=obs, acts=acts, infos=None, terminal=term))
        else:
            out.append(Trajectory(obs=obs, acts=acts, infos=None, terminal=term))
    return out


def _act_function(teacher: Any, deterministic: bool) -> Callable[..., tuple[Any, Any]]:
    predict = getattr(teacher, "predict", None)
    if callable(predict):

        def act(obs: np.ndarray, state: Any, episode_start: np.ndarray) -> tuple[Any, Any]:
            return predict(
                obs, state=state, episode_start=episode_start, deterministic=deterministic
            )

        return act
    if callable(teacher):

        def act_plain(obs: np.ndarray, state: Any, episode_start: np.ndarray) -> tuple[Any, Any]:
            return teacher(obs), None

        return act_plain
    raise TypeError(
        "teacher must have SB3's predict() (an SB3 model or policy) or be a callable mapping a "
        f"batch of observations to actions, got {type(teacher).__name__}"
    )


def _single_action(actions: Any, space: gym.spaces.Space) -> Any:
    arr = np.asarray(actions)
    shape = tuple(space.shape) if space.shape is not None else ()
    if arr.shape == (1, *shape):
        return arr[0]
    if arr.shape == shape:
        return arr
    raise ValueError(
        f"teacher returned actions of shape {arr.shape} for a batch of 1 observation: expected "
        f"{(1, *shape)} (action space {space})"
    )


def collect_trajectories(
    teacher: Any,
    env: str | gym.Env,
    n_trajectories: int,
    *,
    seed: int = 0,
    deterministic: bool = True,
    progress_bar: bool = False,
) -> list[Any]:
    """Roll out ``n_trajectories`` complete episodes of ``teacher`` on ``env``.

    Episode ``i`` starts from ``env.reset(seed=seed + i)`` (and ``env.action_space`` is seeded
    with ``seed``), so collection is repeatable for a deterministic teacher and never touches the
    evaluation seeds (:data:`sail_sb3.evaluation.EVAL_SEED` and up). A stochastic SB3 teacher
    (``deterministic=False``) samples with torch's global generator: seed it for repeatability.
    Episodes run until the environment terminates or truncates them (use an env with a time
    limit).

    Args:
        teacher: an SB3 model, an SB3 policy, anything with SB3's
            ``predict(obs, state, episode_start, deterministic)``, or a plain callable mapping a
            batch of observations ``(1, *obs_shape)`` to a batch of actions.
        env: an environment id (resolved with :func:`~sail_sb3.common.compat.resolve_env_id`;
            the env is created and closed here) or a gymnasium ``Env`` (left open).
        n_trajectories: number of episodes, at least 1.
        seed: seed of the first episode, non-negative; ``seed + n_trajectories`` must not
            exceed ``EVAL_SEED``.
        deterministic: passed to ``predict`` (greedy actions by default).
        progress_bar: show a tqdm progress bar over episodes.

    Returns:
        One trajectory per episode, with ``obs``, ``acts``, ``infos``, ``rews`` and
        ``terminal`` (``True`` if the episode terminated, ``False`` if truncated):
        ``imitation.data.types.TrajectoryWithRew`` when ``imitation`` is installed, else
        :class:`Trajectory`.

    Raises:
        ValueError: on a non-positive ``n_trajectories``, a negative ``seed``, seeds reaching
            ``EVAL_SEED``, or actions of the wrong shape.
        DemonstrationError: if the environment's observation space is not a ``Box``.
        TypeError: if ``teacher`` or ``env`` has an unsupported type.
    """
    if isinstance(n_trajectories, bool) or not isinstance(n_trajectories, int | np.integer):
        raise ValueError(f"n_trajectories must be a positive integer, got {n_trajectories!r}")
    if n_trajectories <= 0:
        raise ValueError(f"n_trajectories must be a positive integer, got {n_trajectories!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if seed + n_trajectories > EVAL_SEED:
        raise ValueError(
            f"seeds {seed}..{seed + n_trajectories - 1} reach EVAL_SEED={EVAL_SEED}: "
            "demonstrations must use seeds below the evaluation seeds"
        )
    act = _act_function(teacher, deterministic)
    if isinstance(env, str):
        environment = gym.make(resolve_env_id(env))
        owned = True
    elif isinstance(env, gym.Env):
        environment, owned = env, False
    else:
        raise TypeError(f"env must be an environment id or a gymnasium.Env, got {type(env)}")
    try:
        _check_space(environment.observation_space)
        return _collect(environment, act, int(n_trajectories), int(seed), progress_bar)
    finally:
        if owned:
            environment.close()


def _collect(
    env: gym.Env,
    act: Callable[..., tuple[Any, Any]],
    n_trajectories: int,
    seed: int,
    progress_bar: bool,
) -> list[Any]:
    types = _imitation_types()
    env.action_space.seed(seed)
    obs_dtype = env.observation_space.dtype
    iterator: Any = range(n_trajectories)
    if progress_bar:
        from tqdm import tqdm

        name = env.spec.id if env.spec is not None else type(env).__name__
        iterator = tqdm(iterator, desc=f"collecting {name}", unit="episode")
    out: list[Any] = []
    for i in iterator:
        obs, _ = env.reset(seed=seed + i)
        observations: list[Any] = [obs]
        actions: list[Any] = []
        rewards: list[float] = []
        infos: list[dict[str, Any]] = []
        state: Any = None
        terminated = truncated = False
        while not (terminated or truncated):
            episode_start = np.array([len(actions) == 0])
            batch = np.asarray(obs)[None]
            raw, state = act(batch, state, episode_start)
            action = _single_action(raw, env.action_space)
            obs, reward, terminated, truncated, info = env.step(action)
            observations.append(obs)
            actions.append(action)
            rewards.append(float(reward))
            infos.append(dict(info))
        obs_arr = np.asarray(observations)
        if obs_dtype is not None and np.can_cast(obs_arr.dtype, obs_dtype, casting="same_kind"):
            obs_arr = obs_arr.astype(obs_dtype, copy=False)
        acts = np.asarray(actions)
        rews = np.asarray(rewards, dtype=np.float64)
        info_arr = np.empty(len(infos), dtype=object)
        info_arr[:] = infos
        term = bool(terminated)
        if types is not None:
            out.append(types.TrajectoryWithRew(obs_arr, acts, info_arr, term, rews))
        else:
            out.append(Trajectory(obs_arr, acts, info_arr, term, rews))
    return out
