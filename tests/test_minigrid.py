"""Pixel MiniGrid envs and their shortest-path teacher (:mod:`sail_sb3.envs.minigrid`)."""

from __future__ import annotations

import copy
import subprocess
import sys
import warnings
from collections import deque
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import sail_sb3  # noqa: F401  registers the PixelMiniGrid ids
from sail_sb3.envs import minigrid as pm

minigrid = pytest.importorskip("minigrid")

EMPTY_ID = "PixelMiniGrid-Empty-6x6-v0"
DOORKEY_ID = "PixelMiniGrid-DoorKey-5x5-v0"

#: id -> (frame shape at tile_size 8, action names, MiniGrid max_steps).
SPECS: dict[str, tuple[tuple[int, int, int], tuple[str, ...], int]] = {
    EMPTY_ID: ((48, 48, 3), ("left", "right", "forward"), 144),
    DOORKEY_ID: ((40, 40, 3), ("left", "right", "forward", "pickup", "toggle"), 250),
}


def _cell(env: Any, kind: str) -> tuple[int, int]:
    """Position of the first grid cell holding an object of type ``kind``."""
    grid = env.unwrapped.grid
    for j in range(grid.height):
        for i in range(grid.width):
            obj = grid.get(i, j)
            if obj is not None and obj.type == kind:
                return i, j
    raise AssertionError(f"no {kind} on the grid")


def _shortest_length(env: pm.PixelMiniGrid) -> int:
    """Fewest steps to the goal, by BFS over deep copies of the real MiniGrid env."""

    def key(u: Any) -> tuple[Any, ...]:
        carried = None if u.carrying is None else u.carrying.type
        pos = tuple(int(v) for v in u.agent_pos)
        return pos, int(u.agent_dir), carried, u.grid.encode().tobytes()

    start = copy.deepcopy(env.unwrapped)
    queue = deque([(start, 0)])
    seen = {key(start)}
    while queue:
        state, depth = queue.popleft()
        for action in env.minigrid_actions:
            nxt = copy.deepcopy(state)
            _, reward, terminated, truncated, _ = nxt.step(action)
            if terminated and float(reward) > 0.0:
                return depth + 1
            if terminated or truncated or key(nxt) in seen:
                continue
            seen.add(key(nxt))
            queue.append((nxt, depth + 1))
    raise AssertionError("the goal is unreachable")


def _teacher_episode(env: pm.PixelMiniGrid, seed: int) -> tuple[float, int, bool]:
    """(return, length, success) of one teacher episode after ``reset(seed=seed)``."""
    teacher = pm.minigrid_teacher(env)
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, _ = env.step(int(teacher.predict(obs)[0]))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            return total, steps, bool(terminated)


