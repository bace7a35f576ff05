"""Video demonstrations: episodes stored as video files, one file per episode.

A video holds the raw rendered RGB frames of one episode: the reset frame and one frame per
step, ``T + 1`` frames for ``T`` transitions (what :func:`sail_sb3.demos.collect_trajectories`
records with ``video_dir=``, and ``sail-sb3 collect --video``). :func:`video_demonstrations`
turns videos into :class:`~sail_sb3.demos.types.StateDemonstrations` whose observations are
the frames processed and stacked by a :class:`~sail_sb3.envs.pixels.FrameProcessing`, exactly
as :class:`~sail_sb3.envs.pixels.PixelObservation` builds the env's observations online, so
demonstrations and env observations match pixel for pixel. :func:`~sail_sb3.demos.
load_demonstrations` reads a video file or a directory of video files with it.

Formats
-------
Read: ``.mp4``, ``.mkv``, ``.avi``, ``.mov``, ``.webm`` (with ffmpeg, through imageio's
``FFMPEG`` plugin) and ``.gif`` (with Pillow). Written (:func:`write_video`,
:class:`VideoWriter`): the ffmpeg ones, losslessly: H.264 in RGB (``libx264rgb``, ``-qp 0``)
for ``.mp4`` / ``.mkv`` / ``.avi`` / ``.mov`` and lossless VP9 in planar RGB (``libvpx-vp9
-lossless 1``, ``gbrp``) for ``.webm``, with ``macro_block_size=1`` so every frame size is kept
(no padding to multiples of 16). Measured with the bundled ffmpeg (imageio-ffmpeg 0.8.2, ffmpeg
9.0.2 binary; gymnasium 0.29 and 1.x stacks): write then read of 20 random uint8 frames of
61x83 (odd sizes) and of recorded CartPole episodes (400x600) gives back the exact frames,
**maximum absolute pixel error 0**, for each of the five containers
(:data:`CODEC_MAX_ERROR`). GIFs are not written: a GIF keeps at most 256 colours, and Pillow
merges identical consecutive frames into one, which would lose time steps.

Needs the ``video`` extra (``pip install "sail-sb3[video]"``: imageio and imageio-ffmpeg),
imported only when a video is read or written.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import gymnasium as gym
import numpy as np

from sail_sb3.demos.errors import DemonstrationError
from sail_sb3.demos.types import StateDemonstrations
from sail_sb3.envs.pixels import FrameProcessing

__all__ = [
    "CODEC_MAX_ERROR",
    "READ_SUFFIXES",
    "WRITE_SUFFIXES",
    "VideoWriter",
    "frames_for_space",
    "is_video_path",
    "read_video",
    "video_demonstrations",
    "video_files",
    "write_video",
]

#: Video suffixes written losslessly by :func:`write_video`, with ffmpeg's encoder settings.
_ENCODERS: dict[str, dict[str, Any]] = {
    ".mp4": {"codec": "libx264rgb", "pixelformat": "rgb24", "ffmpeg_params": ["-qp", "0"]},
    ".mkv": {"codec": "libx264rgb", "pixelformat": "rgb24", "ffmpeg_params": ["-qp", "0"]},
    ".avi": {"codec": "libx264rgb", "pixelformat": "rgb24", "ffmpeg_params": ["-qp", "0"]},
    ".mov": {"codec": "libx264rgb", "pixelformat": "rgb24", "ffmpeg_params": ["-qp", "0"]},
    ".webm": {"codec": "libvpx-vp9", "pixelformat": "gbrp", "ffmpeg_params": ["-lossless", "1"]},
}

#: Suffixes :func:`write_video` writes (lossless).
WRITE_SUFFIXES: tuple[str, ...] = tuple(_ENCODERS)

#: Suffixes :func:`read_video` reads (and :func:`load_demonstrations` treats as videos).
READ_SUFFIXES: tuple[str, ...] = (*WRITE_SUFFIXES, ".gif")

#: Largest absolute pixel error measured between frames written by :func:`write_video` and
#: read back by :func:`read_video` (see the module docstring): the codecs are lossless.
CODEC_MAX_ERROR = 0

_VIDEO_HINT = 'pip install "sail-sb3[video]"'


def _imageio(what: str) -> Any:
    try:
        import imageio
        import imageio_ffmpeg  # noqa: F401  (the ffmpeg binary of imageio's FFMPEG plugin)
    except ImportError as exc:
        raise ImportError(
            f"{what} needs the optional video packages imageio and imageio-ffmpeg: {_VIDEO_HINT}"
        ) from exc
    return imageio


def is_video_path(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names a video file by its suffix (:data:`READ_SUFFIXES`, any case).

    Args:
        path: a file path (it need not exist).

    Returns:
        ``True`` for ``.mp4``, ``.mkv``, ``.avi``, ``.mov``, ``.webm`` and ``.gif``.
    """
    return Path(os.fspath(path)).suffix.lower() in READ_SUFFIXES


