"""Which behavioural-cloning loss for Box actions: Gaussian NLL or MSE on the mean?

Two measurements on each continuous environment, with the scripted teacher (4 teacher
trajectories, seeds 0..3) and held-out evaluation episodes (from ``EVAL_SEED``):

1. **labelled**: pi (``LfOPolicy``, the default 2 x 32 network) cloned on the teacher's *true*
   actions, 3000 minibatches of 128, with each loss: isolates the loss from the inverse model;
2. **sail**: SAIL with ``bc_loss="nll"`` and ``bc_loss="mse"`` through the benchmark harness
   (``--timesteps`` env steps, the defaults otherwise).

    python -m benchmarks.bc_loss --envs Pendulum-v1 --seeds 3 --timesteps 50000 --workers 2
    python -m benchmarks.bc_loss --envs Pendulum-v1 --teacher trained --net-arch 64,64 --skip-sail

``--teacher trained`` clones the committed SAC teacher instead of the scripted one, and
``--net-arch`` sets pi's hidden widths of the labelled part (default: the paper's 32,32).

Records go to ``benchmarks/results/bc_loss.jsonl`` (resumable); the summary to
``benchmarks/results/bc_loss.md``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.executors import add_executor_args, executor_from_args
from benchmarks.harness import RESULTS_DIR, Cell, load_records, run_cells
from benchmarks.probes import write_summary
from sail_sb3.common.compat import versions
from sail_sb3.common.policies import ACTIVATIONS

ENVS = ("Pendulum-v1", "MountainCarContinuous-v0")
LOSSES = ("nll", "mse")


def fit_policy(pi: Any, obs: Any, targets: Any, *, loss: str, seed: int) -> None:
    """Behavioural cloning of ``pi`` (an ``LfOPolicy``) on ``targets`` (internal actions):
    3000 seeded minibatches of 128, Gaussian NLL (``loss="nll"``) or MSE on the mean."""
    import torch as th

    head = pi.action_head
    gen = th.Generator().manual_seed(seed)
    for _ in range(3000):
        idx = th.randint(len(obs), (128,), generator=gen)
        params = pi.action_params(obs[idx])
        if loss == "nll":
            value = -head.log_prob(params, targets[idx]).mean()
        else:
            value = head.mean_loss(params, targets[idx])
        pi.optimizer.zero_grad()
        value.backward()
        pi.optimizer.step()


def clone_on_true_actions(
    env_id: str,
    loss: str,
    seed: int,
    n_demos: int,
    episodes: int,
    *,
    teacher_kind: str = "scripted",
    net_arch: tuple[int, ...] = (32, 32),
    obs_norm: str = "teacher",
    ortho_init: bool = False,
    activation: str = "ReLU",
) -> dict:
    """P of pi (hidden widths ``net_arch``, hidden activation ``activation``, a name of
    :data:`~sail_sb3.common.policies.ACTIVATIONS`) cloned on the true actions of the teacher of
    kind ``teacher_kind`` with ``loss``."""
    import gymnasium as gym
    import torch as th

    from sail_sb3.common.compat import resolve_env_id
    from sail_sb3.common.policies import LfOPolicy
    from sail_sb3.demos import collect_trajectories
    from sail_sb3.evaluation import evaluate_performance
    from sail_sb3.teachers import load_teacher

    th.set_num_threads(1)
    th.manual_seed(seed)
    teacher = load_teacher(env_id, kind=teacher_kind)  # type: ignore[arg-type]
    trajs = collect_trajectories(teacher, env_id, n_demos, seed=0)
    obs = th.as_tensor(np.concatenate([t.obs[:-1] for t in trajs]), dtype=th.float32)
    env = gym.make(resolve_env_id(env_id))
    pi = LfOPolicy(
        env.observation_space,
        env.action_space,
        net_arch=net_arch,
        activation_fn=ACTIVATIONS[activation],
        ortho_init=ortho_init,
    )
    if obs_norm == "teacher":
        pi.obs_norm.fit(obs)
    elif obs_norm == "none":  # raw observations, as LfOAlgorithm(policy_obs_norm="none")
        pi.disable_input_normalizer()
    else:  # "teacher+random": as LfOAlgorithm(policy_obs_norm="teacher+random") does, with
        # the states of |A| x 5000 uniform-random steps (seeded, far from the eval seeds)
        from sail_sb3.evaluation import RandomPolicy

        n_random = int(np.prod(env.action_space.shape or (1,))) * 5000
        random_obs: list[np.ndarray] = []
        episode = 0
        while sum(len(o) for o in random_obs) < n_random:
            (traj,) = collect_trajectories(
                RandomPolicy(env.action_space, seed=seed), env_id, 1, seed=100_000 + episode
            )
            random_obs.append(np.asarray(traj.obs[:-1], dtype=np.float32))
            episode += 1
        both = np.concatenate([obs.numpy(), *random_obs])[: len(obs) + n_random]
        pi.obs_norm.fit(both)
    acts = pi.action_head.to_internal(np.concatenate([t.acts for t in trajs]), pi.device)
    start = time.perf_counter()
    fit_policy(pi, obs, acts, loss=loss, seed=seed)
    wall = time.perf_counter() - start
    res = evaluate_performance(pi, env_id, teacher=teacher, n_episodes=episodes)
    return {
        "key": _labelled_key(
            loss, env_id, n_demos, seed, teacher_kind, net_arch, obs_norm, ortho_init, activation
        ),
        "part": "labelled",
        "variant": loss,
        "env": env_id,
        "teacher": teacher_kind,
        "net_arch": list(net_arch),
        "obs_norm": obs_norm,
        "ortho_init": ortho_init,
        "activation": activation,
        "seed": seed,
        "n_demos": n_demos,
        "eval_episodes": episodes,
        "p": res.performance,
        "aer": res.model.mean_return,
        "teacher_return": res.teacher.mean_return,
        "random_return": res.random.mean_return,
        "train_wall_s": round(wall, 2),
        "versions": versions(),
    }


def _labelled_key(
    loss: str,
    env: str,
    n: int,
    seed: int,
    teacher: str,
    net_arch: tuple[int, ...],
    obs_norm: str = "teacher",
    ortho_init: bool = False,
    activation: str = "ReLU",
) -> str:
    key = f"labelled|{loss}|{env}|{n}|{seed}"
    if teacher != "scripted" or tuple(net_arch) != (32, 32):
        key += f"|{teacher}|{'x'.join(map(str, net_arch))}"
    if obs_norm != "teacher":
        key += f"|{obs_norm}"
    if ortho_init:
        key += "|ortho"
    if activation != "ReLU":
        key += f"|{activation}"
    return key


def _table(records: list[dict]) -> list[str]:
    rows = [
        "| part | bc_loss | env | teacher | pi widths | pi activation | pi standardised on "
        "| pi init | trajectories | episodes | SAIL env steps | runs | P mean | P std | P min |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    groups: dict[tuple[str, ...], list[float]] = {}
    for r in records:
        part = r.get("part", "sail")
        arch = r.get("net_arch") or (r.get("kwargs", {}).get("policy_kwargs") or {}).get(
            "net_arch", [32, 32]
        )
        norm = r.get("obs_norm") or r.get("kwargs", {}).get("policy_obs_norm", "teacher")
        ortho = r.get("ortho_init") or (r.get("kwargs", {}).get("policy_kwargs") or {}).get(
            "ortho_init", False
        )
        key = (
            part,
            r["variant"],
            r["env"],
            r.get("teacher", "scripted"),
            "x".join(map(str, arch)),
            r.get("activation", "ReLU"),
            norm,
            "orthogonal" if ortho else "torch default",
            str(r["n_demos"]),
            str(r["eval_episodes"]),
            str(r["timesteps"]) if part == "sail" else "-",
        )
        groups.setdefault(key, []).append(r["p"])
    for key, ps in sorted(groups.items()):
        rows.append(
            f"| {' | '.join(key)} | {len(ps)} "
            f"| {np.mean(ps):.3f} | {np.std(ps):.3f} | {np.min(ps):.3f} |"
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--envs", default=",".join(ENVS), help="comma-separated env ids")
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..n-1")
    parser.add_argument("--demos", type=int, default=4, help="teacher trajectories")
    parser.add_argument("--timesteps", type=int, default=50_000, help="SAIL env steps")
    parser.add_argument("--episodes", type=int, default=100, help="held-out episodes")
    add_executor_args(parser)
    parser.add_argument("--skip-sail", action="store_true", help="only the labelled part")
    parser.add_argument(
        "--teacher", default="scripted", choices=["scripted", "trained"], help="teacher kind"
    )
    parser.add_argument(
        "--net-arch", default="32,32", help="pi's hidden widths in the labelled part"
    )
    parser.add_argument(
        "--obs-norm",
        default="teacher",
        choices=["teacher", "teacher+random", "none"],
        help="states pi's standardisation is fitted on, in the labelled part (none: raw "
        "observations)",
    )
    parser.add_argument(
        "--ortho-init",
        action="store_true",
        help="initialise pi as SB3 does (LfOPolicy(ortho_init=True)), in the labelled part",
    )
    parser.add_argument(
        "--activation",
        default="ReLU",
        choices=sorted(ACTIVATIONS),
        help="pi's hidden activation in the labelled part (LfOPolicy's default: ReLU; SB3's "
        "ActorCriticPolicy and so imitation's BC: Tanh)",
    )
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "bc_loss.jsonl")
    args = parser.parse_args(argv)
    envs = [e for e in args.envs.split(",") if e]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    done = {r["key"]: r for r in load_records(args.out)} if args.out.exists() else {}
    arch = tuple(int(w) for w in args.net_arch.split(","))
    for env in envs:
        for loss in LOSSES:
            for seed in range(args.seeds):
                key = _labelled_key(
                    loss,
                    env,
                    args.demos,
                    seed,
                    args.teacher,
                    arch,
                    args.obs_norm,
                    args.ortho_init,
                    args.activation,
                )
                if key in done:
                    if done[key]["eval_episodes"] != args.episodes:
                        raise SystemExit(
                            f"{args.out} holds {key} evaluated on "
                            f"{done[key]['eval_episodes']} episodes, not --episodes "
                            f"{args.episodes}: pass that, or another --out"
                        )
                    continue
                record = clone_on_true_actions(
                    env,
                    loss,
                    seed,
                    args.demos,
                    args.episodes,
                    teacher_kind=args.teacher,
                    net_arch=arch,
                    obs_norm=args.obs_norm,
                    ortho_init=args.ortho_init,
                    activation=args.activation,
                )
                with args.out.open("a") as f:
                    f.write(json.dumps(record) + "\n")
                print(key, f"P={record['p']:.3f}", flush=True)
    if not args.skip_sail:
        cells = [
            Cell(
                algo="sail",
                env=env,
                seed=seed,
                n_demos=args.demos,
                timesteps=args.timesteps,
                teacher=args.teacher,
                variant=loss,
                kwargs=(("bc_loss", loss),),
                eval_episodes=args.episodes,
            )
            for env in envs
            for loss in LOSSES
            for seed in range(args.seeds)
        ]
        run_cells(cells, args.out, executor=executor_from_args(args))
    write_summary(
        args.out,
        _table(load_records(args.out)),
        argv,
        "bc_loss",
        "labelled = pi cloned on the teacher's true actions (no inverse model), sail = SAIL "
        "with that `bc_loss`; trajectories, held-out evaluation episodes and SAIL's env steps "
        "per row.",
    )


if __name__ == "__main__":
    main()
