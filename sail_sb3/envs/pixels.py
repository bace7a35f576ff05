"""Pixel observations of classic-control envs: ``PixelCartPole-v1`` and ``PixelMountainCar-v0``.

:class:`PixelObservation` replaces an env's vector observation with its ``rgb_array`` render,
processed by a :class:`FrameProcessing` (area resize, optional grayscale) and frame-stacked like
SB3's ``VecFrameStack`` on channel-last images: an observation is ``uint8 (H, W, c * n_stack)``,
the newest frame in the last ``c`` channels, zeros before the first frame of an episode. The
same :class:`FrameProcessing` turns recorded videos into demonstrations
(:func:`sail_sb3.demos.video.video_demonstrations`), so demonstrations and the env's
observations match pixel for pixel.

Can actions be seen in the frames?
----------------------------------
An inverse dynamics model (BCO, SAIL, IUPE) infers ``a_t`` from ``(s_t, s_{t+1})``. From
frames, that works only if ``a_t`` changes what frame ``t + 1`` shows:

* **CartPole** integrates with explicit Euler: ``x_{t+1} = x_t + tau * x_dot_t`` and
  ``theta_{t+1} = theta_t + tau * theta_dot_t`` use the velocities *before* the action, which
  only changes ``x_dot_{t+1}`` and ``theta_dot_{t+1}``. The frame after one step does not depend
  on the action at all: with ``frame_skip=1`` the two next observations are identical.
* **MountainCar** updates the velocity first, but the action only adds ``+-0.001`` to it: the
  next position moves by 0.002 units (left vs right push) = 0.67 px at the rendered 600 px
  width, 0.07 px at 64 px. It still shows, faintly: the rendered car is aliased, and a shift of
  its edges by one 600-px column changes the area average of the 64-px pixels it crosses.

Repeating the action ``frame_skip`` times makes it visible: after ``k`` repeated steps the
positions differ by ``O(k^2 tau^2)``. Measured with :func:`action_visibility`: the newest frame
of the next observation after action 0 vs action 1 (CartPole) or 0 vs 2 (MountainCar, the two
extreme pushes), from the same state (restored by copying ``env.unwrapped.state``), at 50
states visited by the scripted teacher (acting every ``frame_skip`` steps; episodes seeded 0,
1, ...), 64x64 grayscale. ``mean``: mean absolute difference in grey levels (0..255) over the
64x64 pixels and the 50 states; ``max``: the largest difference of one pixel, averaged over the
states; ``visible``: the fraction of states whose two next frames differ at all. Both tables
here are printed by ``python -m sail_sb3.envs.pixels`` (about 5 minutes on 2 cores):

==============  ==========  ======  =====  =======
env             frame_skip  mean    max    visible
==============  ==========  ======  =====  =======
CartPole-v1     1           0       0      0 %
CartPole-v1     2           0.113   26.8   100 %
CartPole-v1     3           0.319   79.0   100 %
CartPole-v1     4           0.629   155.6  100 %
MountainCar-v0  1           0.062   34.4   100 %
MountainCar-v0  2           0.152   83.2   100 %
MountainCar-v0  3           0.277   143.7  100 %
MountainCar-v0  4           0.441   204.7  100 %
==============  ==========  ======  =====  =======

The differences are small and local (a few edge pixels of the pole or the car); an inverse
dynamics model on frames also needs the stack to see velocities. The teachers limit how far
``frame_skip`` can go. Mean return of the state teachers acting on ``last_state`` every
``frame_skip`` steps, 20 episodes (seeds 0..19), gymnasium 1.4 / SB3 2.9 (the first table,
and the scripted teachers at the default frame skips, measured the same on gymnasium 0.29 /
SB3 2.2: the resize is integer arithmetic):

===============================  =========  =========  =========
teacher (mean / min return)      skip 1     skip 2     skip 4
===============================  =========  =========  =========
scripted CartPole                500 / 500  500 / 500  484 / 256
trained CartPole (shipped PPO)   500 / 500  486 / 300  85 / 43
scripted MountainCar             -105       -106       -106
===============================  =========  =========  =========

Hence the defaults (:data:`DEFAULT_FRAME_SKIP`): ``frame_skip=2`` for ``PixelCartPole-v1``
(the action shows in every next frame and the scripted teacher still scores 500), ``4`` for
``PixelMountainCar-v0`` (the Atari convention: a clearer action, the teacher unaffected, 4x
shorter episodes).
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

__all__ = [
    "DEFAULT_FRAME_SKIP",
    "DEFAULT_SIZE",
    "PIXEL_STATE_ENVS",
    "FrameProcessing",
    "PixelObservation",
    "StateTeacher",
    "action_visibility",
    "find_pixel_wrapper",
    "teacher_returns",
    "make_pixel_cartpole",
    "make_pixel_mountain_car",
]

#: Default (H, W) of the processed frames.
DEFAULT_SIZE: tuple[int, int] = (64, 64)

#: Default action repeat of each pixel env, chosen from the measurements of the module
#: docstring (the action visible in the next frame, the scripted teacher still solving the env).
DEFAULT_FRAME_SKIP: dict[str, int] = {"PixelCartPole-v1": 2, "PixelMountainCar-v0": 4}

#: Pixel env id -> the state env it renders (whose teachers act on ``last_state``).
PIXEL_STATE_ENVS: dict[str, str] = {
    "PixelCartPole-v1": "CartPole-v1",
    "PixelMountainCar-v0": "MountainCar-v0",
}

#: ITU-R BT.601 luma weights (x 1000) of R, G, B: what OpenCV's ``COLOR_RGB2GRAY`` (SB3's
#: ``WarpFrame``) and PIL's ``convert("L")`` use.
_LUMA_WEIGHTS = np.array([299, 587, 114], dtype=np.float32)
_LUMA_SCALE = 1000


def _area_sums(x: np.ndarray, axis: int, n_out: int) -> np.ndarray:
    """Exact integer area sums of a 1-D area resize of ``x`` (int64) along ``axis`` to ``n_out``.

    In units of ``1 / n_out`` of an input pixel, input pixel ``j`` covers ``[j n_out, (j + 1)
    n_out)`` and output pixel ``i`` covers ``[i n_in, (i + 1) n_in)``: every boundary is an
    integer, so the sum of ``x`` over an output pixel (weighted by the overlaps, which add up to
    ``n_in``) is an integer, read off the cumulative sum of ``x``.
    """
    x = np.moveaxis(x, axis, 0)
    n_in = x.shape[0]
    cumulative = np.concatenate([np.zeros_like(x[:1]), np.cumsum(x, axis=0)])
    q, r = np.divmod(np.arange(n_out + 1, dtype=np.int64) * n_in, n_out)
    r = r.reshape(-1, *([1] * (x.ndim - 1)))
    # value of the scaled integral at each boundary q + r / n_out (r == 0 where q == n_in)
    integral = n_out * cumulative[q] + r * x[np.minimum(q, n_in - 1)]
    return np.moveaxis(integral[1:] - integral[:-1], 0, axis)


def _positive_int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value <= 0:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


@dataclasses.dataclass(frozen=True, kw_only=True)
class FrameProcessing:
    """How rendered RGB frames become observations: area resize, grayscale, frame stack.

    Resizing is an exact area average (each output pixel is the mean of the input area it
    covers, like OpenCV's ``INTER_AREA`` and PIL's ``BOX`` filter), computed in integers and
    rounded half up, so it is deterministic on every platform and numpy version. Grayscale uses
    the ITU-R BT.601 luma ``0.299 R + 0.587 G + 0.114 B`` (as SB3's ``WarpFrame``), applied
    before the area average with a single rounding at the end.

    Args:
        size: ``(H, W)`` of the processed frames, positive integers.
        grayscale: one luma channel (``True``) or the three RGB channels (``False``).
        n_stack: number of consecutive frames stacked along the channel axis, at least 1.

    Raises:
        ValueError: if an argument is out of range or of the wrong type.
    """

    size: tuple[int, int]
    grayscale: bool = True
    n_stack: int = 4

    def __post_init__(self) -> None:
        """Validate the arguments and store ``size`` as a tuple of ints."""
        size = self.size
        if (
            not isinstance(size, Sequence)
            or isinstance(size, str)
            or len(size) != 2
            or any(isinstance(s, bool) or not isinstance(s, int | np.integer) for s in size)
            or any(int(s) <= 0 for s in size)
        ):
            raise ValueError(f"size must be (H, W), two positive integers, got {size!r}")
        object.__setattr__(self, "size", (int(size[0]), int(size[1])))
        if not isinstance(self.grayscale, bool | np.bool_):
            raise ValueError(f"grayscale must be a bool, got {self.grayscale!r}")
        object.__setattr__(self, "grayscale", bool(self.grayscale))
        object.__setattr__(self, "n_stack", _positive_int(self.n_stack, "n_stack"))

    @property
    def channels(self) -> int:
        """Channels of one processed frame: 1 (grayscale) or 3 (RGB)."""
        return 1 if self.grayscale else 3

    @property
    def obs_shape(self) -> tuple[int, int, int]:
        """Shape of one (stacked) observation, ``(H, W, channels * n_stack)``."""
        return (self.size[0], self.size[1], self.channels * self.n_stack)

    @property
    def observation_space(self) -> gym.spaces.Box:
        """``Box(0, 255, (H, W, channels * n_stack), uint8)``."""
        return gym.spaces.Box(0, 255, shape=self.obs_shape, dtype=np.uint8)

    def process(self, frame: np.ndarray) -> np.ndarray:
        """One processed frame from one rendered frame.

        Args:
            frame: an RGB frame, ``uint8`` of shape ``(H0, W0, 3)``.

        Returns:
            ``uint8`` of shape ``(H, W, channels)``.

        Raises:
            ValueError: if ``frame`` is not a ``uint8 (H0, W0, 3)`` array.
        """
        arr = np.asarray(frame)
        if arr.ndim != 3 or arr.shape[-1] != 3 or 0 in arr.shape:
            raise ValueError(f"expected an RGB frame of shape (H0, W0, 3), got shape {arr.shape}")
        if arr.dtype != np.uint8:
            raise ValueError(f"expected a uint8 RGB frame, got dtype {arr.dtype}")
        return self._process(arr)

    def process_frames(self, frames: np.ndarray) -> np.ndarray:
        """:meth:`process` applied to every frame of a sequence.

        Args:
            frames: RGB frames, ``uint8`` of shape ``(T, H0, W0, 3)``.

        Returns:
            ``uint8`` of shape ``(T, H, W, channels)``.

        Raises:
            ValueError: if ``frames`` is not a ``uint8 (T, H0, W0, 3)`` array.
        """
        arr = np.asarray(frames)
        if arr.ndim != 4 or arr.shape[-1] != 3 or 0 in arr.shape[1:]:
            raise ValueError(f"expected RGB frames of shape (T, H0, W0, 3), got shape {arr.shape}")
        if arr.dtype != np.uint8:
            raise ValueError(f"expected uint8 RGB frames, got dtype {arr.dtype}")
        out = np.empty((len(arr), *self.size, self.channels), dtype=np.uint8)
        for t in range(len(arr)):  # one at a time: the int64 temporaries stay in cache
            out[t] = self._process(arr[t])
        return out

    def _process(self, frame: np.ndarray) -> np.ndarray:
        """:meth:`process` of a checked ``uint8 (H0, W0, 3)`` frame."""
        h0, w0 = frame.shape[0], frame.shape[1]
        h, w = self.size
        scale = h0 * w0
        if self.grayscale:
            # weighted sums are integers below 2**24: exact in float32 (and fast)
            luma = frame.astype(np.float32) @ _LUMA_WEIGHTS
            planes = luma.astype(np.int64)[..., None]  # (H0, W0, 1)
            scale *= _LUMA_SCALE
        else:
            planes = frame.astype(np.int64)
        # Integer arithmetic throughout (the sums stay below 255 * 1000 * H0 * W0 * W, within
        # int64 for any frame size in use): the same result on every machine and numpy version.
        sums = _area_sums(_area_sums(planes, 0, h), 1, w)
        out = (2 * sums + scale) // (2 * scale)  # the area mean, rounded half up
        return out.astype(np.uint8)

    def stack(self, frames: np.ndarray) -> np.ndarray:
        """Frame-stacked observations of one episode, as SB3's ``VecFrameStack`` builds them.

        Observation ``t`` holds frames ``t - n_stack + 1 .. t`` along the channel axis, oldest
        first (the newest in the last ``channels`` channels); frames before the first one are
        zeros, exactly as ``VecFrameStack(venv, n_stack, channels_order="last")`` after a reset.

        Args:
            frames: processed frames of one episode, ``uint8 (T, H, W, channels)``.

        Returns:
            ``uint8 (T, H, W, channels * n_stack)``.

        Raises:
            ValueError: if ``frames`` does not have shape ``(T, H, W, channels)`` of this
                processing.
        """
        arr = np.asarray(frames)
        expected = (*self.size, self.channels)
        if arr.ndim != 4 or tuple(arr.shape[1:]) != expected:
            raise ValueError(
                f"stack() expects processed frames of shape (T, {expected[0]}, {expected[1]}, "
                f"{expected[2]}) (size={self.size}, grayscale={self.grayscale}), got shape "
                f"{arr.shape}"
            )
        if arr.dtype != np.uint8:
            raise ValueError(f"stack() expects uint8 frames, got dtype {arr.dtype}")
        c, n = self.channels, self.n_stack
        out = np.zeros((len(arr), *self.obs_shape), dtype=np.uint8)
        for k in range(n):  # slot k (from the end) holds frame t - k
            hi = (n - k) * c
            out[k:, :, :, hi - c : hi] = arr[: len(arr) - k]
        return out

    def observations(self, frames: np.ndarray) -> np.ndarray:
        """The observations of one episode from its rendered frames: process, then stack.

        What :class:`PixelObservation` returns over an episode whose rendered frames (reset
        frame first) are ``frames``.

        Args:
            frames: RGB frames, ``uint8 (T, H0, W0, 3)``.

        Returns:
            ``uint8 (T, H, W, channels * n_stack)``.
        """
        return self.stack(self.process_frames(frames))


class PixelObservation(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Observations are the env's rendered frames, processed and stacked; the state is kept.

    The wrapped env must be created with ``render_mode="rgb_array"``. After each ``reset`` and
    ``step`` the env is rendered once; the frame is processed by ``frames`` and pushed on a
    frame stack (reset to zeros at ``reset``, see :meth:`FrameProcessing.stack`), which is the
    observation (a fresh array each time).

    Args:
        env: an env created with ``render_mode="rgb_array"``.
        frames: the frame processing; default: 64x64 grayscale, 4 stacked frames.
        frame_skip: number of underlying steps per step, at least 1: the action is repeated
            ``frame_skip`` times (stopping early when the episode terminates or is truncated),
            the rewards are summed and only the last frame is rendered. The ``info`` returned is
            the last underlying step's.

    Attributes:
        frame_processing: the :class:`FrameProcessing`.
        frame_skip: the action repeat.
        last_state: the underlying env's latest (vector) observation, ``None`` before the first
            reset: what a state-based teacher acts on (:class:`StateTeacher`).
        last_frame: the latest raw rendered RGB frame, ``uint8 (H0, W0, 3)`` (``None`` before
            the first reset): what is recorded in videos.

    Raises:
        ValueError: if ``env.render_mode`` is not ``"rgb_array"`` or ``frame_skip`` is not a
            positive integer.
    """

    def __init__(
        self,
        env: gym.Env,
        frames: FrameProcessing | None = None,
        *,
        frame_skip: int = 1,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, frames=frames, frame_skip=frame_skip)
        gym.Wrapper.__init__(self, env)
        if env.render_mode != "rgb_array":
            raise ValueError(
                f"PixelObservation needs an env created with render_mode='rgb_array', got "
                f"render_mode={env.render_mode!r}"
            )
        if frames is None:
            frames = FrameProcessing(size=DEFAULT_SIZE)
        if not isinstance(frames, FrameProcessing):
            raise TypeError(f"frames must be a FrameProcessing, got {type(frames).__name__}")
        self.frame_processing = frames
        self.frame_skip = _positive_int(frame_skip, "frame_skip")
        self.observation_space = frames.observation_space
        self.last_state: Any = None
        self.last_frame: np.ndarray | None = None
        self._stack = np.zeros(frames.obs_shape, dtype=np.uint8)

    def _render(self) -> np.ndarray:
        frame: Any = self.env.render()
        arr = np.asarray(frame)
        if frame is None or arr.ndim != 3 or arr.shape[-1] != 3 or arr.dtype != np.uint8:
            raise ValueError(
                "the wrapped env's render() must return one uint8 RGB frame (H, W, 3), got "
                f"{'None' if frame is None else f'{arr.dtype} of shape {arr.shape}'}"
            )
        self.last_frame = arr
        return arr

    def _push(self, frame: np.ndarray) -> np.ndarray:
        c = self.frame_processing.channels
        self._stack = np.roll(self._stack, shift=-c, axis=-1)
        self._stack[..., -c:] = self.frame_processing.process(frame)
        return self._stack.copy()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the env and the frame stack.

        Args:
            seed: passed to the wrapped env's ``reset``.
            options: passed to the wrapped env's ``reset``.

        Returns:
            ``(observation, info)``: the stack holds the reset frame in its last channels,
            zeros elsewhere.
        """
        state, info = self.env.reset(seed=seed, options=options)
        self.last_state = state
        self._stack = np.zeros(self.frame_processing.obs_shape, dtype=np.uint8)
        return self._push(self._render()), info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Repeat ``action`` ``frame_skip`` times (or until the episode ends), render once.

        Args:
            action: an action of the wrapped env.

        Returns:
            ``(observation, summed reward, terminated, truncated, info of the last step)``.
        """
        total = 0.0
        terminated = truncated = False
        info: dict[str, Any] = {}
        for _ in range(self.frame_skip):
            state, reward, terminated, truncated, info = self.env.step(action)
            self.last_state = state
            total += float(reward)
            if terminated or truncated:
                break
        return self._push(self._render()), total, bool(terminated), bool(truncated), info


def find_pixel_wrapper(env: Any) -> PixelObservation:
    """The :class:`PixelObservation` in ``env``'s wrapper chain.

    Args:
        env: a :class:`PixelObservation`, or a gymnasium wrapper (e.g. what ``gym.make`` of a
            pixel env id returns) around one.

    Returns:
        The innermost-first found :class:`PixelObservation` (the outermost one in the chain).

    Raises:
        ValueError: if there is none.
    """
    current = env
    while True:
        if isinstance(current, PixelObservation):
            return current
        inner = getattr(current, "env", None)
        if not isinstance(current, gym.Wrapper) or inner is None:
            raise ValueError(
                f"{env!r} is not a PixelObservation env nor wraps one: a StateTeacher or a "
                "video recording needs a pixel env such as gym.make('PixelCartPole-v1')"
            )
        current = inner


class StateTeacher:
    """A state-based teacher acting in a pixel env: it ignores the pixels.

    This is a **privileged** teacher: it reads the simulator state that the pixel env hides
    (``PixelObservation.last_state``, the underlying env's vector observation) and acts with
    a state-based teacher (e.g. ``scripted_teacher("CartPole-v1")``). It exists only to
    produce demonstrations (and videos) of the pixel env; it is not a pixel policy, and it is
    only valid on the one env it is bound to (the env whose observations it is given).

    Args:
        teacher: the state-based teacher: anything with SB3's ``predict(obs, state,
            episode_start, deterministic)``, or a callable mapping a batch of vector
            observations ``(n, *state_shape)`` to a batch of actions.
        env: the pixel env it acts in (a :class:`PixelObservation` or a wrapper around one);
            ``None`` for an unbound teacher, which :meth:`bind_env` binds (what
            :func:`sail_sb3.teachers.load_teacher` returns for pixel env ids, and what
            :func:`sail_sb3.demos.collect_trajectories` binds to its env).
        name: a short description (for messages).

    Raises:
        TypeError: if ``teacher`` has neither ``predict`` nor is callable.
        ValueError: if ``env`` has no :class:`PixelObservation`.
    """

    def __init__(self, teacher: Any, env: gym.Env | None = None, *, name: str = "") -> None:
        if not callable(getattr(teacher, "predict", None)) and not callable(teacher):
            raise TypeError(
                "teacher must have SB3's predict() or be a callable on a batch of vector "
                f"observations, got {type(teacher).__name__}"
            )
        self.teacher = teacher
        self.name = name or repr(teacher)
        self.env: PixelObservation | None = None if env is None else find_pixel_wrapper(env)

    def bind_env(self, env: gym.Env) -> StateTeacher:
        """A copy of this teacher bound to ``env``.

        Args:
            env: a :class:`PixelObservation` env or a wrapper around one.

        Returns:
            A new :class:`StateTeacher` with the same state-based teacher.

        Raises:
            ValueError: if ``env`` has no :class:`PixelObservation`.
        """
        return StateTeacher(self.teacher, env, name=self.name)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The state-based teacher's action for the bound env's current state.

        Args:
            observation: the pixel observation (one, ``obs_shape``, or a batch of one,
                ``(1, *obs_shape)``); only its shape is used, to return one action or a batch.
            state: recurrent state, passed to the state-based teacher's ``predict``.
            episode_start: passed to the state-based teacher's ``predict``.
            deterministic: passed to the state-based teacher's ``predict``.

        Returns:
            ``(action, state)``: one action for one observation, a batch of one for a batch.

        Raises:
            ValueError: if the teacher is not bound, the env has not been reset, or the
                observation is neither one observation nor a batch of one of the env's space.
        """
        env = self.env
        if env is None:
            raise ValueError(
                f"StateTeacher({self.name}) is not bound to an environment: it acts on a pixel "
                "env's hidden state, so it only runs on the env it is bound to "
                "(StateTeacher.bind_env(env), or collect_trajectories, which binds it). It "
                "cannot be evaluated on an env it creates itself."
            )
        if env.last_state is None:
            raise ValueError("the StateTeacher's env has not been reset: no state to act on")
        shape = tuple(env.observation_space.shape or ())
        obs_shape = tuple(np.shape(observation))
        if obs_shape == shape:
            batched = False
        elif obs_shape == (1, *shape):
            batched = True
        else:
            raise ValueError(
                f"StateTeacher got observations of shape {obs_shape}: expected one observation "
                f"{shape} or a batch of one {(1, *shape)} of its env (it acts on that one env's "
                "state)"
            )
        states = np.asarray(env.last_state)[None]
        predict = getattr(self.teacher, "predict", None)
        if callable(predict):
            actions, new_state = predict(
                states, state=state, episode_start=episode_start, deterministic=deterministic
            )
        else:
            actions, new_state = self.teacher(states), None
        actions = np.asarray(actions)
        return (actions if batched else actions[0]), new_state

    def __repr__(self) -> str:
        bound = "unbound" if self.env is None else "bound"
        return f"StateTeacher({self.name}, {bound})"


def _make_pixel_env(
    state_env_id: str,
    *,
    size: tuple[int, int],
    grayscale: bool,
    n_stack: int,
    frame_skip: int,
    render_mode: str | None,
    env_kwargs: dict[str, Any],
) -> PixelObservation:
    if render_mode not in (None, "rgb_array"):
        raise ValueError(
            f"pixel envs render with render_mode='rgb_array' (their observations are the "
            f"frames), got render_mode={render_mode!r}"
        )
    frames = FrameProcessing(size=size, grayscale=grayscale, n_stack=n_stack)
    env = gym.make(state_env_id, render_mode="rgb_array", **env_kwargs)
    return PixelObservation(env, frames, frame_skip=frame_skip)


def make_pixel_cartpole(
    *,
    size: tuple[int, int] = DEFAULT_SIZE,
    grayscale: bool = True,
    n_stack: int = 4,
    frame_skip: int = DEFAULT_FRAME_SKIP["PixelCartPole-v1"],
    render_mode: str | None = None,
    **env_kwargs: Any,
) -> PixelObservation:
    """``PixelCartPole-v1``: ``CartPole-v1`` seen through its rendered frames.

    The episode keeps ``CartPole-v1``'s limit of 500 underlying steps (so 250 steps with the
    default ``frame_skip=2``) and its rewards (summed over repeated steps): returns compare
    with ``CartPole-v1``'s. The scripted CartPole teacher acting on ``last_state`` every 2
    steps scores 500 on each of 20 episodes (seeds 0..19; see the module docstring).

    Args:
        size: ``(H, W)`` of the processed frames.
        grayscale: grayscale (1 channel per frame) or RGB (3).
        n_stack: frames stacked per observation.
        frame_skip: action repeat (see the module docstring: with 1, the action is invisible).
        render_mode: ``None`` or ``"rgb_array"`` (the env always renders ``rgb_array``);
            accepted because ``gym.make(..., render_mode=...)`` passes it.
        env_kwargs: passed to ``gym.make("CartPole-v1", ...)``.

    Returns:
        The :class:`PixelObservation` env.
    """
    return _make_pixel_env(
        "CartPole-v1",
        size=size,
        grayscale=grayscale,
        n_stack=n_stack,
        frame_skip=frame_skip,
        render_mode=render_mode,
        env_kwargs=env_kwargs,
    )


def make_pixel_mountain_car(
    *,
    size: tuple[int, int] = DEFAULT_SIZE,
    grayscale: bool = True,
    n_stack: int = 4,
    frame_skip: int = DEFAULT_FRAME_SKIP["PixelMountainCar-v0"],
    render_mode: str | None = None,
    **env_kwargs: Any,
) -> PixelObservation:
    """``PixelMountainCar-v0``: ``MountainCar-v0`` seen through its rendered frames.

    The episode keeps ``MountainCar-v0``'s limit of 200 underlying steps (50 steps with the
    default ``frame_skip=4``) and its rewards (summed over repeated steps). The scripted
    MountainCar teacher acting on ``last_state`` every 4 steps has a mean return of -106.3
    over 20 episodes (seeds 0..19; -105.2 acting every step).

    Args:
        size: ``(H, W)`` of the processed frames.
        grayscale: grayscale (1 channel per frame) or RGB (3).
        n_stack: frames stacked per observation.
        frame_skip: action repeat (see the module docstring).
        render_mode: ``None`` or ``"rgb_array"``.
        env_kwargs: passed to ``gym.make("MountainCar-v0", ...)``.

    Returns:
        The :class:`PixelObservation` env.
    """
    return _make_pixel_env(
        "MountainCar-v0",
        size=size,
        grayscale=grayscale,
        n_stack=n_stack,
        frame_skip=frame_skip,
        render_mode=render_mode,
        env_kwargs=env_kwargs,
    )


#: Attributes of the classic-control envs that their ``step`` reads: saved and restored by
#: :func:`action_visibility` (CartPole also counts steps after termination).
_SIM_ATTRS = ("state", "steps_beyond_terminated")


def _restore(env: Any, saved: dict[str, Any]) -> None:
    for key, value in saved.items():
        setattr(env, key, copy.deepcopy(value))


def action_visibility(
    state_env_id: str,
    *,
    frame_skip: int,
    n_states: int = 50,
    actions: tuple[int, int] | None = None,
    frames: FrameProcessing | None = None,
    seed: int = 0,
) -> dict[str, float]:
    """How much one action changes the next frame: the measurement of the module docstring.

    States are visited by the scripted teacher of ``state_env_id`` (acting every
    ``frame_skip`` steps), starting from ``reset(seed=seed)`` (next episodes ``seed + 1``, ...).
    At each state, the env is stepped once (``frame_skip`` repeats) with each of ``actions``
    from the same state (restored by copying ``env.unwrapped.state``), and the newest processed
    frames are compared.

    Args:
        state_env_id: ``"CartPole-v1"`` or ``"MountainCar-v0"``.
        frame_skip: action repeat.
        n_states: number of states compared.
        actions: the two actions compared; default ``(0, 1)`` for CartPole, ``(0, 2)`` for
            MountainCar (the extreme pushes).
        frames: the frame processing; default 64x64 grayscale.
        seed: seed of the first episode.

    Returns:
        ``{"mean": ..., "max": ..., "visible": ...}``: the mean absolute grey-level difference
        of the newest frame (over pixels and states), the per-state maximum pixel difference
        averaged over states, and the fraction of states where the two frames differ.
    """
    from sail_sb3.teachers import scripted_teacher

    if actions is None:
        actions = (0, 2) if state_env_id.startswith("MountainCar") else (0, 1)
    frames = frames or FrameProcessing(size=DEFAULT_SIZE, n_stack=1)
    env = PixelObservation(
        gym.make(state_env_id, render_mode="rgb_array"), frames, frame_skip=frame_skip
    )
    teacher = StateTeacher(scripted_teacher(state_env_id), env)
    raw = env.unwrapped
    means: list[float] = []
    maxima: list[float] = []
    episode = seed
    obs, _ = env.reset(seed=episode)
    try:
        while len(means) < n_states:
            saved = {k: copy.deepcopy(getattr(raw, k)) for k in _SIM_ATTRS if hasattr(raw, k)}
            nexts = []
            for a in actions:
                # Step the raw env (not the wrappers, whose time limit would count these steps)
                # exactly as PixelObservation.step does: repeat, stop when the episode ends.
                _restore(raw, saved)
                for _ in range(frame_skip):
                    if raw.step(a)[2]:
                        break
                nexts.append(frames.process(raw.render()).astype(np.int64))  # type: ignore[arg-type]
            diff = np.abs(nexts[0] - nexts[1])
            means.append(float(diff.mean()))
            maxima.append(float(diff.max()))
            _restore(raw, saved)
            action, _ = teacher.predict(obs)
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                episode += 1
                obs, _ = env.reset(seed=episode)
    finally:
        env.close()
    return {
        "mean": float(np.mean(means)),
        "max": float(np.mean(maxima)),
        "visible": float(np.mean([m > 0 for m in maxima])),
    }


def teacher_returns(
    pixel_env_id: str,
    *,
    kind: str = "scripted",
    frame_skip: int | None = None,
    n_episodes: int = 20,
    seed: int = 0,
) -> list[float]:
    """Returns of a state teacher acting through :class:`StateTeacher` in a pixel env.

    Args:
        pixel_env_id: ``"PixelCartPole-v1"`` or ``"PixelMountainCar-v0"``.
        kind: the teacher of the state env, as :func:`sail_sb3.teachers.load_teacher`'s
            ``kind`` (``"scripted"`` or ``"trained"``).
        frame_skip: action repeat; the env's default when ``None``.
        n_episodes: number of episodes, seeded ``seed``, ``seed + 1``, ...
        seed: seed of the first episode.

    Returns:
        The return of each episode.
    """
    from sail_sb3.teachers import load_teacher

    kwargs: dict[str, Any] = {} if frame_skip is None else {"frame_skip": frame_skip}
    env = gym.make(pixel_env_id, **kwargs)
    teacher = StateTeacher(load_teacher(PIXEL_STATE_ENVS[pixel_env_id], kind=kind), env)  # type: ignore[arg-type]
    returns: list[float] = []
    try:
        for i in range(n_episodes):
            obs, _ = env.reset(seed=seed + i)
            total, done = 0.0, False
            while not done:
                action, _ = teacher.predict(obs)
                obs, reward, terminated, truncated, _ = env.step(action)
                total += float(reward)
                done = terminated or truncated
            returns.append(total)
    finally:
        env.close()
    return returns


def _main() -> None:
    """Print the tables of the module docstring."""
    from sail_sb3.envs import pixels  # the registered classes, not this __main__ copy

    print("env frame_skip: mean max visible")
    for env_id in ("CartPole-v1", "MountainCar-v0"):
        for k in (1, 2, 3, 4):
            v = pixels.action_visibility(env_id, frame_skip=k)
            print(f"{env_id} {k}: {v['mean']:.3f} {v['max']:.1f} {100 * v['visible']:.0f} %")
    print("teacher frame_skip: mean / min return over 20 episodes")
    for pixel_id, kind in (
        ("PixelCartPole-v1", "scripted"),
        ("PixelCartPole-v1", "trained"),
        ("PixelMountainCar-v0", "scripted"),
    ):
        for k in (1, 2, 4):
            r = pixels.teacher_returns(pixel_id, kind=kind, frame_skip=k)
            print(f"{kind} {pixel_id} {k}: {np.mean(r):.1f} / {np.min(r):.0f}", flush=True)


if __name__ == "__main__":
    _main()