def video_files(directory: str | os.PathLike[str]) -> list[Path]:
    """The video files directly in ``directory``, sorted by name (one episode each).

    Args:
        directory: a directory.

    Returns:
        The files whose suffix is in :data:`READ_SUFFIXES`, sorted by file name (plain string
        order: name episodes with zero-padded numbers, as :func:`collect_trajectories` does).
    """
    p = Path(os.fspath(directory))
    videos = [f for f in p.iterdir() if f.is_file() and is_video_path(f)]
    return sorted(videos, key=lambda f: f.name)


def _unreadable(p: Path, why: str) -> DemonstrationError:
    return DemonstrationError(f"video {str(p)!r} cannot be read ({why})")


def _iter_frames(path: str | os.PathLike[str]) -> Iterator[np.ndarray]:
    """The frames of a video, one ``uint8 (H, W, 3)`` array at a time.

    Raises:
        FileNotFoundError: if the file does not exist.
        DemonstrationError: if it is not a readable video of a supported format.
        ImportError: without the ``video`` extra.
    """
    p = Path(os.fspath(path))
    if not p.exists():
        raise FileNotFoundError(f"video {str(p)!r} does not exist")
    if not p.is_file():
        raise DemonstrationError(f"video {str(p)!r} is not a file")
    suffix = p.suffix.lower()
    if suffix not in READ_SUFFIXES:
        raise DemonstrationError(
            f"{str(p)!r} is not a video file: expected one of {', '.join(READ_SUFFIXES)}"
        )
    imageio = _imageio(f"reading the video {str(p)!r}")
    try:
        if suffix == ".gif":
            import imageio.v3 as iio

            frames: Any = iio.imiter(p, plugin="pillow", mode="RGB")
            reader = None
        else:
            reader = imageio.get_reader(p, format="FFMPEG")
            frames = iter(reader)
        try:
            for i, frame in enumerate(frames):
                arr = np.asarray(frame)
                if arr.ndim != 3 or arr.shape[-1] != 3 or arr.dtype != np.uint8:
                    raise _unreadable(
                        p, f"frame {i} is {arr.dtype} of shape {arr.shape}, not RGB uint8"
                    )
                yield arr
        finally:
            if reader is not None:
                reader.close()
    except (OSError, RuntimeError, ValueError, IndexError, StopIteration) as exc:
        if isinstance(exc, DemonstrationError):
            raise
        detail = " ".join(str(exc).split())[:300] or type(exc).__name__
        raise _unreadable(p, f"not a valid or complete {suffix} video: {detail}") from exc


def read_video(path: str | os.PathLike[str]) -> np.ndarray:
    """All frames of a video file.

    Args:
        path: a video file: ``.mp4``, ``.mkv``, ``.avi``, ``.mov``, ``.webm`` (ffmpeg) or
            ``.gif`` (Pillow).

    Returns:
        ``uint8 (T, H, W, 3)``, RGB, ``T >= 1``.

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        DemonstrationError: if the file is not a readable, complete video of a supported
            format, or holds no frame.
        ImportError: without the ``video`` extra (``pip install "sail-sb3[video]"``).
    """
    frames = list(_iter_frames(path))
    if not frames:
        raise DemonstrationError(f"video {os.fspath(path)!r} holds no frames")
    return np.stack(frames)


def _rgb(frame: Any, index: int) -> np.ndarray:
    arr = np.asarray(frame)
    if arr.dtype != np.uint8:
        raise ValueError(f"frame {index} has dtype {arr.dtype}: videos store uint8 frames")
    if arr.ndim == 3 and arr.shape[-1] == 1:
        arr = arr[..., 0]
    if arr.ndim == 2:
        return np.repeat(arr[..., None], 3, axis=-1)  # grayscale written as RGB
    if arr.ndim != 3 or arr.shape[-1] != 3:
        raise ValueError(
            f"frame {index} has shape {arr.shape}: expected RGB (H, W, 3) or grayscale (H, W, 1) "
            "or (H, W)"
        )
    return arr


