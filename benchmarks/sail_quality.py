"""SAIL quality and speed benchmark (issue "SAIL algorithm").

25 teacher trajectories, 5 seeds, 100 held-out evaluation episodes per run, on CartPole-v1,
MountainCar-v0, Acrobot-v1 and LunarLander. Targets: P >= 0.99 on the classic-control envs
within 100k env steps, LunarLander >= 0.90; CartPole to P >= 0.99 in under 60 s wall.

    python -m benchmarks.sail_quality --workers 2

Results are appended to ``benchmarks/results/sail_quality.jsonl`` (finished cells are
skipped on re-run); a summary table is printed and written to
``benchmarks/results/sail_quality.md``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

import numpy as np

from benchmarks.executors import add_executor_args, executor_from_args
from benchmarks.harness import (
    RESULTS_DIR,
    Cell,
    first_reaching,
    load_records,
    run_cells,
    summarize,
)
from sail_sb3.common.compat import canonical_env_name, versions

ENVS = ["CartPole-v1", "MountainCar-v0", "Acrobot-v1", "LunarLander"]
BUDGETS = {
    "CartPole-v1": 100_000,
    "MountainCar-v0": 100_000,
    "Acrobot-v1": 100_000,
    "LunarLander": 200_000,
}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--envs", default=",".join(ENVS), help="comma-separated env ids")
    parser.add_argument("--seeds", type=int, default=5, help="number of seeds (0..n-1)")
    parser.add_argument("--demos", type=int, default=25, help="teacher trajectories")
    parser.add_argument(
        "--teacher",
        default="trained",
        choices=["trained", "scripted"],
        help="teacher kind the demonstrations come from",
    )
    parser.add_argument(
        "--timesteps",
        type=int,
        default=None,
        help="env-step budget per run (default: per-env budget of the issue)",
    )
    parser.add_argument("--episodes", type=int, default=100, help="evaluation episodes")
    parser.add_argument(
        "--curve-freq",
        type=int,
        default=10_000,
        help="evaluate a learning curve every this many env steps (0: off)",
    )
    parser.add_argument(
        "--variant",
        default="default",
        help="name of the SAIL configuration (recorded with the results)",
    )
    parser.add_argument("--kwargs", default="{}", help="JSON of SAIL constructor arguments")
    add_executor_args(parser)
    parser.add_argument(
        "--out", type=Path, default=RESULTS_DIR / "sail_quality.jsonl", help="JSONL results file"
    )
    cli = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(cli)
    kwargs = tuple(sorted(json.loads(args.kwargs).items()))
    envs = args.envs.split(",")
    cells = [
        Cell(
            algo="sail",
            env=env,
            seed=seed,
            n_demos=args.demos,
            timesteps=args.timesteps or BUDGETS[canonical_env_name(env)],
            teacher=args.teacher,
            variant=args.variant,
            kwargs=kwargs,
            eval_episodes=args.episodes,
            curve_freq=args.curve_freq,
        )
        for env in envs
        for seed in range(args.seeds)
    ]
    run_cells(cells, args.out, executor=executor_from_args(args))
    records = [r for r in load_records(args.out) if r["n_demos"] == args.demos]
    lines = [
        "| variant | env | teacher | runs | P mean | P std | AER | env steps | train s "
        "| runs reaching P >= 0.99 on the curve | median steps / s to get there |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (_, variant, env, teacher), s in sorted(summarize(records).items()):
        rs = [
            r
            for r in records
            if r["variant"] == variant
            and r["teacher"] == teacher
            and canonical_env_name(r["env"]) == env
        ]
        points = [first_reaching(r, 0.99) for r in rs]
        reached = [(p["timesteps"], p["wall_s"]) for p in points if p is not None]
        when = (
            f"{np.median([f[0] for f in reached]):.0f} / {np.median([f[1] for f in reached]):.1f}"
            if reached
            else "-"
        )
        lines.append(
            f"| {variant} | {env} | {teacher} | {s['n']} | {s['p_mean']:.3f} | {s['p_std']:.3f} "
            f"| {s['aer_mean']:.1f} | {rs[0]['env_steps']} | {s['wall_s']:.0f} "
            f"| {len(reached)}/{len(rs)} | {when} |"
        )
    table = "\n".join(lines)
    print(table)
    v = versions()
    command = " ".join(shlex.quote(a) for a in cli)
    (args.out.with_suffix(".md")).write_text(
        f"{table}\n\nLast written by `python -m benchmarks.sail_quality {command}`; every run's "
        f"configuration (variant, kwargs, seed, budget) is in its record in `{args.out.name}`.\n\n"
        f"Versions: {json.dumps(v)}\n"
    )


if __name__ == "__main__":
    main()
