"""A profile's LfO cells with pi's hidden activation changed, and nothing else.

``LfOPolicy``'s hidden layers use ReLU; SB3's ``ActorCriticPolicy``, and so imitation's BC,
use Tanh. A grid's constructor arguments are JSON (``benchmarks.run --set``), which cannot
name a class, so this probe builds the profile's own cells (``benchmarks.run.build_cells``:
the same budget, demonstrations, seeds, kwargs and evaluation), sets
``policy_kwargs["activation_fn"]`` to one of :data:`sail_sb3.common.policies.ACTIVATIONS`, and
runs them through the harness's ``run_cell`` in a pool of its own processes::

    python -m benchmarks.activation_probe --profile continuous --envs LunarLanderContinuous \\
        --algos sail --demos 4 --seeds 5 --activation Tanh --workers 2

``--first-seed K`` runs seeds K..n-1 only (more seeds for a comparison already made).

Records have ``benchmarks.run``'s form (variant ``act-<name>``, the activation written by its
name in ``kwargs``), so ``benchmarks.compare_quality`` and ``benchmarks.report`` read them
beside the grid's; they go to ``results/activation_probe.jsonl`` (resumable by key).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import os
import time
from pathlib import Path
from typing import Any

from benchmarks.harness import RESULTS_DIR, Cell, load_records, prepare, run_cell
from benchmarks.records import append_record, code_version
from sail_sb3.common.policies import ACTIVATIONS

ALGOS = ("sail", "iupe", "bco")


def with_activation(cell: Cell, activation: str) -> Cell:
    """``cell`` with pi's hidden activation named ``activation`` (its ``policy_kwargs`` kept
    otherwise), labelled ``act-<activation>``; ``kwargs`` stay plain (the name, not the class).
    """
    if activation not in ACTIVATIONS:
        raise ValueError(f"activation must be one of {sorted(ACTIVATIONS)}, got {activation!r}")
    kwargs = dict(cell.kwargs)
    kwargs["policy_kwargs"] = {**kwargs.get("policy_kwargs", {}), "activation_fn": activation}
    return dataclasses.replace(
        cell, variant=f"act-{activation}", kwargs=tuple(sorted(kwargs.items()))
    )


def _constructor_cell(cell: Cell) -> Cell:
    """The cell the constructor sees: the activation's name replaced by its class."""
    kwargs = dict(cell.kwargs)
    policy_kwargs = dict(kwargs["policy_kwargs"])
    policy_kwargs["activation_fn"] = ACTIVATIONS[policy_kwargs["activation_fn"]]
    kwargs["policy_kwargs"] = policy_kwargs
    return dataclasses.replace(cell, kwargs=tuple(sorted(kwargs.items())))


def _run(cell: Cell, prepared: dict[str, Any]) -> dict[str, Any]:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    record = run_cell(_constructor_cell(cell), prepared)
    record["kwargs"] = dict(cell.kwargs)  # plain: the activation by name
    return record


def main(argv: list[str] | None = None) -> None:
    from benchmarks.run import PROFILES, _bco_kwargs, build_cells

    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--profile", default="continuous", choices=sorted(PROFILES))
    parser.add_argument("--envs", required=True, help="comma-separated env names")
    parser.add_argument("--algos", default="sail", help=f"comma-separated, from {ALGOS}")
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..n-1")
    parser.add_argument(
        "--first-seed", type=int, default=0, help="run seeds first..n-1 of those only"
    )
    parser.add_argument("--demos", default=None, help="teacher trajectories (comma-separated)")
    parser.add_argument("--teacher", default="auto", help="as benchmarks.run --teacher")
    parser.add_argument("--activation", default="Tanh", choices=sorted(ACTIVATIONS))
    parser.add_argument("--workers", type=int, default=1, help="cells at a time")
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "activation_probe.jsonl")
    args = parser.parse_args(argv)
    algos = [a for a in args.algos.split(",") if a]
    if not set(algos) <= set(ALGOS):
        parser.error(f"--algos: LfO algorithms with pi only, from {ALGOS}")
    cells = build_cells(
        PROFILES[args.profile],
        algos=algos,
        envs=[e for e in args.envs.split(",") if e],
        seeds=args.seeds,
        demos=[int(n) for n in args.demos.split(",")] if args.demos else None,
        teacher=args.teacher,
    )
    # as benchmarks.run: BCO's random phase is its whole budget
    cells = [
        with_activation(_bco_kwargs(c), args.activation) for c in cells if c.seed >= args.first_seed
    ]
    _run_all(cells, args.out, args.workers)


def _run_all(cells: list[Cell], out: Path, workers: int) -> None:
    """Run the cells whose key ``out`` does not hold yet, ``workers`` at a time; this process
    alone appends their records to ``out``."""
    done = {r["key"] for r in load_records(out)} if out.exists() else set()
    todo = [c for c in cells if c.key not in done]
    print(f"{len(todo)} cell(s) to run -> {out}", flush=True)
    code = code_version()
    # teacher data and references once per (env, demos, teacher, episodes), here, before any
    # worker reads them (as the harness's executors do)
    prepared = {
        k: prepare(*k, out.parent / "data")
        for k in {(c.env, c.n_demos, c.teacher, c.eval_episodes) for c in todo}
    }
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {
            pool.submit(_run, c, prepared[(c.env, c.n_demos, c.teacher, c.eval_episodes)]): c
            for c in todo
        }
        for future in concurrent.futures.as_completed(futures):
            record = {**future.result(), "code": code, "executor": "activation_probe"}
            record["time"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
            append_record(out, record)
            print(f"{record['key']}: P={record['p']:.3f} {record['train_wall_s']} s", flush=True)


if __name__ == "__main__":
    main()
