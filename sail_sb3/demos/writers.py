"""Saving: :func:`save_demonstrations` (``.npz`` or ``imitation``'s format) and
:func:`observation_only`, which wraps bare observation arrays in trajectory objects."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from sail_sb3.common.compat import imitation_available
from sail_sb3.demos.imitation_io import _IMITATION_HINT, _imitation_types, _write_imitation
from sail_sb3.demos.loaders import load_demonstrations
from sail_sb3.demos.npz import _Record, _write_npz
from sail_sb3.demos.types import Trajectory
from sail_sb3.demos.validation import _is_trajectory_like, _validate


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
        format: ``"npz"`` (always available, see the package docstring), ``"imitation"`` (a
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