class VideoWriter:
    """Write frames one at a time to a lossless video file (see the module docstring).

    Use as a context manager, or call :meth:`close`. The file is complete only once closed.

    Args:
        path: the file to write, with a suffix of :data:`WRITE_SUFFIXES`; parent folders are
            created, an existing file is replaced.
        fps: frames per second recorded in the file, positive.

    Raises:
        ValueError: on an unsupported suffix or a non-positive ``fps``.
        ImportError: without the ``video`` extra.
    """

    def __init__(self, path: str | os.PathLike[str], fps: float = 30) -> None:
        self.path = Path(os.fspath(path))
        suffix = self.path.suffix.lower()
        if suffix not in _ENCODERS:
            extra = (
                " (GIF keeps 256 colours and merges identical consecutive frames)"
                if suffix == ".gif"
                else ""
            )
            raise ValueError(
                f"cannot write video {str(self.path)!r}{extra}: use a suffix among "
                f"{', '.join(WRITE_SUFFIXES)} (lossless)"
            )
        if isinstance(fps, bool) or not isinstance(fps, int | float) or not fps > 0:
            raise ValueError(f"fps must be a positive number, got {fps!r}")
        self.fps = fps
        self.n_frames = 0
        self._imageio = _imageio(f"writing the video {str(self.path)!r}")
        self._writer: Any = None  # imageio's writer while the file is open
        self._shape: tuple[int, ...] | None = None  # of the first frame
        self._closed = False

    def append(self, frame: np.ndarray) -> None:
        """Add one frame.

        Args:
            frame: ``uint8``, RGB ``(H, W, 3)`` or grayscale ``(H, W, 1)`` / ``(H, W)`` (written
                as RGB); every frame of a video has the same ``(H, W)``.

        Raises:
            ValueError: on a frame of another dtype, shape or size than the first one, or after
                :meth:`close`.
        """
        if self._closed:
            raise ValueError(f"the video {str(self.path)!r} is closed")
        rgb = _rgb(frame, self.n_frames)
        if self._writer is None:
            self._shape = rgb.shape
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = self._imageio.get_writer(
                self.path,
                format="FFMPEG",
                fps=self.fps,
                quality=None,
                macro_block_size=1,
                ffmpeg_log_level="error",
                **_ENCODERS[self.path.suffix.lower()],
            )
        elif rgb.shape != self._shape:
            raise ValueError(
                f"frame {self.n_frames} has shape {rgb.shape}, but the video's frames are "
                f"{self._shape}"
            )
        self._writer.append_data(rgb)
        self.n_frames += 1

    def close(self) -> None:
        """Finish the file (idempotent).

        Raises:
            ValueError: if no frame was appended (a video needs at least one).
        """
        if self._closed:
            return
        self._closed = True
        if self._writer is None:
            raise ValueError(f"no frames were written to the video {str(self.path)!r}")
        writer, self._writer = self._writer, None
        writer.close()

    def abort(self) -> None:
        """Stop writing and delete the unfinished file (no-op once closed)."""
        if self._closed:
            return
        self._closed = True
        if self._writer is not None:
            writer, self._writer = self._writer, None
            try:
                writer.close()
            finally:
                self.path.unlink(missing_ok=True)

    def __enter__(self) -> VideoWriter:
        """Return this writer."""
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close the file, or :meth:`abort` (delete it) when an exception is raised."""
        if exc_type is None:
            self.close()
        else:  # leave no half-written video behind
            self.abort()


def write_video(path: str | os.PathLike[str], frames: Any, fps: float = 30) -> Path:
    """Write frames to a lossless video file (round trip exact: :data:`CODEC_MAX_ERROR`).

    Args:
        path: the file, with a suffix of :data:`WRITE_SUFFIXES` (``.mp4``, ``.mkv``, ``.avi``,
            ``.mov``: H.264 RGB ``-qp 0``; ``.webm``: lossless VP9); parents are created.
        frames: ``uint8`` frames, ``(T, H, W, 3)`` RGB or ``(T, H, W, 1)`` / ``(T, H, W)``
            grayscale (written as RGB, R = G = B), ``T >= 1``; or a sequence of such frames.
        fps: frames per second, positive.

    Returns:
        The path written.

    Raises:
        ValueError: on an unsupported suffix, no frames, or frames of another dtype or shape.
        ImportError: without the ``video`` extra.
    """
    if isinstance(frames, np.ndarray) and frames.ndim not in (3, 4):
        raise ValueError(
            f"frames must be (T, H, W, 3), (T, H, W, 1) or (T, H, W), got shape {frames.shape}"
        )
    if len(frames) == 0:
        raise ValueError("no frames to write: a video needs at least one")
    with VideoWriter(path, fps=fps) as writer:
        for frame in frames:
            writer.append(frame)
    return writer.path


def _channel_suggestions(channels: int) -> list[str]:
    options = [f"grayscale=True, n_stack={channels}"]
    if channels % 3 == 0:
        options.append(f"grayscale=False, n_stack={channels // 3}")
    return options


def frames_for_space(observation_space: gym.spaces.Space) -> FrameProcessing:
    """The :class:`FrameProcessing` of an image space, where it is unambiguous.

    Args:
        observation_space: a ``uint8`` ``Box`` of shape ``(H, W, C)``.

    Returns:
        ``FrameProcessing(size=(H, W), grayscale=False, n_stack=1)`` for ``C == 3``,
        ``FrameProcessing(size=(H, W), grayscale=True, n_stack=1)`` for ``C == 1``.

    Raises:
        DemonstrationError: if the space is not a ``uint8`` image ``Box`` or ``C`` is neither 1
            nor 3 (several frame stacks could give it: the message lists them; pass
            ``frames=``).
    """
    _check_image_space(observation_space)
    h, w, c = (int(s) for s in observation_space.shape)  # type: ignore[union-attr]
    if c in (1, 3):
        return FrameProcessing(size=(h, w), grayscale=c == 1, n_stack=1)
    options = " or ".join(
        f"frames=FrameProcessing(size={(h, w)}, {o})" for o in _channel_suggestions(c)
    )
    raise DemonstrationError(
        f"cannot tell how video frames make observations of {(h, w, c)}: {c} channels are "
        f"several stacked frames; pass {options}"
    )


def _check_image_space(space: Any) -> None:
    if not isinstance(space, gym.spaces.Box):
        raise DemonstrationError(
            f"video demonstrations are image observations: the observation space must be a "
            f"uint8 Box of shape (H, W, C), got {space!r}"
        )
    if space.dtype != np.uint8 or len(space.shape) != 3:
        raise DemonstrationError(
            "video demonstrations are uint8 image observations (H, W, C), but the observation "
            f"space is {space} (dtype {space.dtype}, shape {space.shape})"
        )


def _check_frames_fit(frames: FrameProcessing, space: Any) -> None:
    """Raise if ``frames`` does not produce observations of ``space``'s shape."""
    _check_image_space(space)
    got, want = frames.obs_shape, tuple(int(s) for s in space.shape)
    if got == want:
        return
    h, w, c = want
    options = _channel_suggestions(c)
    ours = f"grayscale={frames.grayscale}"
    channels = next((o for o in options if o.startswith(ours)), options[0])
    problems = []
    if (h, w) != frames.size:
        problems.append(f"frames resized to {frames.size}, the space's are {(h, w)}")
    if c != got[2]:
        problems.append(
            f"{got[2]} channels ({frames.channels} per frame x n_stack={frames.n_stack}), the "
            f"space has {c}"
        )
    raise DemonstrationError(
        f"video frames give observations {got} but the observation space is {want} "
        f"({'; '.join(problems)}): pass frames=FrameProcessing(size={(h, w)}, {channels})"
    )


