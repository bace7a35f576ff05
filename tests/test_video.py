"""Tests of :mod:`sail_sb3.demos.video`: lossless videos, video demonstrations, recording."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import sail_sb3  # noqa: F401  (registers the pixel env ids)
from sail_sb3.cli import main
from sail_sb3.demos import (
    DemonstrationError,
    collect_trajectories,
    load_demonstrations,
    read_video,
    video_demonstrations,
    write_video,
)
from sail_sb3.demos.video import CODEC_MAX_ERROR, WRITE_SUFFIXES, VideoWriter, frames_for_space
from sail_sb3.envs.pixels import FrameProcessing, find_pixel_wrapper
from sail_sb3.teachers import load_teacher

RNG = np.random.default_rng(0)
SPACE = gym.spaces.Box(0, 255, (64, 64, 4), dtype=np.uint8)


def max_error(a: np.ndarray, b: np.ndarray) -> int:
    assert a.shape == b.shape
    return int(np.abs(a.astype(np.int64) - b.astype(np.int64)).max())


# --------------------------------------------------------------------------------------------
# Reading and writing
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", WRITE_SUFFIXES)
def test_write_read_round_trip_is_lossless(tmp_path: Path, suffix: str) -> None:
    frames = RNG.integers(0, 256, (12, 61, 83, 3), dtype=np.uint8)  # sizes not multiples of 16
    path = write_video(tmp_path / f"clip{suffix}", frames, fps=15)
    back = read_video(path)
    assert back.dtype == np.uint8 and back.shape == frames.shape
    assert max_error(back, frames) <= CODEC_MAX_ERROR == 0


def test_grayscale_frames_are_written_as_rgb(tmp_path: Path) -> None:
    gray = RNG.integers(0, 256, (4, 10, 14, 1), dtype=np.uint8)
    back = read_video(write_video(tmp_path / "gray.mp4", gray))
    assert back.shape == (4, 10, 14, 3)
    for c in range(3):
        np.testing.assert_array_equal(back[..., c], gray[..., 0])
    # A grayscale FrameProcessing of the RGB copy gives the gray values back.
    fp = FrameProcessing(size=(10, 14), grayscale=True, n_stack=1)
    np.testing.assert_array_equal(fp.process_frames(back), gray)


def test_identical_frames_are_all_kept(tmp_path: Path) -> None:
    frames = np.repeat(RNG.integers(0, 256, (1, 8, 8, 3), dtype=np.uint8), 5, axis=0)
    assert len(read_video(write_video(tmp_path / "still.mp4", frames))) == 5


def test_read_gif(tmp_path: Path) -> None:
    import imageio.v3 as iio

    palette = RNG.integers(0, 256, (6, 3), dtype=np.uint8)
    frames = palette[RNG.integers(0, 6, (4, 9, 13))]  # few colours, every frame distinct
    iio.imwrite(tmp_path / "clip.gif", frames, plugin="pillow", duration=50, loop=0)
    np.testing.assert_array_equal(read_video(tmp_path / "clip.gif"), frames)


def test_writer_rejects_bad_frames(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="GIF"):
        write_video(tmp_path / "x.gif", np.zeros((2, 4, 4, 3), np.uint8))
    with pytest.raises(ValueError, match=r"\.mp4"):
        write_video(tmp_path / "x.png", np.zeros((2, 4, 4, 3), np.uint8))
    with pytest.raises(ValueError, match="dtype float32"):
        write_video(tmp_path / "x.mp4", np.zeros((2, 4, 4, 3), np.float32))
    with pytest.raises(ValueError, match="no frames"):
        write_video(tmp_path / "x.mp4", np.zeros((0, 4, 4, 3), np.uint8))
    with pytest.raises(ValueError, match=r"frame 1 has shape \(4, 5, 3\)"):
        write_video(
            tmp_path / "x.mp4", [np.zeros((4, 4, 3), np.uint8), np.zeros((4, 5, 3), np.uint8)]
        )
    assert not (tmp_path / "x.mp4").exists()  # a failed write leaves no file
    with pytest.raises(ValueError, match="fps must be a positive number"):
        VideoWriter(tmp_path / "x.mp4", fps=0)


def test_unreadable_missing_and_empty_videos(tmp_path: Path) -> None:
    garbage = tmp_path / "x.mp4"
    garbage.write_bytes(b"\x00not a video" * 50)
    with pytest.raises(DemonstrationError, match=r"x\.mp4.*cannot be read"):
        read_video(garbage)
    with pytest.raises(DemonstrationError, match="cannot be read"):
        load_demonstrations(garbage, observation_space=SPACE, frames=FrameProcessing(size=(64, 64)))
    with pytest.raises(FileNotFoundError, match="missing.mp4"):
        read_video(tmp_path / "missing.mp4")
    with pytest.raises(FileNotFoundError, match="missing.mp4"):
        load_demonstrations(tmp_path / "missing.mp4", observation_space=SPACE)
    (tmp_path / "empty.mkv").write_bytes(b"")
    with pytest.raises(DemonstrationError, match="cannot be read"):
        read_video(tmp_path / "empty.mkv")


def test_missing_video_extra_says_what_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    write_video(tmp_path / "ok.mp4", np.zeros((2, 4, 4, 3), np.uint8))
    monkeypatch.setitem(sys.modules, "imageio", None)  # as if not installed
    with pytest.raises(ImportError, match=r'pip install "sail-sb3\[video\]"'):
        read_video(tmp_path / "ok.mp4")
    with pytest.raises(ImportError, match=r'pip install "sail-sb3\[video\]"'):
        write_video(tmp_path / "new.mp4", np.zeros((2, 4, 4, 3), np.uint8))


# --------------------------------------------------------------------------------------------
# Recording while collecting, and loading back
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("env_id", "kwargs", "terminal"),
    [("PixelMountainCar-v0", {}, True), ("PixelCartPole-v1", {"max_episode_steps": 9}, False)],
)
def test_recorded_videos_give_back_the_online_observations(
    tmp_path: Path, env_id: str, kwargs: dict[str, Any], terminal: bool
) -> None:
    env = gym.make(env_id, **kwargs)
    trajectories = collect_trajectories(
        load_teacher(env_id), env, 3, seed=4, video_dir=tmp_path / "videos"
    )
    assert [t.terminal for t in trajectories] == [terminal] * 3
    files = sorted((tmp_path / "videos").iterdir())
    assert [f.name for f in files] == ["episode_000.mp4", "episode_001.mp4", "episode_002.mp4"]
    frames = find_pixel_wrapper(env).frame_processing
    demos = load_demonstrations(
        tmp_path / "videos", observation_space=env.observation_space, frames=frames
    )
    assert demos.n_trajectories == 3 and demos.terminal == (True,) * 3  # videos: terminal
    for f, obs, trajectory in zip(files, demos.observations, trajectories, strict=True):
        assert len(read_video(f)) == len(trajectory.obs) == len(trajectory.acts) + 1  # T + 1
        assert obs.dtype == np.uint8 and obs.shape == trajectory.obs.shape
        assert max_error(obs, trajectory.obs) <= CODEC_MAX_ERROR
        assert not obs[0][..., :-1].any()  # each episode starts from a fresh stack
    # One file is one episode; the sequence form keeps the given order.
    single = load_demonstrations(files[1], observation_space=env.observation_space, frames=frames)
    np.testing.assert_array_equal(single.observations[0], demos.observations[1])
    backwards = video_demonstrations(files[::-1], frames, env.observation_space)
    np.testing.assert_array_equal(backwards.observations[0], demos.observations[2])
    env.close()


def test_recording_refuses_a_directory_with_videos_and_non_rendering_envs(tmp_path: Path) -> None:
    write_video(tmp_path / "old.mp4", np.zeros((2, 4, 4, 3), np.uint8))
    teacher = load_teacher("PixelMountainCar-v0")
    with pytest.raises(FileExistsError, match=r"already holds 1 video file\(s\) \(old\.mp4\)"):
        collect_trajectories(teacher, "PixelMountainCar-v0", 1, video_dir=tmp_path)
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        collect_trajectories(
            lambda obs: np.zeros(len(obs), dtype=np.int64),
            gym.make("CartPole-v1"),
            1,
            video_dir=tmp_path / "new",
        )


def test_state_env_rendering_rgb_is_recorded(tmp_path: Path) -> None:
    env = gym.make("CartPole-v1", render_mode="rgb_array", max_episode_steps=5)
    (trajectory,) = collect_trajectories(
        lambda obs: np.zeros(len(obs), dtype=np.int64), env, 1, video_dir=tmp_path
    )
    assert read_video(tmp_path / "episode_000.mp4").shape == (len(trajectory.obs), 400, 600, 3)


# --------------------------------------------------------------------------------------------
# Frames that do not fit the observation space
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_videos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("clips")
    for i in range(2):
        write_video(directory / f"ep_{i}.mp4", RNG.integers(0, 256, (3, 40, 60, 3), np.uint8))
    (directory / "notes.txt").write_text("not a video")
    return directory


def test_frames_that_do_not_fit_the_space_are_named(two_videos: Path) -> None:
    with pytest.raises(DemonstrationError) as info:
        load_demonstrations(
            two_videos,
            observation_space=SPACE,
            frames=FrameProcessing(size=(64, 64), grayscale=False, n_stack=1),
        )
    message = str(info.value)
    assert "video frames give observations (64, 64, 3)" in message
    assert "observation space is (64, 64, 4)" in message
    assert "frames=FrameProcessing(size=(64, 64), grayscale=True, n_stack=4)" in message
    with pytest.raises(DemonstrationError) as info:
        video_demonstrations(two_videos / "ep_0.mp4", FrameProcessing(size=(32, 32)), SPACE)
    message = str(info.value)
    assert "(32, 32, 4)" in message and "frames resized to (32, 32)" in message
    assert "size=(64, 64)" in message
    float_space = gym.spaces.Box(0.0, 1.0, (64, 64, 4), dtype=np.float32)
    with pytest.raises(DemonstrationError, match="uint8 image observations"):
        load_demonstrations(two_videos, observation_space=float_space)


def test_frames_are_inferred_only_when_unambiguous(two_videos: Path) -> None:
    rgb = gym.spaces.Box(0, 255, (20, 30, 3), dtype=np.uint8)
    demos = load_demonstrations(two_videos, observation_space=rgb)  # one RGB frame
    assert demos.n_trajectories == 2 and demos.obs_shape == (20, 30, 3)
    assert demos.observations[0].dtype == np.uint8 and len(demos.observations[0]) == 3
    gray = gym.spaces.Box(0, 255, (20, 30, 1), dtype=np.uint8)
    assert frames_for_space(gray) == FrameProcessing(size=(20, 30), grayscale=True, n_stack=1)
    with pytest.raises(DemonstrationError) as info:
        load_demonstrations(two_videos, observation_space=SPACE)
    assert "pass frames=FrameProcessing(size=(64, 64), grayscale=True, n_stack=4)" in str(
        info.value
    )
    with pytest.raises(DemonstrationError, match="pass observation_space="):
        load_demonstrations(two_videos)  # neither space nor frames
    frames = FrameProcessing(size=(8, 8), n_stack=2)
    assert load_demonstrations(two_videos, frames=frames).obs_shape == (8, 8, 2)


def test_video_with_one_frame_is_an_error(tmp_path: Path) -> None:
    write_video(tmp_path / "short.mp4", np.zeros((1, 8, 8, 3), np.uint8))
    with pytest.raises(DemonstrationError, match=r"1 frame\(s\).*at least 2"):
        load_demonstrations(tmp_path / "short.mp4", frames=FrameProcessing(size=(8, 8)))


def test_directory_without_videos_says_so(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("nothing here")
    with pytest.raises((DemonstrationError, ImportError), match="holds no video files"):
        load_demonstrations(tmp_path, observation_space=SPACE)


def test_frames_and_actions_do_not_apply_to_other_sources(two_videos: Path) -> None:
    with pytest.raises(ValueError, match="frames= only applies to video sources"):
        load_demonstrations([np.zeros((3, 2))], frames=FrameProcessing(size=(8, 8)))
    with pytest.raises(DemonstrationError, match="videos carry no actions"):
        load_demonstrations(
            two_videos, frames=FrameProcessing(size=(8, 8)), action_space=gym.spaces.Discrete(2)
        )


def test_uint8_observations_are_never_cast() -> None:
    frames = RNG.integers(0, 256, (3, 4, 4, 1), dtype=np.uint8)
    space = gym.spaces.Box(0, 255, (4, 4, 1), dtype=np.uint8)
    assert load_demonstrations([frames], observation_space=space).observations[0].dtype == np.uint8
    assert load_demonstrations([frames]).observations[0].dtype == np.uint8
    with pytest.raises(DemonstrationError, match="cannot be cast"):
        load_demonstrations([frames.astype(np.float32)], observation_space=space)


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------


def test_cli_collect_video(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "demos"
    args = ["collect", "--env", "PixelMountainCar-v0", "--n", "2", "--out", str(out), "--video"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "episode_000.mp4 .. episode_001.mp4" in printed
    assert "FrameProcessing(size=(64, 64), grayscale=True, n_stack=4)" in printed
    env = gym.make("PixelMountainCar-v0")
    demos = load_demonstrations(
        out,
        observation_space=env.observation_space,
        frames=find_pixel_wrapper(env).frame_processing,
    )
    assert demos.n_trajectories == 2 and demos.observations[0].dtype == np.uint8
    assert main(args) == 2  # the directory now holds videos
    assert "already holds 2 video file(s)" in capsys.readouterr().err
    npz = ["collect", "--env", "PixelMountainCar-v0", "--n", "1", "--out"]
    assert main([*npz, str(tmp_path / "d.npz"), "--video"]) == 2
    assert "directory of videos" in capsys.readouterr().err
    assert main([*npz, str(tmp_path / "d.npz"), "--fps", "10"]) == 2
    assert "--fps only applies with --video" in capsys.readouterr().err
    assert main([*npz, str(tmp_path / "d.npz")]) == 0  # without --video: the npz, as before
    saved = load_demonstrations(tmp_path / "d.npz", observation_space=env.observation_space)
    assert saved.obs_shape == (64, 64, 4) and saved.observations[0].dtype == np.uint8
    env.close()


def test_cli_trains_a_cnn_policy_from_a_directory_of_videos(tmp_path):
    """collect --video, then train on the videos: the CnnPolicy is picked for the pixel env."""
    from sail_sb3.cli import main
    from sail_sb3.sail import SAIL

    videos = tmp_path / "videos"
    assert (
        main(["collect", "--env", "PixelCartPole-v1", "--n", "1", "--out", str(videos), "--video"])
        == 0
    )
    tiny = json.dumps(
        {"n_random_steps": 200, "n_steps": 100, "idm_gradient_steps": 2, "policy_gradient_steps": 2}
    )
    argv = ["train", "--env", "PixelCartPole-v1", "--demos", str(videos), "--timesteps", "300"]
    assert main([*argv, "--out", str(tmp_path / "m.zip"), "--kwargs", tiny]) == 0
    model = SAIL.load(tmp_path / "m.zip")
    assert type(model.policy).__name__ == "LfOCnnPolicy"
    assert model.observation_space.shape == (4, 64, 64)
