"""Tests of :mod:`sail_sb3.envs.pixels`: frame processing, the pixel envs, the state teacher."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack

import sail_sb3  # noqa: F401  (registers the pixel env ids)
from sail_sb3.demos import collect_trajectories
from sail_sb3.envs.pixels import (
    DEFAULT_FRAME_SKIP,
    FrameProcessing,
    PixelObservation,
    StateTeacher,
    action_visibility,
    find_pixel_wrapper,
)
from sail_sb3.teachers import load_teacher, scripted_teacher

RNG = np.random.default_rng(0)


def exact_area_mean(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Reference area resize: upsample by repetition to a common multiple, then block means."""
    h0, w0 = image.shape[:2]
    h, w = size
    up = image.astype(np.float64).repeat(h, axis=0).repeat(w, axis=1)  # (h0 h, w0 w)
    blocks = up.reshape(h, h0, w, w0, *image.shape[2:])
    return blocks.mean(axis=(1, 3))


def round_half_up(x: np.ndarray) -> np.ndarray:
    return np.floor(x + 0.5)


# --------------------------------------------------------------------------------------------
# FrameProcessing
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("shape", "size"), [((40, 60), (16, 16)), ((7, 5), (9, 11))])
def test_resize_is_the_exact_area_mean(shape: tuple[int, int], size: tuple[int, int]) -> None:
    frame = RNG.integers(0, 256, (*shape, 3), dtype=np.uint8)
    rgb = FrameProcessing(size=size, grayscale=False, n_stack=1).process(frame)
    assert rgb.shape == (*size, 3) and rgb.dtype == np.uint8
    np.testing.assert_array_equal(rgb, round_half_up(exact_area_mean(frame, size)))
    gray = FrameProcessing(size=size, grayscale=True, n_stack=1).process(frame)
    assert gray.shape == (*size, 1)
    luma = frame.astype(np.float64) @ np.array([0.299, 0.587, 0.114])
    np.testing.assert_allclose(gray[..., 0], round_half_up(exact_area_mean(luma, size)), atol=0)


def test_resize_keeps_flat_images_and_frames_agree() -> None:
    frames = RNG.integers(0, 256, (5, 30, 45, 3), dtype=np.uint8)
    fp = FrameProcessing(size=(8, 8), n_stack=2)
    batch = fp.process_frames(frames)
    for t in range(5):
        np.testing.assert_array_equal(batch[t], fp.process(frames[t]))
    flat = np.full((30, 45, 3), 17, dtype=np.uint8)
    assert (fp.process(flat) == 17).all()


def replay_env(frames: np.ndarray) -> gym.Env:
    """An env whose observations are ``frames`` in order (never ends within them)."""

    class Replay(gym.Env):
        observation_space = gym.spaces.Box(0, 255, frames.shape[1:], dtype=np.uint8)
        action_space = gym.spaces.Discrete(2)

        def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
            super().reset(seed=seed)
            self.t = 0
            return frames[0], {}

        def step(self, action: Any) -> Any:
            self.t += 1
            return frames[self.t], 0.0, False, False, {}

    return Replay()


@pytest.mark.parametrize(("grayscale", "n_stack"), [(True, 4), (False, 3), (True, 1)])
def test_stack_equals_sb3_vec_frame_stack(grayscale: bool, n_stack: int) -> None:
    fp = FrameProcessing(size=(6, 5), grayscale=grayscale, n_stack=n_stack)
    frames = RNG.integers(0, 256, (9, 6, 5, fp.channels), dtype=np.uint8)
    venv = VecFrameStack(DummyVecEnv([lambda: replay_env(frames)]), n_stack, "last")
    expected = [np.asarray(venv.reset())[0]]
    for _ in range(len(frames) - 1):
        expected.append(np.asarray(venv.step(np.array([0]))[0])[0])
    stacked = fp.stack(frames)
    assert stacked.shape == (9, 6, 5, fp.channels * n_stack) and stacked.dtype == np.uint8
    np.testing.assert_array_equal(stacked, np.stack(expected))
    assert fp.observation_space.shape == stacked.shape[1:]


