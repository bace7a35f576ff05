"""``python -m benchmarks.ablation``: the command line."""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from benchmarks import stats
from benchmarks.ablation.grid import (
    DEFAULT_OUT,
    ENV_GROUPS,
    PROFILES_ABLATION,
    VARIANTS,
    VARIANTS_BY_NAME,
    build_cells,
    dry_run,
    parse_envs,
    parse_variants,
)
from benchmarks.ablation.report import render_report
from benchmarks.executors import add_executor_args, executor_from_args
from benchmarks.harness import RESULTS_DIR, load_records, run_cells
from benchmarks.records import retire_stale, reusable, stale_path
from benchmarks.run import retire_superseded
from sail_sb3.common.compat import canonical_env_name


def build_parser() -> argparse.ArgumentParser:
    """The command line (every option documented in ``--help``)."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.ablation",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--profile",
        default="paper",
        choices=sorted(PROFILES_ABLATION),
        help="paper (default): the budgets above, 10 seeds, 100 evaluation episodes; smoke: "
        "tiny budgets, CartPole, 2 seeds, 5 trajectories, 10 evaluation episodes",
    )
    parser.add_argument(
        "--envs",
        default=None,
        help="comma-separated env ids and/or discrete, continuous, all (default: the "
        "profile's: the four discrete envs)",
    )
    parser.add_argument(
        "--variants",
        default=None,
        help=f"comma-separated variant names from {list(VARIANTS_BY_NAME)} (default: "
        f"{[v.name for v in VARIANTS if v.default]})",
    )
    parser.add_argument(
        "--seeds", type=int, default=None, help="seeds per cell, 0..n-1 (default: the profile's)"
    )
    parser.add_argument(
        "--teacher",
        default="auto",
        choices=["auto", "trained", "scripted"],
        help="auto (default): the committed trained teacher where there is one, else the "
        "scripted one (MountainCar)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="held-out evaluation episodes per record (default: the profile's)",
    )
    parser.add_argument(
        "--diagnostics",
        action="store_true",
        help="pass diagnostics=True to the SAIL cells; they get the label suffix +diag (cells "
        "of their own, reported as their own rows)",
    )
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"JSONL results file (default {DEFAULT_OUT})"
    )
    parser.add_argument(
        "--dry-run",
        action="store_true",
        help="list the cells and their estimated core-seconds; run nothing",
    )
    parser.add_argument(
        "--report",
        action="store_true",
        help="render the records of --out into --md and PNGs beside it; run nothing",
    )
    parser.add_argument(
        "--md", type=Path, default=None, help="report file (default: --out with suffix .md)"
    )
    parser.add_argument(
        "--reps",
        type=int,
        default=stats.DEFAULT_REPS,
        help=f"bootstrap replications of the report's CIs (default {stats.DEFAULT_REPS})",
    )
    add_executor_args(parser)
    return parser


def _command(argv: Sequence[str]) -> str:
    return " ".join(["python -m benchmarks.ablation", *map(shlex.quote, argv)])


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    profile = PROFILES_ABLATION[args.profile]
    out: Path = args.out
    if args.report:
        records = load_records(out)
        kept = [r for r in records if reusable(r)]
        md = args.md or out.with_suffix(".md")
        render_report(
            kept,
            profile,
            md,
            command=_command(argv),
            reps=args.reps,
            target_seeds=args.seeds or profile.seeds,
            ignored=len(records) - len(kept),
        )
        print(f"{len(kept)} records -> {md}")
        return 0
    try:
        variants = parse_variants(args.variants)
    except ValueError as exc:
        parser.error(str(exc))
    envs = parse_envs(args.envs, profile)
    unknown = [e for e in envs if canonical_env_name(e) not in profile.budget]
    if unknown:
        parser.error(f"no budget for env(s) {unknown}; known: {list(ENV_GROUPS['all'])}")
    cells = build_cells(
        profile,
        variants,
        envs,
        seeds=args.seeds or profile.seeds,
        teacher=args.teacher,
        diagnostics=args.diagnostics,
        eval_episodes=args.episodes,
    )
    if args.dry_run:
        results = sorted({*RESULTS_DIR.glob("*.jsonl"), out} - {stale_path(out)})
        print(dry_run(cells, profile, out, args.workers, results))
        return 0
    moved = retire_stale(out)
    if moved:
        print(f"{moved} record(s) without a code commit moved to {stale_path(out)}; re-running")
    moved = retire_superseded(out, cells)
    if moved:
        print(
            f"{moved} record(s) made with other settings than these cells of the same key "
            f"moved to {stale_path(out)}; re-running them"
        )
    run_cells(cells, out, executor=executor_from_args(args))
    print(f"{len(load_records(out))} records in {out}")
    return 0
