"""The checkpoint format of the LfO family: what a saved zip holds beside SB3's own entries.

* the JSON ``data`` entry carries ``algorithm``, ``checkpoint_format``, ``saved_with`` and the
  spaces as plain values (:func:`plain_objects`), so a zip loads across numpy 1 and 2;
* an optional :data:`BUFFERS_FILE` (plain ``.npz``, no pickles) holds I^s and RB.

Files that are not model zips, truncated ones and newer formats are refused with an
explanation before SB3 reads them.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from sail_sb3.common.policies import space_from_dict
from sail_sb3.version import __version__

#: Version of the checkpoint layout (the attributes and zip entries this package writes);
#: raised when a change means older code cannot read newer checkpoints.
CHECKPOINT_FORMAT = 1

#: Name of the optional buffers file inside a saved zip (plain ``.npz``, no pickles).
BUFFERS_FILE = "lfo_buffers.npz"


def zip_path(path: Any) -> Path | None:
    if not isinstance(path, (str, os.PathLike)):
        return None
    p = Path(path)
    if not p.is_file() and p.with_name(p.name + ".zip").is_file():
        p = p.with_name(p.name + ".zip")
    return p


def read_buffers(path: Any) -> dict[str, np.ndarray] | None:
    p = zip_path(path)
    if p is None:
        return None
    with zipfile.ZipFile(p) as archive:
        if BUFFERS_FILE not in archive.namelist():
            return None
        with archive.open(BUFFERS_FILE) as f, np.load(f, allow_pickle=False) as npz:
            return {k: npz[k] for k in npz.files}


def check_model_zip(path: Any) -> None:
    """Raise a clear error for a missing, truncated or non-model file before SB3 reads it."""
    p = zip_path(path)
    if p is None:
        return
    if not p.is_file():
        raise FileNotFoundError(f"no model file at {os.fspath(path)!r} (nor with .zip)")
    try:
        with zipfile.ZipFile(p) as archive:
            bad = archive.testzip()
            names = archive.namelist()
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise ValueError(
            f"{os.fspath(p)!r} is not a model zip (truncated or corrupt: {exc})"
        ) from exc
    if bad is not None:
        raise ValueError(f"{os.fspath(p)!r} is corrupt: entry {bad!r} fails its CRC check")
    if "data" not in names:
        raise ValueError(
            f"{os.fspath(p)!r} is not a saved model: it has no 'data' entry (a truncated file, "
            "or a zip that model.save() did not write)"
        )


def check_checkpoint_format(path: Any, data: dict[str, Any]) -> None:
    """Refuse, with an explanation, a checkpoint (``data``: its :func:`saved_data`) written by a
    newer ``sail_sb3`` layout.

    Checkpoints written on another dependency stack (SB3 2.2 / numpy 1 vs SB3 2.9 / numpy 2)
    load: the spaces are rebuilt from plain values and the tensors need no pickles.
    """
    saved = data.get("checkpoint_format", 1)
    if isinstance(saved, int) and saved > CHECKPOINT_FORMAT:
        by = (data.get("saved_with") or {}).get("sail_sb3", "a newer version")
        raise ValueError(
            f"{os.fspath(path)!r} was saved by sail_sb3 {by} with checkpoint format {saved}; "
            f"this sail_sb3 {__version__} reads formats up to {CHECKPOINT_FORMAT}: upgrade "
            "sail_sb3 to load it"
        )


def saved_data(path: Any) -> dict[str, Any]:
    """The JSON ``data`` entry of a saved zip, or ``{}`` (SB3's load reports bad files)."""
    p = zip_path(path)
    if p is None:
        return {}
    try:
        with zipfile.ZipFile(p) as archive:
            data = json.loads(archive.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return {}
    return data if isinstance(data, dict) else {}


def plain_objects(data: dict[str, Any]) -> dict[str, Any]:
    """Spaces of a saved zip rebuilt from their plain copy, instead of unpickling them (pickles
    of numpy arrays do not load across numpy 1 and 2); the schedule is rebuilt on load."""
    plain = data.get("spaces")
    if not isinstance(plain, dict):
        return {}
    return {
        "observation_space": space_from_dict(plain["observation_space"]),
        "action_space": space_from_dict(plain["action_space"]),
        "lr_schedule": lambda _: 0.0,
    }


def same_space(saved: Any, current: Any) -> bool:
    """Whether two Box spaces are the same space with "unbounded" spelled differently.

    gymnasium 0.29 writes CartPole's unbounded velocities as ``float32`` max, gymnasium 1.x as
    ``inf``: a checkpoint of one stack must still accept the other's env. Any other difference
    (shape, dtype, finite bounds) is a different space and fails SB3's check as before.
    """
    if not (isinstance(saved, spaces.Box) and isinstance(current, spaces.Box)):
        return False
    if saved.shape != current.shape or saved.dtype != current.dtype:
        return False
    if not np.issubdtype(saved.dtype, np.floating):
        return False
    big = float(np.finfo(saved.dtype).max)  # type: ignore[arg-type]

    def norm(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        return np.where(np.abs(x) >= big, np.sign(x) * np.inf, x)

    return bool(
        np.array_equal(norm(saved.low), norm(current.low))
        and np.array_equal(norm(saved.high), norm(current.high))
    )
