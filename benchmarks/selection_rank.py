"""Does the kept iterate's score tell a good run from a bad one? Its rank against P, over runs.

``policy_selection`` keeps the iterate whose rollouts are closest to the teacher's
(:mod:`sail_sb3.common.selection`: energy distance, lower is closer) and each benchmark record
stores that distance as ``final_stats.selected_score``. Within one run the score picks the
iterate (``benchmarks.selection_probe`` measures that); this script asks the question *across*
runs of one configuration: does a run whose kept iterate scored lower also get a higher P? If
so, a user without a reward can tell which of several seeds to keep: the table gives, next to
the mean P of a configuration, the P of its run with the lowest score (the one such a user
would keep, at the cost of training every seed).

Runs are grouped by configuration (env, algorithm, variant, trajectories, budget); scores are
compared only within a group (a distance on Hopper's states says nothing about one on
HalfCheetah's). For every pair of runs of a group with different P and different scores the
pair is *ordered right* when the lower score has the higher P. Per group and pooled over the
groups: the pairs ordered right, Goodman and Kruskal's gamma (``(right - wrong) / (right +
wrong)``, Kendall's tau over the untied pairs; -1 to 1, 0 for a score unrelated to P), and a
one-sided permutation p-value: the share of 10,000 shuffles of P within every group that order
at least as many pairs right (the chance of doing this well with a score that knows nothing).

    python -m benchmarks.selection_rank benchmarks/results/grid-mujoco-1m.jsonl \\
        benchmarks/results/grid-continuous.jsonl --out benchmarks/results/selection_rank.md
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import load_records
from sail_sb3.common.compat import canonical_env_name


@dataclass(frozen=True)
class Group:
    """The kept scores and P of one configuration's runs, by seed."""

    env: str
    algo: str
    variant: str
    n_demos: int
    timesteps: int
    seeds: tuple[int, ...]
    scores: tuple[float, ...]
    p: tuple[float, ...]


def groups(
    records: Iterable[Mapping[str, Any]], *, algo: str | None = None, min_runs: int = 2
) -> list[Group]:
    """The configurations with at least ``min_runs`` runs that stored a kept score."""
    runs: dict[tuple[str, str, str, int, int], dict[int, tuple[float, float]]] = {}
    for r in records:
        score = (r.get("final_stats") or {}).get("selected_score")
        if score is None or (algo is not None and r["algo"] != algo):
            continue
        key = (
            canonical_env_name(r["env"]),
            r["algo"],
            r["variant"],
            int(r["n_demos"]),
            int(r["timesteps"]),
        )
        seeds = runs.setdefault(key, {})
        if r["seed"] in seeds:
            raise ValueError(f"two records of {key} at seed {r['seed']}: pass each file once")
        seeds[r["seed"]] = (float(score), float(r["p"]))
    out = []
    for (env, name, variant, n_demos, timesteps), by_seed in sorted(runs.items()):
        if len(by_seed) < min_runs:
            continue
        order = sorted(by_seed)
        out.append(
            Group(
                env=env,
                algo=name,
                variant=variant,
                n_demos=n_demos,
                timesteps=timesteps,
                seeds=tuple(order),
                scores=tuple(by_seed[s][0] for s in order),
                p=tuple(by_seed[s][1] for s in order),
            )
        )
    return out


def ordered_pairs(scores: Sequence[float], p: Sequence[float]) -> tuple[int, int]:
    """(right, wrong): pairs with different scores and P where the lower score has the higher
    P (right) or the lower P (wrong); tied pairs count in neither."""
    s = np.asarray(scores, dtype=float)
    q = np.asarray(p, dtype=float)
    sign = np.sign(s[:, None] - s[None, :]) * np.sign(q[:, None] - q[None, :])
    upper = np.triu_indices(len(s), k=1)
    return int((sign[upper] < 0).sum()), int((sign[upper] > 0).sum())