def test_frame_processing_rejects_bad_arguments() -> None:
    for size in [(0, 64), (64,), "64", (64.0, 64), (True, 3)]:
        with pytest.raises(ValueError, match="size must be"):
            FrameProcessing(size=size)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="n_stack must be a positive integer"):
        FrameProcessing(size=(8, 8), n_stack=0)
    with pytest.raises(ValueError, match="grayscale must be a bool"):
        FrameProcessing(size=(8, 8), grayscale="yes")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        FrameProcessing((8, 8))  # type: ignore[misc]  # keyword-only
    fp = FrameProcessing(size=(8, 8))
    with pytest.raises(ValueError, match=r"shape \(H0, W0, 3\), got shape \(10, 10\)"):
        fp.process(np.zeros((10, 10), dtype=np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        fp.process(np.zeros((10, 10, 3), dtype=np.float32))
    with pytest.raises(ValueError, match=r"\(T, 8, 8, 1\).*got shape \(3, 8, 8, 3\)"):
        fp.stack(np.zeros((3, 8, 8, 3), dtype=np.uint8))


# --------------------------------------------------------------------------------------------
# PixelObservation and the pixel envs
# --------------------------------------------------------------------------------------------


def test_pixel_cartpole_observations_and_stack_reset() -> None:
    env = gym.make("PixelCartPole-v1")
    pixel = find_pixel_wrapper(env)
    assert env.observation_space == gym.spaces.Box(0, 255, (64, 64, 4), np.uint8)
    assert pixel.frame_skip == DEFAULT_FRAME_SKIP["PixelCartPole-v1"] == 2
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.uint8 and env.observation_space.contains(obs)
    assert not obs[..., :3].any() and obs[..., 3].any()  # only the reset frame
    assert pixel.last_frame is not None and pixel.last_frame.shape == (400, 600, 3)
    assert np.shape(pixel.last_state) == (4,)
    np.testing.assert_array_equal(
        obs[..., 3], pixel.frame_processing.process(pixel.last_frame)[..., 0]
    )
    first = obs
    for t in range(3):
        obs, *_ = env.step(t % 2)
        assert env.observation_space.contains(obs)
    assert obs[..., 0].any()  # four frames now
    np.testing.assert_array_equal(obs[..., 0], first[..., 3])  # the oldest is the reset frame
    again, _ = env.reset(seed=0)
    np.testing.assert_array_equal(again, first)  # the stack starts afresh
    env.close()


def test_pixel_observation_equals_vec_frame_stack_of_single_frames() -> None:
    def single() -> gym.Env:
        return PixelObservation(
            gym.make("CartPole-v1", render_mode="rgb_array"),
            FrameProcessing(size=(20, 30), n_stack=1),
        )

    venv = VecFrameStack(DummyVecEnv([single]), 3, "last")
    venv.seed(5)
    env = PixelObservation(
        gym.make("CartPole-v1", render_mode="rgb_array"), FrameProcessing(size=(20, 30), n_stack=3)
    )
    obs, _ = env.reset(seed=5)
    np.testing.assert_array_equal(np.asarray(venv.reset())[0], obs)
    for t in range(6):
        obs, *_ = env.step(t % 2)
        np.testing.assert_array_equal(np.asarray(venv.step(np.array([t % 2]))[0])[0], obs)
    env.close()
    venv.close()


def test_frame_skip_repeats_sums_and_stops_at_termination() -> None:
    raw = gym.make("CartPole-v1")
    raw.reset(seed=3)
    raw_steps, done = 0, False
    while not done:
        _, _, terminated, truncated, _ = raw.step(1)  # always push right: falls quickly
        raw_steps += 1
        done = terminated or truncated
    state_after_three = None
    env = PixelObservation(gym.make("CartPole-v1", render_mode="rgb_array"), frame_skip=4)
    env.reset(seed=3)
    total, steps, done = 0.0, 0, False
    while not done:
        _, reward, terminated, truncated, _ = env.step(1)
        total, steps, done = total + float(reward), steps + 1, terminated or truncated
        if steps == 1:
            state_after_three = np.asarray(env.last_state)
    assert terminated and total == raw_steps and steps == -(-raw_steps // 4)
    check = gym.make("CartPole-v1")
    check.reset(seed=3)
    for _ in range(4):
        state = check.step(1)[0]
    np.testing.assert_array_equal(state_after_three, state)
    with pytest.raises(ValueError, match="frame_skip must be a positive integer"):
        PixelObservation(gym.make("CartPole-v1", render_mode="rgb_array"), frame_skip=0)


def test_pixel_factories_take_overrides_and_refuse_other_render_modes() -> None:
    env = gym.make("PixelCartPole-v1", size=(32, 48), grayscale=False, n_stack=2, frame_skip=1)
    assert env.observation_space.shape == (32, 48, 6)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (32, 48, 6) and obs[..., 3:].any() and not obs[..., :3].any()
    env.close()
    car = gym.make("PixelMountainCar-v0")
    assert find_pixel_wrapper(car).frame_skip == 4 and car.observation_space.shape == (64, 64, 4)
    car.close()
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        gym.make("PixelCartPole-v1", render_mode="human")
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        PixelObservation(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="not a PixelObservation env"):
        find_pixel_wrapper(gym.make("CartPole-v1"))


def test_cartpole_action_is_invisible_without_frame_skip() -> None:
    """Explicit Euler: frame t+1 does not depend on a_t; with frame_skip 2 it does."""
    assert action_visibility("CartPole-v1", frame_skip=1, n_states=8) == {
        "mean": 0.0,
        "max": 0.0,
        "visible": 0.0,
    }
    two = action_visibility("CartPole-v1", frame_skip=2, n_states=8)
    assert two["visible"] == 1.0 and two["max"] > 5


# --------------------------------------------------------------------------------------------
# StateTeacher
# --------------------------------------------------------------------------------------------


def test_scripted_state_teacher_solves_pixel_cartpole() -> None:
    teacher = load_teacher("PixelCartPole-v1")  # unbound: collect binds it to its env
    assert isinstance(teacher, StateTeacher) and teacher.env is None
    with pytest.raises(ValueError, match="not bound to an environment"):
        teacher.predict(np.zeros((64, 64, 4), dtype=np.uint8))
    trajectories = collect_trajectories(teacher, "PixelCartPole-v1", 1, seed=0)
    (trajectory,) = trajectories
    assert float(np.sum(trajectory.rews)) == 500.0  # 250 steps of 2 underlying steps
    assert len(trajectory.obs) == 251 and trajectory.obs.dtype == np.uint8


def test_state_teacher_acts_on_the_hidden_state() -> None:
    env = gym.make("PixelCartPole-v1", size=(16, 16))
    seen: list[np.ndarray] = []

    def policy(states: np.ndarray) -> np.ndarray:
        seen.append(states)
        return np.array([1])

    teacher = StateTeacher(policy, env)
    with pytest.raises(ValueError, match="has not been reset"):
        teacher.predict(np.zeros((16, 16, 4), dtype=np.uint8))
    obs, _ = env.reset(seed=1)
    action, state = teacher.predict(obs)
    assert action == 1 and action.shape == () and state is None
    np.testing.assert_array_equal(seen[-1], np.asarray(find_pixel_wrapper(env).last_state)[None])
    batch, _ = teacher.predict(obs[None])
    assert batch.shape == (1,)
    with pytest.raises(ValueError, match=r"batch of one \(1, 16, 16, 4\)"):
        teacher.predict(np.stack([obs, obs]))
    sb3_like = StateTeacher(scripted_teacher("CartPole-v1"), env)
    expected = scripted_teacher("CartPole-v1").predict(find_pixel_wrapper(env).last_state)[0]
    assert sb3_like.predict(obs)[0] == expected
    with pytest.raises(TypeError, match="predict"):
        StateTeacher(42, env)
    env.close()


def test_load_teacher_of_pixel_envs() -> None:
    trained = load_teacher("PixelCartPole-v1", kind="trained")
    assert isinstance(trained, StateTeacher) and hasattr(trained.teacher, "policy")
    car = load_teacher("PixelMountainCar-v0", kind="auto")
    assert isinstance(car, StateTeacher) and "MountainCar" in car.name
    bound = car.bind_env(gym.make("PixelMountainCar-v0"))
    assert bound.env is not None and bound.teacher is car.teacher
