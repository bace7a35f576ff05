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


ALGOS = {
    "SAIL": (SAIL, dict(disc_seq_len=8)),
    "BCO": (BCO, dict(alpha=0.5)),
    "IUPE": (IUPE, dict(goal_fn=lambda t: bool(t.terminated))),
}


def make(name, env, demos):
    cls, extra = ALGOS[name]
    return cls("MlpPolicy", env, demos, seed=0, **FAST, **extra)


@pytest.mark.parametrize("name", ALGOS)
def test_env_error_surfaces_and_model_stays_usable(name, tmp_path, demos):
    model = make(name, CrashingWalk(450), demos)
    with pytest.raises(RuntimeError, match="simulator exploded") as info:
        model.learn(2000)
    assert info.traceback[-1].name == "step"  # the env's own frame, not a re-raise of ours
    obs = np.zeros((3, 1), dtype=np.float32)
    model.predict(obs, deterministic=True)
    model.save(tmp_path / "after_crash")
    model.set_env(WalkEnv())
    model.learn(300, reset_num_timesteps=False)  # keeps training with the same buffers


class Interrupts(BaseCallback):
    """Stops learn() at env step 350: by KeyboardInterrupt, by returning False, or by an error."""

    def __init__(self, how: str) -> None:
        super().__init__()
        self.how = how

    def _on_step(self) -> bool:
        if self.n_calls == 350:
            if self.how == "keyboard-interrupt":
                raise KeyboardInterrupt
            if self.how == "callback-error":
                raise ValueError("callback failed")
            return False
        return True


@pytest.mark.parametrize("how", ["keyboard-interrupt", "callback-returns-false", "callback-error"])
@pytest.mark.parametrize("name", ALGOS)
def test_interrupted_learn_leaves_a_savable_model(name, how, tmp_path, demos):
    model = make(name, WalkEnv(), demos)
    if how == "callback-returns-false":
        model.learn(2000, callback=Interrupts(how))
    else:
        with pytest.raises(KeyboardInterrupt if how == "keyboard-interrupt" else ValueError):
            model.learn(2000, callback=Interrupts(how))
    assert model.num_timesteps == 350
    model.save(tmp_path / "interrupted", include_buffers=True)
    cls = ALGOS[name][0]
    loaded = cls.load(tmp_path / "interrupted", env=WalkEnv(), demonstrations=demos)
    assert loaded.num_timesteps == 350
    assert len(loaded.idm_buffer) == len(model.idm_buffer) > 0
    obs = np.linspace(-5, 5, 11, dtype=np.float32).reshape(-1, 1)
    np.testing.assert_array_equal(
        model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0]
    )
    if name == "IUPE":  # goal_fn is code, not saved: hand it back
        loaded.goal_fn = ALGOS[name][1]["goal_fn"]
    loaded.learn(300, reset_num_timesteps=False)  # continues from the checkpoint
    assert loaded.num_timesteps >= 650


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


@pytest.mark.parametrize("name", ALGOS)
def test_runs_depend_only_on_the_model_seed(name, demos):
    """Same seed -> same actions and losses, whatever the global numpy/torch/random state."""
    import random

    def run(global_seed: int):
        model = make(name, WalkEnv(), demos)
        np.random.seed(global_seed)  # noqa: NPY002 (the legacy global state is what is tested)
        th.manual_seed(global_seed)
        random.seed(global_seed)
        model.learn(700)
        obs = np.linspace(-5, 5, 21, dtype=np.float32).reshape(-1, 1)
        with th.no_grad():
            logits = model.policy.action_params(th.as_tensor(obs)).numpy()
        return model.predict(obs, deterministic=True)[0], dict(model.last_train_stats), logits

    a_actions, a_stats, a_logits = run(1)
    b_actions, b_stats, b_logits = run(2)
    np.testing.assert_array_equal(a_actions, b_actions)
    np.testing.assert_array_equal(a_logits, b_logits)  # bit-identical weights
    assert a_stats == b_stats and len(a_stats) > 0
