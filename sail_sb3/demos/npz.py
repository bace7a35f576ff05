"""The ``.npz`` file format of demonstrations (described in :mod:`sail_sb3.demos`): reading and
writing, and :class:`_Record`, the fields of one trajectory that the writers save."""

from __future__ import annotations

import dataclasses
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from sail_sb3.demos.errors import DemonstrationError, _not_a_dataset
from sail_sb3.demos.validation import _is_real_numeric

_EPISODE_KEY = re.compile(r"^(obs|arr)_(\d+)$")


@dataclasses.dataclass(frozen=True)
class _Record:
    """One trajectory's fields as extracted for saving."""

    obs: np.ndarray
    acts: np.ndarray | None
    rews: np.ndarray | None
    terminal: bool
    infos: Any = None
    original: Any = None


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