def test_module_imports_without_minigrid_and_says_how_to_install() -> None:
    code = (
        "import sys\n"
        "sys.modules['minigrid'] = None\n"
        "import sail_sb3\n"
        "from sail_sb3.envs import minigrid as m\n"
        "try:\n"
        "    m.make_pixel_minigrid_empty()\n"
        "except ImportError as err:\n"
        "    print('ERR', err)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    assert "ERR" in out.stdout and 'pip install "sail-sb3[minigrid]"' in out.stdout


def test_action_and_direction_tables_match_minigrid() -> None:
    from minigrid.core.actions import Actions
    from minigrid.core.constants import DIR_TO_VEC

    assert pm.MINIGRID_ACTION_IDS == {a.name: int(a.value) for a in Actions}
    assert [tuple(int(c) for c in v) for v in DIR_TO_VEC] == list(pm._DIR_TO_VEC)


@pytest.mark.parametrize("env_id", [EMPTY_ID, DOORKEY_ID])
def test_spaces_and_observations(env_id: str) -> None:
    shape, names, max_steps = SPECS[env_id]
    env = gym.make(env_id)
    space = env.observation_space
    assert isinstance(space, gym.spaces.Box)
    assert space.shape == shape and space.dtype == np.uint8
    assert np.all(space.low == 0) and np.all(space.high == 255)
    assert env.action_space == gym.spaces.Discrete(len(names))
    base: Any = env.unwrapped
    assert base.max_steps == max_steps  # MiniGrid's own truncation
    pixel = pm._find_pixel_wrapper(env)
    assert pixel is not None and pixel.action_names == names
    assert pixel.minigrid_actions == tuple(int(minigrid.core.actions.Actions[a]) for a in names)
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.uint8 and obs.shape == shape and space.contains(obs)
    for action in range(len(names)):
        obs, reward, terminated, truncated, info = env.step(action)
        assert space.contains(obs) and isinstance(info, dict)
    env.close()


def test_kwargs_tile_size_and_render_mode_via_gym_make() -> None:
    env = gym.make(EMPTY_ID, tile_size=4, render_mode="rgb_array")
    obs, _ = env.reset(seed=1)
    assert obs.shape == (24, 24, 3) == env.observation_space.shape
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.ndim == 3 and frame.dtype == np.uint8
    env.close()
    env = gym.make(DOORKEY_ID, max_steps=7)
    base: Any = env.unwrapped
    assert base.max_steps == 7
    env.close()


def test_env_checkers_accept_the_envs() -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(pm.make_pixel_minigrid_doorkey(), skip_render_check=True)
        sb3_check_env(pm.make_pixel_minigrid_empty())


def test_reset_is_deterministic_given_a_seed_and_starts_differ() -> None:
    env_a, env_b = pm.make_pixel_minigrid_empty(), pm.make_pixel_minigrid_empty()
    starts = set()
    for seed in range(6):
        obs_a, _ = env_a.reset(seed=seed)
        obs_b, _ = env_b.reset(seed=seed)
        np.testing.assert_array_equal(obs_a, obs_b)
        base_a: Any = env_a.unwrapped
        base_b: Any = env_b.unwrapped
        assert tuple(base_a.agent_pos) == tuple(base_b.agent_pos)
        assert base_a.agent_dir == base_b.agent_dir
        starts.add(obs_a.tobytes())
    assert len(starts) > 1  # Empty-Random: the start cell / direction vary with the seed
    door_a, door_b = pm.make_pixel_minigrid_doorkey(), pm.make_pixel_minigrid_doorkey()
    np.testing.assert_array_equal(door_a.reset(seed=3)[0], door_b.reset(seed=3)[0])


def test_empty_action_mapping_and_visible_effects() -> None:
    env = pm.make_pixel_minigrid_empty()
    env.reset(seed=0)
    base: Any = env.unwrapped
    base.agent_pos, base.agent_dir = (1, 1), 0  # top-left cell, facing east: (2, 1) is free
    left, right, forward = range(3)

    before, *_ = env.step(left)  # a frame of the state (1, 1) facing north
    assert base.agent_dir == 3 and tuple(base.agent_pos) == (1, 1)
    after, *_ = env.step(right)
    assert base.agent_dir == 0 and tuple(base.agent_pos) == (1, 1)
    assert not np.array_equal(before, after)
    turned, *_ = env.step(right)
    assert base.agent_dir == 1 and not np.array_equal(after, turned)
    env.step(left)
    moved, *_ = env.step(forward)
    assert tuple(base.agent_pos) == (2, 1) and base.agent_dir == 0
    assert not np.array_equal(after, moved)
    # The agent's triangle moved one 8-pixel tile to the right.
    np.testing.assert_array_equal(moved[8:16, 16:24], after[8:16, 8:16])
    # Forward into the wall (north of row 1) changes neither the state nor the frame.
    facing_wall, *_ = env.step(left)
    assert base.agent_dir == 3
    blocked, *_ = env.step(forward)
    assert tuple(base.agent_pos) == (2, 1) and base.agent_dir == 3
    np.testing.assert_array_equal(facing_wall, blocked)


def _drive_until(env: pm.PixelMiniGrid, teacher: pm.MiniGridTeacher, action: int) -> np.ndarray:
    """Step the teacher's actions until it next wants ``action``; return the current frame."""
    obs = env.step(0)[0]  # a frame of the current state (turn, then turn back)
    obs = env.step(1)[0]
    for _ in range(50):
        chosen = teacher.act()
        if chosen == action:
            return obs
        obs, *_ = env.step(chosen)
    raise AssertionError(f"the teacher never chose action {action}")


@pytest.mark.parametrize("show_carried", [True, False])
def test_doorkey_pickup_and_toggle_are_visible(show_carried: bool) -> None:
    env = pm.make_pixel_minigrid_doorkey(show_carried=show_carried)
    env.reset(seed=5)
    base: Any = env.unwrapped
    teacher = pm.minigrid_teacher(env)
    pickup, toggle = 3, 4
    key_x, key_y = _cell(env, "key")
    ts = env.tile_size

    before = _drive_until(env, teacher, pickup)
    corner_before = before[:ts, :ts].copy()
    after, *_ = env.step(pickup)
    assert base.carrying is not None and base.carrying.type == "key"
    assert base.grid.get(key_x, key_y) is None
    assert not np.array_equal(before, after)
    # The key vanished from its tile ...
    assert not np.array_equal(
        before[key_y * ts : (key_y + 1) * ts, key_x * ts : (key_x + 1) * ts],
        after[key_y * ts : (key_y + 1) * ts, key_x * ts : (key_x + 1) * ts],
    )
    # ... and, with the cue, it is drawn in the top-left corner tile (a wall otherwise).
    if show_carried:
        key_tile = base.grid.render_tile(base.carrying, tile_size=ts).astype(np.uint8)
        np.testing.assert_array_equal(after[:ts, :ts], key_tile)
        assert not np.array_equal(corner_before, key_tile)
    else:
        np.testing.assert_array_equal(after[:ts, :ts], corner_before)

    door_x, door_y = _cell(env, "door")
    before = _drive_until(env, teacher, toggle)
    assert base.grid.get(door_x, door_y).is_locked
    after, *_ = env.step(toggle)
    door = base.grid.get(door_x, door_y)
    assert door.is_open and not door.is_locked
    tile = np.s_[door_y * ts : (door_y + 1) * ts, door_x * ts : (door_x + 1) * ts]
    assert not np.array_equal(before[tile], after[tile])


@pytest.mark.parametrize(
    ("factory", "seeds"),
    [(pm.make_pixel_minigrid_empty, (0, 1, 2)), (pm.make_pixel_minigrid_doorkey, (0, 1, 7))],
)
def test_teacher_succeeds_on_shortest_paths(
    factory: Callable[[], pm.PixelMiniGrid], seeds: tuple[int, ...]
) -> None:
    env = factory()
    base: Any = env.unwrapped
    max_steps = base.max_steps
    for seed in seeds:
        env.reset(seed=seed)
        optimum = _shortest_length(env)
        ret, length, success = _teacher_episode(env, seed)
        assert success, f"seed {seed}: the teacher did not reach the goal"
        assert length == optimum, f"seed {seed}: {length} steps, the shortest path has {optimum}"
        assert ret == pytest.approx(1.0 - 0.9 * length / max_steps)
        assert ret > 0.9


def test_teacher_batches_vec_envs_and_sb3_evaluation() -> None:
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecTransposeImage

    def make() -> gym.Env:
        return Monitor(pm.make_pixel_minigrid_doorkey())

    venv = VecTransposeImage(DummyVecEnv([make, make]))
    venv.seed(11)
    teacher = pm.minigrid_teacher(venv)
    obs = venv.reset()
    assert isinstance(obs, np.ndarray) and obs.shape == (2, 3, 40, 40)
    actions, state = teacher.predict(obs)
    assert state is None and actions.shape == (2,) and actions.dtype == np.int64
    np.testing.assert_array_equal(teacher(obs)[0], actions)
    returns, lengths = evaluate_policy(
        teacher, venv, n_eval_episodes=4, return_episode_rewards=True
    )
    assert isinstance(returns, list) and isinstance(lengths, list)
    assert len(returns) == 4 and min(returns) > 0.9 and max(lengths) < 25
    with pytest.raises(ValueError, match="neither one observation"):
        teacher.predict(obs[:1])
    venv.close()


def test_teacher_single_observation_returns_a_scalar() -> None:
    env = pm.make_pixel_minigrid_empty()
    obs, _ = env.reset(seed=4)
    teacher = pm.minigrid_teacher(env)
    action, _ = teacher.predict(obs)
    assert action.shape == () and action.dtype == np.int64
    assert env.action_space.contains(np.int64(action))
    batch, _ = teacher.predict(obs[None])
    assert batch.shape == (1,) and int(batch[0]) == int(action)
    with pytest.raises(ValueError, match="neither one observation"):
        teacher.predict(obs[:10])


def test_cnn_policy_builds_on_the_frames() -> None:
    from stable_baselines3 import PPO

    env = pm.make_pixel_minigrid_doorkey()
    model = PPO("CnnPolicy", env, n_steps=8, batch_size=8, device="cpu")
    assert model.env is not None
    obs = model.env.reset()
    assert isinstance(obs, np.ndarray) and obs.shape == (1, 3, 40, 40)  # VecTransposeImage
    action, _ = model.predict(obs)
    assert action.shape == (1,) and 0 <= int(action[0]) < 5


def test_bad_input_raises_clear_errors() -> None:
    env = pm.make_pixel_minigrid_doorkey()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"outside Discrete\(5\)"):
        env.step(5)
    with pytest.raises(ValueError, match="integer action"):
        env.step(1.5)
    with pytest.raises(ValueError, match="one action"):
        env.step(np.array([1, 2]))
    with pytest.raises(ValueError, match="tile_size"):
        pm.make_pixel_minigrid_empty(tile_size=0)
    with pytest.raises(TypeError, match="tile_size"):
        pm.make_pixel_minigrid_empty(tile_size=2.5)
    with pytest.raises(ValueError, match="render_mode"):
        pm.make_pixel_minigrid_empty(render_mode="rgb")
    with pytest.raises(ValueError, match="unknown MiniGrid action"):
        pm.make_pixel_minigrid("MiniGrid-Empty-6x6-v0", ["left", "jump"])
    with pytest.raises(ValueError, match="distinct"):
        pm.make_pixel_minigrid("MiniGrid-Empty-6x6-v0", ["left", "left"])
    with pytest.raises(ValueError, match="not a registered MiniGrid id"):
        pm.make_pixel_minigrid("CartPole-v1", ["left"])
    with pytest.raises(ValueError, match="not pixel MiniGrid envs"):
        pm.minigrid_teacher(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="policy"):
        pm.rollout_stats(pm.make_pixel_minigrid_empty, "expert")


def test_rollout_stats_random_policy_is_worse_than_the_teacher() -> None:
    teacher = pm.rollout_stats(pm.make_pixel_minigrid_empty, "teacher", range(5))
    random = pm.rollout_stats(pm.make_pixel_minigrid_empty, "random", range(5))
    assert teacher.success_rate == 1.0 and len(teacher.returns) == 5
    assert teacher.mean_return > random.mean_return
    assert random.mean_length > teacher.mean_length
