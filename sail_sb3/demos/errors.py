"""The error malformed demonstrations raise, and the texts naming what is accepted."""

from __future__ import annotations

from pathlib import Path


class DemonstrationError(ValueError):
    """Demonstrations are malformed: the message names the argument, trajectory and problem."""


#: Human-readable list of what :func:`load_demonstrations` accepts, for error messages.
ACCEPTED_SOURCES = (
    "a StateDemonstrations; a sequence of imitation Trajectory/TrajectoryWithRew or "
    "sail_sb3.demos.Trajectory objects; imitation Transitions; a path (str or PathLike) to a "
    "directory saved by imitation.data.serialize.save, to an .npz file, to a video file "
    "(.mp4, .mkv, .avi, .mov, .webm, .gif: one episode) or to a directory of video files (one "
    "episode each); a sequence of per-episode observation arrays of shape (T+1, *obs_shape)"
)

#: File formats :func:`load_demonstrations` reads, for error messages.
ACCEPTED_FILES = (
    "an .npz file with an 'obs' array (and 'lengths'), an .npz of per-episode arrays "
    "('obs_0', 'obs_1', ... or 'arr_0', 'arr_1', ...), a directory written by "
    "imitation.data.serialize.save, a video file (.mp4, .mkv, .avi, .mov, .webm, .gif) or a "
    "directory of video files (one episode each, in file-name order)"
)


def _not_a_dataset(p: Path, why: str) -> DemonstrationError:
    return DemonstrationError(
        f"{str(p)!r} is not a demonstrations dataset ({why}). Accepted formats: {ACCEPTED_FILES}"
    )
