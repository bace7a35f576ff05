"""Compare two SAIL quality runs cell by cell (same envs, seeds and budgets).

Used to check that a refactor does not move the results, e.g. the action-space design of
issue "Continuous actions" against the discrete results recorded before it:

    python -m benchmarks.compare_quality benchmarks/results/sail_quality.jsonl \\
        benchmarks/results/sail_quality_actionhead.jsonl \\
        --out benchmarks/results/sail_quality_actionhead_comparison.md

Per env: P mean and std of each file over the seeds both have, the per-seed differences, and a
95% bootstrap confidence interval of the mean difference (10,000 resamples of the seeds).

``--variants A,B`` compares two configurations instead: the cells of variant ``A`` in the first
file with those of variant ``B`` in the second (which may be the same file), matched by env,
demonstrations, budget and seed, e.g. full SAIL against its loop on HalfCheetah::

    python -m benchmarks.compare_quality benchmarks/results/grid-mujoco.jsonl \
        benchmarks/results/grid-mujoco.jsonl --algo sail --variants loop-only,default

and adds rliable's probability that a run of ``B`` beats a run of ``A``, with its CI.
``--demos A,B`` pairs by the number of teacher trajectories the same way (A's cells in the
first file with B's in the second, matched by env, variant, budget and seed), alone or with
``--variants``, e.g. SAIL's kept iterate at 4 against 25 trajectories on Hopper::

    python -m benchmarks.compare_quality benchmarks/results/grid-mujoco-1m.jsonl \
        benchmarks/results/grid-mujoco-1m.jsonl --algo sail --variants select-time,select-time \
        --demos 4,25
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import numpy as np

from benchmarks.harness import load_records
from sail_sb3.common.compat import canonical_env_name


def _by_cell(
    path: Path,
    *,
    variant: str | None = None,
    algo: str | None = None,
    demos: int | None = None,
    envs: frozenset[str] | None = None,
) -> dict[tuple[str, str, int, int, int], float]:
    """P of each cell; with ``variant`` (``demos``), only that variant's cells (those with that
    many trajectories), keyed without its name (with 0 trajectories); with ``envs`` (canonical
    names), only theirs. Where a file holds a cell twice (a stale file), its last record."""
    out = {}
    for r in load_records(path):
        if algo is not None and r["algo"] != algo:
            continue
        if envs is not None and canonical_env_name(r["env"]) not in envs:
            continue
        if variant is not None and r["variant"] != variant:
            continue
        if demos is not None and r["n_demos"] != demos:
            continue
        label = "" if variant is not None else r["variant"]
        n = 0 if demos is not None else r["n_demos"]
        key = (canonical_env_name(r["env"]), label, n, r["timesteps"], r["seed"])
        out[key] = float(r["p"])
    return out


def _mean_ci(diff: np.ndarray, rng: np.random.Generator, resamples: int) -> tuple[float, float]:
    """95% bootstrap confidence interval of the mean of ``diff`` (seeds resampled)."""
    boot = rng.choice(diff, size=(resamples, len(diff)), replace=True).mean(axis=1)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return float(lo), float(hi)


def compare(
    before: Path,
    after: Path,
    *,
    resamples: int = 10_000,
    variants: tuple[str, str] | None = None,
    demos: tuple[int, int] | None = None,
    algo: str | None = None,
    envs: frozenset[str] | None = None,
) -> list[str]:
    """Markdown rows comparing the cells present in both files (or, with ``variants`` and/or
    ``demos``, the first configuration's cells in ``before`` with the second's in ``after``);
    with ``envs``, only those envs' cells."""
    va, vb = variants or (None, None)
    na, nb = demos or (None, None)
    a = _by_cell(before, variant=va, algo=algo, demos=na, envs=envs)
    b = _by_cell(after, variant=vb, algo=algo, demos=nb, envs=envs)
    common = sorted(set(a) & set(b))
    rng = np.random.default_rng(0)
    if variants is not None or demos is not None:
        names = (_config_name(va, na), _config_name(vb, nb))
        return _compare_variants(a, b, common, names, rng, resamples, demos=demos)
    rows = [
        "| env | variant | demos | env steps | seeds | P before | P after | after - before "
        "(per seed) | mean diff [95% CI] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    groups: dict[tuple[str, str, int, int], list[int]] = {}
    for env, variant, n, steps, seed in common:
        groups.setdefault((env, variant, n, steps), []).append(seed)
    for (env, variant, n, steps), seeds in sorted(groups.items()):
        pa = np.array([a[(env, variant, n, steps, s)] for s in seeds])
        pb = np.array([b[(env, variant, n, steps, s)] for s in seeds])
        diff = pb - pa
        lo, hi = _mean_ci(diff, rng, resamples)
        rows.append(
            f"| {env} | {variant} | {n} | {steps} | {len(seeds)} | {pa.mean():.3f} ± "
            f"{pa.std():.3f} | {pb.mean():.3f} ± {pb.std():.3f} | "
            f"{', '.join(f'{d:+.3f}' for d in diff)} | {diff.mean():+.3f} [{lo:+.3f}, {hi:+.3f}] |"
        )
    return rows


def _config_name(variant: str | None, demos: int | None) -> str:
    """How a table names one side of a paired comparison."""
    parts = ([variant] if variant is not None else []) + (
        [f"{demos} traj"] if demos is not None else []
    )
    return ", ".join(parts)


def _compare_variants(
    a: dict[tuple[str, str, int, int, int], float],
    b: dict[tuple[str, str, int, int, int], float],
    common: list[tuple[str, str, int, int, int]],
    variants: tuple[str, str],
    rng: np.random.Generator,
    resamples: int,
    demos: tuple[int, int] | None = None,
) -> list[str]:
    """Rows of a paired comparison; ``variants`` names the two sides. Paired by trajectory
    counts (``demos``), the demos column shows both counts; not paired by variant, the env
    column names the variant."""
    from benchmarks import stats

    va, vb = variants
    rows = [
        f"| env | demos | env steps | seeds | P {va} | P {vb} | {vb} - {va} (per seed) | "
        f"mean diff [95% CI] | P({vb} > {va}) [95% CI] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    groups: dict[tuple[str, str, int, int], list[int]] = {}
    for env, label, n, steps, seed in common:
        groups.setdefault((env, label, n, steps), []).append(seed)
    for (env, label, n, steps), seeds in sorted(groups.items()):
        pa = np.array([a[(env, label, n, steps, s)] for s in seeds])
        pb = np.array([b[(env, label, n, steps, s)] for s in seeds])
        diff = pb - pa
        lo, hi = _mean_ci(diff, rng, resamples)
        imp = stats.improvement(pb, pa)
        where = f"{env} ({label})" if label else env
        count = f"{demos[0]}, {demos[1]}" if demos is not None else str(n)
        rows.append(
            f"| {where} | {count} | {steps} | {len(seeds)} | {pa.mean():.3f} ± {pa.std():.3f} | "
            f"{pb.mean():.3f} ± {pb.std():.3f} | {', '.join(f'{d:+.3f}' for d in diff)} | "
            f"{diff.mean():+.3f} [{lo:+.3f}, {hi:+.3f}] | {imp.p:.2f} "
            f"[{imp.ci[0]:.2f}, {imp.ci[1]:.2f}] |"
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="write the table here too")
    parser.add_argument(
        "--variants",
        default=None,
        help="A,B: compare variant A's cells in BEFORE with variant B's in AFTER (the same "
        "file is fine), matched by env, demonstrations, budget and seed",
    )
    parser.add_argument(
        "--demos",
        default=None,
        help="A,B: compare the cells with A teacher trajectories in BEFORE with those with B in "
        "AFTER, matched by env, variant (or --variants), budget and seed",
    )
    parser.add_argument("--algo", default=None, help="only this algorithm's records")
    parser.add_argument("--envs", default=None, help="comma-separated: only these envs' records")
    args = parser.parse_args(argv)
    envs = (
        frozenset(canonical_env_name(e.strip()) for e in args.envs.split(",") if e.strip())
        if args.envs
        else None
    )
    variants = None
    if args.variants is not None:
        names = [v.strip() for v in args.variants.split(",")]
        if len(names) != 2 or not all(names):
            parser.error(f"--variants takes two names, A,B; got {args.variants!r}")
        variants = (names[0], names[1])
    demos = None
    if args.demos is not None:
        counts = [c.strip() for c in args.demos.split(",")]
        if len(counts) != 2 or not all(c.isdigit() and int(c) > 0 for c in counts):
            parser.error(f"--demos takes two positive counts, A,B; got {args.demos!r}")
        demos = (int(counts[0]), int(counts[1]))
    rows = compare(
        args.before, args.after, variants=variants, demos=demos, algo=args.algo, envs=envs
    )
    paired = variants is not None or demos is not None
    sides = list(zip(variants or (None, None), demos or (None, None), strict=True))
    command = shlex.join(sys.argv[1:] if argv is None else argv)
    text = "\n".join(
        [
            *rows,
            "",
            f"Written by `python -m benchmarks.compare_quality {command}`: "
            + (
                "the cells (env, variant, demonstrations, budget, seed) present in both files."
                if not paired
                else f"{_config_name(*sides[0])}'s cells in the first file against "
                f"{_config_name(*sides[1])}'s in the second, matched by (env, "
                + ("variant, " if variants is None else "")
                + ("demonstrations, " if demos is None else "")
                + "budget, seed)."
            ),
        ]
    )
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
