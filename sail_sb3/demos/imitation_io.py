"""Everything ``imitation``-specific, imported lazily: its trajectory types, splitting its
``Transitions`` into trajectories, and reading and writing the directories of
``imitation.data.serialize``. The rest of :mod:`sail_sb3.demos` works without ``imitation``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from sail_sb3.common.compat import imitation_available
from sail_sb3.demos.errors import ACCEPTED_SOURCES, DemonstrationError, _not_a_dataset
from sail_sb3.demos.npz import _all_or_none, _Record
from sail_sb3.demos.validation import _is_dict_obs, _is_real_numeric

_IMITATION_HINT = "install it with `pip install sail-sb3[imitation]`"


def _imitation_types() -> Any:
    """``imitation.data.types`` or ``None`` when imitation is not installed."""
    if not imitation_available():
        return None
    from imitation.data import types

    return types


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
