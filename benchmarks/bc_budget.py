"""imitation's BC at another training budget: a profile's BC cells with another ``n_batches``.

    python -m benchmarks.bc_budget --n-batches 20000 [--profile continuous] [--demos 4,25]
        [--envs ...] [--seeds 5] [--workers 1] [--out benchmarks/results/grid-continuous-bc.jsonl]

The profiles train BC for a fixed number of batches of 32 (``n_batches``: 3,000 in the
``paper`` profile, 20,000 in the ``continuous`` one since this probe measured 3,000 too few
there) whatever the number of trajectories, so 25 trajectories get fewer passes over the data
than 4. These are the same cells (demonstrations, seeds, held-out evaluation, the profile's
other arguments) with ``n_batches`` replaced, as the variant ``<N>-batches``, into a file of
their own; ``benchmarks.report`` and ``benchmarks.compare_quality --algo bc`` put them beside
the profile's. (``benchmarks.run --algos bc --variant 20k-batches --set '{"n_batches": 20000}'``
builds the same cells, since ``--variant`` takes every algorithm's cells.)
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from benchmarks.harness import RESULTS_DIR, Cell, load_records, run_cells
from benchmarks.run import PROFILES, _csv, build_cells


def bc_cells(
    profile: str, *, n_batches: int, envs: list[str] | None, seeds: int, demos: list[int] | None
) -> list[Cell]:
    """The profile's BC cells with ``n_batches`` in their kwargs, variant ``<N>-batches``."""
    if n_batches <= 0:
        raise ValueError(f"n_batches must be > 0, got {n_batches}")
    prof = PROFILES[profile]
    cells = build_cells(
        prof,
        algos=["bc"],
        envs=envs or list(prof.envs),
        seeds=seeds,
        demos=demos,
        teacher="auto",
    )
    return [
        dataclasses.replace(
            c,
            variant=f"{n_batches // 1000}k-batches"
            if n_batches % 1000 == 0
            else f"{n_batches}-batches",
            kwargs=tuple(sorted({**dict(c.kwargs), "n_batches": n_batches}.items())),
        )
        for c in cells
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--profile", default="continuous", choices=sorted(PROFILES))
    parser.add_argument("--n-batches", type=int, required=True)
    parser.add_argument("--envs", default=None, help="comma-separated (default: the profile's)")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--demos", default=None, help="comma-separated (default: the profile's)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    try:
        cells = bc_cells(
            args.profile,
            n_batches=args.n_batches,
            envs=_csv(args.envs) if args.envs else None,
            seeds=args.seeds,
            demos=[int(n) for n in _csv(args.demos)] if args.demos else None,
        )
    except ValueError as e:
        parser.error(str(e))
    out = args.out or RESULTS_DIR / f"grid-{args.profile}-bc.jsonl"
    run_cells(cells, out, workers=args.workers)
    print(f"{len(load_records(out))} records in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
