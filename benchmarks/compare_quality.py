"""Compare two SAIL quality runs cell by cell (same envs, seeds and budgets).

Used to check that a refactor does not move the results, e.g. the action-space design of
issue "Continuous actions" against the discrete results recorded before it:

    python -m benchmarks.compare_quality benchmarks/results/sail_quality.jsonl \\
        benchmarks/results/sail_quality_actionhead.jsonl \\
        --out benchmarks/results/sail_quality_actionhead_comparison.md

Per env: P mean and std of each file over the seeds both have, the per-seed differences, and a
95% bootstrap confidence interval of the mean difference (10,000 resamples of the seeds).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import numpy as np

from benchmarks.harness import load_records
from sail_sb3.common.compat import canonical_env_name


def _by_cell(path: Path) -> dict[tuple[str, str, int, int, int], float]:
    out = {}
    for r in load_records(path):
        key = (canonical_env_name(r["env"]), r["variant"], r["n_demos"], r["timesteps"], r["seed"])
        out[key] = float(r["p"])
    return out


def compare(before: Path, after: Path, *, resamples: int = 10_000) -> list[str]:
    """Markdown rows comparing the cells present in both files."""
    a, b = _by_cell(before), _by_cell(after)
    common = sorted(set(a) & set(b))
    rng = np.random.default_rng(0)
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
        boot = rng.choice(diff, size=(resamples, len(diff)), replace=True).mean(axis=1)
        lo, hi = np.percentile(boot, [2.5, 97.5])
        rows.append(
            f"| {env} | {variant} | {n} | {steps} | {len(seeds)} | {pa.mean():.3f} ± "
            f"{pa.std():.3f} | {pb.mean():.3f} ± {pb.std():.3f} | "
            f"{', '.join(f'{d:+.3f}' for d in diff)} | {diff.mean():+.3f} [{lo:+.3f}, {hi:+.3f}] |"
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="write the table here too")
    args = parser.parse_args(argv)
    rows = compare(args.before, args.after)
    command = shlex.join(sys.argv[1:] if argv is None else argv)
    text = "\n".join(
        [
            *rows,
            "",
            f"Written by `python -m benchmarks.compare_quality {command}`: the cells (env, "
            "variant, demonstrations, budget, seed) present in both files.",
        ]
    )
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
