"""`make demo`: SAIL end to end on CartPole, next to imitation's BC on the same demonstrations.

teacher (committed PPO zip, else the scripted controller) -> N demonstrations (imitation's
``TrajectoryWithRew``) -> SAIL from the observations only, and imitation's BC from the
observations *and* the teacher's actions -> AER and P of both on 100 held-out episodes.

    python -m benchmarks.demo [--env CartPole-v1] [--demos 10] [--timesteps 30000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from sail_sb3 import SAIL
from sail_sb3.common.compat import imitation_available, resolve_env_id
from sail_sb3.demos import collect_trajectories
from sail_sb3.evaluation import evaluate, evaluate_performance, random_return
from sail_sb3.teachers import load_teacher


def train_bc(env_id: str, trajectories: list, seed: int, epochs: int) -> object:
    """imitation's BC on the teacher's (observation, action) pairs."""
    import gymnasium as gym
    from imitation.algorithms import bc
    from imitation.data import rollout

    env = gym.make(resolve_env_id(env_id))
    trainer = bc.BC(
        observation_space=env.observation_space,
        action_space=env.action_space,
        demonstrations=rollout.flatten_trajectories(trajectories),
        rng=np.random.default_rng(seed),
    )
    trainer.train(n_epochs=epochs)
    return trainer.policy


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", default="CartPole-v1", help="environment id")
    parser.add_argument("--demos", type=int, default=10, help="teacher trajectories")
    parser.add_argument("--timesteps", type=int, default=30_000, help="SAIL env-step budget")
    parser.add_argument("--bc-epochs", type=int, default=10, help="epochs of imitation's BC")
    parser.add_argument("--episodes", type=int, default=100, help="evaluation episodes")
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)

    teacher = load_teacher(args.env, kind="auto")
    print(f"teacher: {type(teacher).__name__}")
    trajectories = collect_trajectories(teacher, args.env, args.demos, seed=args.seed)
    print(f"{len(trajectories)} demonstrations, {sum(len(t) for t in trajectories)} transitions")
    refs = (
        random_return(args.env, n_episodes=args.episodes),
        evaluate(teacher, args.env, n_episodes=args.episodes),
    )

    rows = []
    start = time.perf_counter()
    sail = SAIL("MlpPolicy", args.env, demonstrations=trajectories, seed=args.seed)
    sail.learn(args.timesteps, progress_bar=True)
    rows.append(
        (
            "SAIL (observations only)",
            time.perf_counter() - start,
            evaluate_performance(
                sail, args.env, teacher, n_episodes=args.episodes, references=refs
            ),
        )
    )
    if imitation_available():
        start = time.perf_counter()
        bc_policy = train_bc(args.env, trajectories, args.seed, args.bc_epochs)
        rows.append(
            (
                "imitation BC (observations + actions)",
                time.perf_counter() - start,
                evaluate_performance(
                    bc_policy, args.env, teacher, n_episodes=args.episodes, references=refs
                ),
            )
        )
    else:
        print("imitation is not installed: BC skipped (pip install 'sail-sb3[imitation]')")

    print(
        f"\n{args.env}: random {refs[0].mean_return:.1f}, teacher {refs[1].mean_return:.1f} "
        f"({args.episodes} held-out episodes)"
    )
    print(f"{'method':40s} {'AER':>16s} {'P':>7s} {'train s':>8s}")
    for name, wall, res in rows:
        aer = f"{res.model.mean_return:.1f} +- {res.model.std_return:.1f}"
        print(f"{name:40s} {aer:>16s} {res.performance:7.3f} {wall:8.1f}")


if __name__ == "__main__":
    main()
