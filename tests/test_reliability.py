"""Failure modes of the LfO family: bad files, NaN losses, crashing envs and callbacks."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from sail_sb3 import BCO, IUPE, SAIL
from sail_sb3.demos import collect_trajectories
from tests.envs import WalkEnv, walk_teacher

FAST = dict(n_random_steps=300, n_steps=64, policy_gradient_steps=10, idm_gradient_steps=10)


@pytest.fixture(scope="module")
def demos():
    return collect_trajectories(walk_teacher, WalkEnv(), 5, seed=0)


@pytest.fixture()
def saved(tmp_path, demos):
    model = SAIL("MlpPolicy", WalkEnv(), demos, seed=0, disc_seq_len=8, **FAST).learn(500)
    model.save(tmp_path / "sail.zip")
    return model, tmp_path / "sail.zip"


def test_model_of_another_algorithm(saved):
    _, path = saved
    with pytest.raises(ValueError, match="holds a SAIL model, not BCO"):
        BCO.load(path)


def test_truncated_zip(saved, tmp_path):
    _, path = saved
    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(ValueError, match="zip"):
        SAIL.load(truncated)


def test_file_that_is_not_a_model(tmp_path):
    path = tmp_path / "notes.zip"
    path.write_text("not a model")
    with pytest.raises(ValueError, match="zip"):
        SAIL.load(path)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        SAIL.load(tmp_path / "nothing_here.zip")


def test_nan_loss_names_the_model_and_iteration(demos):
    model = IUPE("MlpPolicy", WalkEnv(), demos, seed=0, goal_fn=lambda t: True, **FAST)
    model.learn(400)
    with th.no_grad():
        for p in model.idm.parameters():
            p.fill_(float("nan"))
    with pytest.raises(FloatingPointError, match=r"model M is nan at iteration \d+"):
        model.learn(400, reset_num_timesteps=False)


class CrashingWalk(WalkEnv):
    """Raises inside step after a number of steps."""

    def __init__(self, crash_after: int) -> None:
        super().__init__()
        self.crash_after = crash_after
        self.n = 0

    def step(self, action):
        self.n += 1
        if self.n == self.crash_after:
            raise RuntimeError("simulator exploded")
        return super().step(action)


def test_env_error_surfaces_and_model_stays_usable(tmp_path, demos):
    model = SAIL("MlpPolicy", CrashingWalk(450), demos, seed=0, disc_seq_len=8, **FAST)
    with pytest.raises(RuntimeError, match="simulator exploded"):
        model.learn(2000)
    obs = np.zeros((3, 1), dtype=np.float32)
    model.predict(obs, deterministic=True)
    model.save(tmp_path / "after_crash")
    model.set_env(WalkEnv())
    model.learn(300, reset_num_timesteps=False)  # keeps training with the same buffers


class Raises(BaseCallback):
    def _on_step(self) -> bool:
        if self.n_calls == 350:
            raise KeyboardInterrupt
        return True


def test_interrupted_learn_leaves_a_savable_model(tmp_path, demos):
    model = BCO("MlpPolicy", WalkEnv(), demos, seed=0, alpha=0.5, **FAST)
    with pytest.raises(KeyboardInterrupt):
        model.learn(2000, callback=Raises())
    assert model.num_timesteps == 350
    model.save(tmp_path / "interrupted")
    loaded = BCO.load(tmp_path / "interrupted", env=WalkEnv(), demonstrations=demos)
    assert loaded.num_timesteps == 350
    obs = np.linspace(-5, 5, 11, dtype=np.float32).reshape(-1, 1)
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0]
    )


SAVE_LOOP = """
import sys
from sail_sb3 import SAIL
model = SAIL.load(sys.argv[1])
print("ready", flush=True)
while True:
    model.save(sys.argv[1])
"""


def test_process_killed_while_saving_leaves_a_loadable_checkpoint(saved, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    _, path = saved
    proc = subprocess.Popen(
        [sys.executable, "-c", SAVE_LOOP, str(path)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        time.sleep(1.0)  # many saves are under way by now
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    SAIL.load(path)  # the checkpoint is whole: the previous or the new save, never a torn one
