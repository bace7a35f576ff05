"""Checkpoints saved on the other dependency stack load, act the same and keep training.

The zips under ``tests/data/`` were written by ``python -m tests.data.make_checkpoints`` on
the compat stack (SB3 2.2.1, gymnasium 0.29, numpy 1) and on the latest stack (SB3 2.9,
gymnasium 1.x, numpy 2); every stack loads both.
"""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from sail_sb3 import BCO, SAIL
from sail_sb3.common.lfo import CHECKPOINT_FORMAT
from sail_sb3.demos import collect_trajectories
from sail_sb3.teachers import scripted_teacher

DATA = Path(__file__).resolve().parent / "data"
#: (algorithm, env id, file name part of the env): Discrete and Box actions.
MODELS = [(SAIL, "CartPole-v1", "cartpole"), (BCO, "CartPole-v1", "cartpole")]
MODELS.append((SAIL, "Pendulum-v1", "pendulum"))
CASES = [(*m, stack) for m in MODELS for stack in ("compat", "latest")]


@pytest.mark.parametrize(
    ("cls", "env_id", "name", "stack"),
    CASES,
    ids=[f"{c.__name__}-{n}-{s}" for c, _, n, s in CASES],
)
def test_checkpoint_of_either_stack_loads_and_continues(cls, env_id, name, stack):
    stem = f"{cls.__name__.lower()}-{name}-{stack}"
    expected = json.loads((DATA / f"{stem}.json").read_text())
    saved_numpy = expected["versions"]["numpy"]
    assert saved_numpy.startswith(
        "1." if stack == "compat" else "2."
    )  # the fixture is what it says

    demos = collect_trajectories(scripted_teacher(env_id), env_id, 2, seed=0)
    model = cls.load(DATA / f"{stem}.zip", env=env_id, demonstrations=demos)
    actions, _ = model.predict(np.asarray(expected["observations"], np.float32), deterministic=True)
    np.testing.assert_allclose(actions, expected["actions"], rtol=0, atol=1e-6)
    assert actions.dtype == model.action_space.dtype
    assert model.num_timesteps == expected["num_timesteps"]
    assert len(model.idm_buffer) == expected["idm_buffer"]
    assert model.replay_buffer.n_transitions == expected["replay_buffer"]
    # training goes on from the saved state, on this stack
    model.learn(300, reset_num_timesteps=False)
    assert model.num_timesteps >= expected["num_timesteps"] + 300


def test_checkpoint_of_a_newer_format_is_explained(tmp_path):
    src = DATA / "sail-cartpole-latest.zip"
    dst = tmp_path / "future.zip"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            payload = zin.read(item.filename)
            if item.filename == "data":
                data = json.loads(payload)
                data["checkpoint_format"] = CHECKPOINT_FORMAT + 1
                data["saved_with"] = {"sail_sb3": "9.0.0"}
                payload = json.dumps(data).encode()
            zout.writestr(item, payload)
    with pytest.raises(ValueError, match=r"sail_sb3 9\.0\.0 with checkpoint format 2.*upgrade"):
        SAIL.load(dst)
    # the original, copied as is, still loads
    shutil.copy(src, tmp_path / "same.zip")
    assert SAIL.load(tmp_path / "same.zip").checkpoint_format == CHECKPOINT_FORMAT


def test_only_the_spelling_of_unbounded_is_forgiven():
    import gymnasium as gym
    from gymnasium import spaces

    from sail_sb3.common.lfo import same_space

    big = np.finfo(np.float32).max
    as_max = spaces.Box(np.array([-4.8, -big]), np.array([4.8, big]), dtype=np.float32)
    as_inf = spaces.Box(np.array([-4.8, -np.inf]), np.array([4.8, np.inf]), dtype=np.float32)
    narrower = spaces.Box(np.array([-2.4, -np.inf]), np.array([2.4, np.inf]), dtype=np.float32)
    assert same_space(as_max, as_inf) and same_space(as_inf, as_max)
    assert not same_space(as_inf, narrower)
    assert not same_space(as_inf, spaces.Box(-1, 1, shape=(3,), dtype=np.float32))

    # a really different space still fails set_env / load, naming the spaces
    model = SAIL.load(DATA / "sail-cartpole-latest.zip")
    env = gym.make("CartPole-v1")
    env.observation_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        model.set_env(env)
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        SAIL.load(DATA / "sail-cartpole-latest.zip", env=env)
