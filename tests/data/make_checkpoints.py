"""Write the cross-stack checkpoints that ``tests/test_cross_stack.py`` loads.

Run once per dependency stack (each writes the files named after its stack):

    .venv-compat/bin/python -m tests.data.make_checkpoints   # SB3 2.2.1, gymnasium 0.29, numpy 1
    .venv-latest/bin/python -m tests.data.make_checkpoints   # SB3 2.9, gymnasium 1.x, numpy 2

Each writes ``<algo>-<env>-<stack>.zip`` (saved with its buffers) and a ``.json`` beside it
with held-out observations, the greedy actions the model takes on them, its ``num_timesteps``
and buffer sizes, and the versions it was saved with: SAIL and BCO on CartPole (Discrete
actions) and SAIL on Pendulum (Box actions). ``--only pendulum`` writes only the latter.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np

from sail_sb3 import BCO, SAIL
from sail_sb3.common.compat import versions
from sail_sb3.demos import collect_trajectories
from sail_sb3.teachers import scripted_teacher

HERE = Path(__file__).resolve().parent
#: Small networks and loop settings: the checkpoint files stay a few hundred KiB.
SMALL = dict(
    n_random_steps=400,
    n_steps=128,
    policy_gradient_steps=20,
    idm_gradient_steps=20,
    idm_net_arch=(16, 16),
    policy_kwargs={"net_arch": [16, 16]},
    idm_buffer_size=2000,
    replay_buffer_size=1000,
)
SAIL_SMALL = dict(
    disc_seq_len=8, disc_gradient_steps=2, disc_hidden_size=8, generator_net_arch=(16, 16)
)


def stack_name() -> str:
    return "compat" if gym.__version__.startswith("0.") else "latest"


def held_out_observations(env_id: str, n: int = 32) -> np.ndarray:
    env = gym.make(env_id)
    env.action_space.seed(0)
    obs, _ = env.reset(seed=2_000_000)
    out = []
    for _ in range(n):
        out.append(obs)
        obs, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            obs, _ = env.reset()
    return np.asarray(out, dtype=np.float32)


#: (algorithm, extra arguments, env id, file name part of the env)
CASES = [
    (SAIL, SAIL_SMALL, "CartPole-v1", "cartpole"),
    (BCO, {"alpha": 0.5}, "CartPole-v1", "cartpole"),
    (SAIL, SAIL_SMALL, "Pendulum-v1", "pendulum"),
]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--only", default=None, help="write only this env's files (e.g. pendulum)")
    args = parser.parse_args(argv)
    stack = stack_name()
    for cls, extra, env_id, name in CASES:
        if args.only and name != args.only:
            continue
        teacher = scripted_teacher(env_id)
        demos = collect_trajectories(teacher, env_id, 3, seed=0)
        obs = held_out_observations(env_id)
        model = cls("MlpPolicy", env_id, demonstrations=demos, seed=0, **SMALL, **extra)
        model.learn(800)
        stem = f"{cls.__name__.lower()}-{name}-{stack}"
        model.save(HERE / f"{stem}.zip", include_buffers=True)
        actions, _ = model.predict(obs, deterministic=True)
        record = {
            "algo": cls.__name__,
            "env": env_id,
            "observations": obs.tolist(),
            "actions": np.asarray(actions).tolist(),
            "num_timesteps": int(model.num_timesteps),
            "idm_buffer": len(model.idm_buffer),
            "replay_buffer": model.replay_buffer.n_transitions,
            "versions": versions(),
        }
        (HERE / f"{stem}.json").write_text(json.dumps(record, indent=1) + "\n")
        print(stem, (HERE / f"{stem}.zip").stat().st_size, "bytes")


if __name__ == "__main__":
    main()
