"""The error malformed demonstrations raise, and the texts naming what is accepted."""

from __future__ import annotations

from pathlib import Path


class DemonstrationError(ValueError):
    """Demonstrations are malformed: the message names the argument, trajectory and problem."""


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


def _not_a_dataset(p: Path, why: str) -> DemonstrationError:
    return DemonstrationError(
        f"{str(p)!r} is not a demonstrations dataset ({why}). Accepted formats: {ACCEPTED_FILES}"
    )