def permutation_p(
    groups_: Sequence[Group], *, rng: np.random.Generator, resamples: int = 10_000
) -> float:
    """One-sided: the share of shuffles of P within each group that order at least as many
    pairs right as the runs do (the observed order counted among them)."""
    observed = sum(ordered_pairs(g.scores, g.p)[0] for g in groups_)
    hits = 1
    for _ in range(resamples):
        right = sum(ordered_pairs(g.scores, rng.permutation(g.p))[0] for g in groups_)
        hits += right >= observed
    return hits / (resamples + 1)


def _gamma(right: int, wrong: int) -> str:
    return "-" if right + wrong == 0 else f"{(right - wrong) / (right + wrong):+.2f}"


def _p(value: float, resamples: int) -> str:
    floor = 1 / (resamples + 1)
    if value <= floor:
        return f"< {floor:.1g}"
    return f"{value:.4f}" if value < 0.001 else f"{value:.3f}"


def table(groups_: Sequence[Group], *, rng: np.random.Generator, resamples: int) -> list[str]:
    """Markdown rows: one per configuration, then the pooled row."""
    rows = [
        "| configuration | runs | kept score -> P, by score | mean P | P of the lowest score | "
        "pairs ordered right | gamma | permutation p |",
        "|---|---|---|---|---|---|---|---|",
    ]
    total_right = total_wrong = 0
    for g in groups_:
        right, wrong = ordered_pairs(g.scores, g.p)
        total_right, total_wrong = total_right + right, total_wrong + wrong
        pairs = " ; ".join(
            f"{s:.3f} -> {q:.3f}" for s, q in sorted(zip(g.scores, g.p, strict=True))
        )
        budget = (
            f"{g.timesteps / 1e6:g}M" if g.timesteps >= 1_000_000 else f"{g.timesteps // 1000}k"
        )
        rows.append(
            f"| {g.env}, {g.algo} `{g.variant}`, {g.n_demos} traj, {budget} | {len(g.p)} | "
            f"{pairs} | {np.mean(g.p):.3f} | {g.p[int(np.argmin(g.scores))]:.3f} | "
            f"{right} of {right + wrong} | {_gamma(right, wrong)} | "
            f"{_p(permutation_p([g], rng=rng, resamples=resamples), resamples)} |"
        )
    rows.append(
        f"| **all, pairs within a configuration** | {sum(len(g.p) for g in groups_)} | - | - | - | "
        f"**{total_right} of {total_right + total_wrong}** | "
        f"**{_gamma(total_right, total_wrong)}** | "
        f"**{_p(permutation_p(groups_, rng=rng, resamples=resamples), resamples)}** |"
    )
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("results", type=Path, nargs="+", help="benchmark record files (JSONL)")
    parser.add_argument("--algo", default="sail", help="only this algorithm's records")
    parser.add_argument("--min-runs", type=int, default=3, help="smallest configuration kept")
    parser.add_argument("--resamples", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0, help="of the permutations")
    parser.add_argument("--out", type=Path, default=None, help="write the table here too")
    args = parser.parse_args(argv)
    if args.min_runs < 2:
        parser.error(f"--min-runs must be at least 2 (a pair of runs); got {args.min_runs}")
    records = [r for path in args.results for r in load_records(path)]
    found = groups(records, algo=args.algo, min_runs=args.min_runs)
    if not found:
        parser.error(
            f"no configuration of {args.algo!r} has {args.min_runs} runs with a kept score "
            "(`final_stats.selected_score`: records of runs with `policy_selection`)"
        )
    rows = table(found, rng=np.random.default_rng(args.seed), resamples=args.resamples)
    command = shlex.join(sys.argv[1:] if argv is None else argv)
    text = "\n".join(
        [
            *rows,
            "",
            f"Written by `python -m benchmarks.selection_rank {command}`. A pair of runs is "
            "ordered right when the run whose kept iterate scored lower (closer to the "
            "teacher) has the higher P; pairs tied on either are left out. p: one-sided, "
            f"{args.resamples:,} shuffles of P within each configuration.",
        ]
    )
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