def _episode(path: Path, frames: FrameProcessing) -> np.ndarray:
    processed = [frames.process(frame) for frame in _iter_frames(path)]
    if len(processed) < 2:
        raise DemonstrationError(
            f"video {str(path)!r} has {len(processed)} frame(s): an episode needs at least 2 "
            "(the reset frame and one frame per step)"
        )
    return frames.stack(np.stack(processed))


def video_demonstrations(
    paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    frames: FrameProcessing,
    observation_space: gym.spaces.Space | None = None,
) -> StateDemonstrations:
    """Demonstrations from videos, one episode per video.

    Each video's frames (the reset frame, then one per step) are processed and stacked by
    ``frames`` (:meth:`FrameProcessing.observations`), exactly as
    :class:`~sail_sb3.envs.pixels.PixelObservation` does online: a video of ``T + 1`` frames
    gives an episode of ``T`` transitions. Videos do not say whether an episode terminated or
    was truncated: every episode counts as terminal (as other observation-only sources do).

    Args:
        paths: a video file, or a sequence of them (in episode order); see
            :func:`read_video` for the formats.
        frames: how frames become observations; must give ``observation_space``'s shape.
        observation_space: when given, a ``uint8`` ``Box`` of shape ``(H, W, C)`` the
            observations must match (checked before any video is read).

    Returns:
        The :class:`StateDemonstrations`, ``uint8`` observations of shape ``frames.obs_shape``.

    Raises:
        DemonstrationError: if ``frames`` does not fit ``observation_space`` (the message names
            the expected and obtained shapes and the ``FrameProcessing`` to pass), a space that
            is not a ``uint8`` image ``Box``, no paths, a video with fewer than 2 frames, or an
            unreadable video.
        FileNotFoundError: if a video does not exist.
        TypeError: if ``frames`` is not a :class:`FrameProcessing`.
        ImportError: without the ``video`` extra.
    """
    if not isinstance(frames, FrameProcessing):
        raise TypeError(
            f"frames must be a sail_sb3.envs.pixels.FrameProcessing, got {type(frames).__name__}"
        )
    if observation_space is not None:
        _check_frames_fit(frames, observation_space)
    if isinstance(paths, str | os.PathLike):
        paths = [paths]
    items = [Path(os.fspath(p)) for p in paths]
    if not items:
        raise DemonstrationError("no videos given: the demonstrations are empty")
    observations = [_episode(p, frames) for p in items]
    return StateDemonstrations(observations=tuple(observations), terminal=(True,) * len(items))
