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
  input, e.g. video frames turned into vectors); such episodes count as terminal;
* a path to a video file (``.mp4``, ``.mkv``, ``.avi``, ``.mov``, ``.webm``, ``.gif``: one
  episode) or to a directory of video files (one episode each, in file-name order): the frames
  are processed and stacked by a :class:`~sail_sb3.envs.pixels.FrameProcessing` (argument
  ``frames=``) as the pixel env does online; the episodes count as terminal
  (:mod:`sail_sb3.demos.video`, ``video`` extra). :func:`collect_trajectories` records such
  videos with ``video_dir=``.

Every input is checked, and a bad one raises :class:`DemonstrationError` naming the problem.
Nothing is silently dropped, reshaped or cast: the only conversion is the ``same_kind`` cast of
the observations to ``observation_space.dtype`` when a space is given (e.g. float64 to float32).
Without a space, observations keep their dtype; image observations stay ``uint8`` (a ``uint8``
space keeps them ``uint8``; float observations are refused for it, never cast).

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

from sail_sb3.demos.collect import collect_trajectories
from sail_sb3.demos.errors import ACCEPTED_FILES as ACCEPTED_FILES
from sail_sb3.demos.errors import ACCEPTED_SOURCES as ACCEPTED_SOURCES
from sail_sb3.demos.errors import DemonstrationError
from sail_sb3.demos.loaders import load_demonstrations
from sail_sb3.demos.types import StateDemonstrations, Trajectory
from sail_sb3.demos.video import VideoWriter, read_video, video_demonstrations, write_video
from sail_sb3.demos.writers import observation_only, save_demonstrations

__all__ = [
    "DemonstrationError",
    "StateDemonstrations",
    "Trajectory",
    "VideoWriter",
    "collect_trajectories",
    "load_demonstrations",
    "observation_only",
    "read_video",
    "save_demonstrations",
    "video_demonstrations",
    "write_video",
]
