"""What the per-iteration probes share: their common arguments, resumable records, summaries.

``benchmarks.loop_probe``, ``benchmarks.selection_probe`` (continuous envs) and
``benchmarks.filter_probe`` (LunarLander) each train a SAIL subclass once per seed
(:func:`train_probed`) and write one JSONL record per run (keyed ``env|variant|seed``), then a
markdown summary beside the records; ``benchmarks.idm_labels`` and ``benchmarks.bc_loss``
write their summaries the same way.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from benchmarks.harness import load_records
from sail_sb3.common.compat import versions


def probe_parser(doc: str | None, *, seeds: str, out: Path) -> argparse.ArgumentParser:
    """A parser with the arguments every SAIL probe takes: ``--env``, ``--seeds`` (comma-
    separated, default ``seeds``), ``--variant``, ``--set``, ``--timesteps``, ``--out``,
    ``--ref-episodes`` and ``--cache``."""
    parser = argparse.ArgumentParser(
        description=doc, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", default="InvertedPendulum", help="a continuous env id")
    parser.add_argument("--seeds", default=seeds, help="comma-separated seeds")
    parser.add_argument("--variant", default="profile", help="label of --set's arguments")
    parser.add_argument("--set", default="{}", help="JSON constructor arguments on top")
    parser.add_argument("--timesteps", type=int, default=100_000)
    parser.add_argument("--out", type=Path, default=out)
    parser.add_argument(
        "--ref-episodes", type=int, default=100, help="episodes of the random/teacher returns"
    )
    parser.add_argument(
        "--cache", type=Path, default=out.parent / "data", help="prepared demonstrations"
    )
    return parser


def train_probed(
    cls: type[Any],
    env_id: str,
    demos: Path,
    *,
    seed: int,
    timesteps: int,
    kwargs: dict[str, Any],
    n_true: int | None = None,
    callback: Any = None,
) -> Any:
    """``cls`` (a probe's SAIL subclass) on ``env_id`` with the prepared demonstrations
    ``demos`` and the constructor ``kwargs`` (without ``policy``), trained ``timesteps`` env
    steps with ``callback``; with ``n_true``, refused unless its teacher pairs are the
    ``n_true`` whose true actions the probe read."""
    from sail_sb3.common.compat import resolve_env_id
    from sail_sb3.demos import load_demonstrations

    kwargs = {k: v for k, v in kwargs.items() if k != "policy"}
    trajectories = load_demonstrations(demos)
    model = cls(
        "MlpPolicy", resolve_env_id(env_id), demonstrations=trajectories, seed=seed, **kwargs
    )
    if n_true is not None and n_true != len(model._teacher[0]):
        raise SystemExit(f"{n_true} true actions for {len(model._teacher[0])} pairs")
    model.learn(timesteps, callback=callback)
    return model


def run_missing(out: Path, jobs: dict[str, Callable[[], Iterable[dict[str, Any]]]]) -> None:
    """Append to ``out`` the records of each job whose key ``out`` does not hold yet.

    ``jobs``: key -> a call that runs it and returns its records (one of them with that
    ``key``). A job's records are written once it has finished, all together, so an
    interrupted run leaves no job half written; a rerun goes on with the missing ones.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    done = {r["key"] for r in load_records(out)} if out.exists() else set()
    for key, job in jobs.items():
        if key in done:
            continue
        lines = "".join(json.dumps(record) + "\n" for record in job())
        with out.open("a") as f:
            f.write(lines)


def run_seeds(
    args: argparse.Namespace,
    probe: Callable[..., dict[str, Any]],
    *,
    expect: dict[str, Any] | None = None,
    **kwargs: Any,
) -> None:
    """:func:`run_missing` for a probe's ``--seeds``: one record per seed,
    ``probe(args.env, seed, args.variant, json.loads(args.set), **kwargs)``, keyed
    ``env|variant|seed``, into ``--out``.

    ``expect``: record fields a resumed key must hold; a record of the same key made with
    other values is refused (name the variant differently), not silently taken for this run.
    """
    extra = json.loads(args.set)

    def job(seed: int) -> Callable[[], list[dict[str, Any]]]:
        return lambda: [probe(args.env, seed, args.variant, extra, **kwargs)]

    seeds = [int(s) for s in args.seeds.split(",")]
    keys = {f"{args.env}|{args.variant}|{seed}": seed for seed in seeds}
    for record in load_records(args.out) if expect and args.out.exists() else []:
        if record.get("key") not in keys:
            continue
        for name, value in expect.items():
            if record.get(name) != value:
                raise SystemExit(
                    f"{args.out} holds {record['key']} with {name}={record.get(name)!r}, not "
                    f"{value!r}: give this run another --variant, or another --out"
                )
    run_missing(args.out, {key: job(seed) for key, seed in keys.items()})


def write_summary(
    out: Path, table: list[str], argv: list[str] | None, module: str, description: str
) -> None:
    """Write ``out``'s markdown summary (``.md`` beside it) and print it: ``table``, the
    command that wrote it, ``description`` and the versions the records in ``out`` were
    measured with (each distinct set, naming its records' keys, when they differ: records
    from another machine or stack are not bit-for-bit comparable)."""
    command = shlex.join(sys.argv[1:] if argv is None else argv)
    by_versions: dict[str, list[str]] = {}
    for record in load_records(out) if out.exists() else []:
        by_versions.setdefault(json.dumps(record.get("versions", versions())), []).append(
            str(record.get("key", "?"))
        )
    if len(by_versions) > 1:
        version_lines = [f"Versions ({len(by_versions)} sets over the records):", ""]
        version_lines += [f"- `{v}`: {', '.join(keys)}" for v, keys in by_versions.items()]
    else:
        version_lines = [f"Versions: {next(iter(by_versions), json.dumps(versions()))}"]
    lines = [
        *table,
        "",
        f"Written by `python -m benchmarks.{module}` (last: `{command}`): {description} "
        f"Every record is in `{out.name}`.",
        "",
        *version_lines,
    ]
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
