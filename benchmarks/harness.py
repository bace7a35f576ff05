"""Shared pieces of the benchmark scripts: data preparation, one training cell, JSONL results.

A *cell* is (algorithm, variant, env, seed, number of teacher trajectories, budget). Its record
holds AER and P on held-out evaluation seeds, the references they are relative to, env steps
and wall time, the final training statistics, versions and CPU model. Finished cells are found
in the JSONL file and skipped, so every benchmark is resumable after a crash.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from sail_sb3.common.compat import canonical_env_name, resolve_env_id, versions
from sail_sb3.demos import collect_trajectories, load_demonstrations
from sail_sb3.evaluation import EVAL_SEED, evaluate, performance, random_return
from sail_sb3.teachers import load_teacher

#: First seed of the learning-curve evaluations: held out of training, and disjoint from the
#: final evaluation episodes (which start at ``EVAL_SEED``).
CURVE_SEED = EVAL_SEED + 500_000

RESULTS_DIR = Path(__file__).resolve().parent / "results"


@dataclasses.dataclass(frozen=True)
class Cell:
    """One benchmark run."""

    algo: str
    env: str
    seed: int
    n_demos: int
    timesteps: int
    teacher: str = "trained"
    variant: str = "default"
    kwargs: tuple[tuple[str, Any], ...] = ()
    eval_episodes: int = 100
    curve_freq: int = 0
    curve_episodes: int = 20

    @property
    def key(self) -> str:
        return (
            f"{self.algo}|{self.variant}|{canonical_env_name(self.env)}|{self.teacher}|"
            f"{self.n_demos}|{self.timesteps}|{self.seed}"
        )


def prepare(
    env: str, n_demos: int, teacher_kind: str, eval_episodes: int, cache: Path
) -> dict[str, Any]:
    """Teacher demonstrations (seeds 0..n-1) and the random/teacher references, cached."""
    cache.mkdir(parents=True, exist_ok=True)
    name = canonical_env_name(env)
    demo_path = cache / f"{name}-{teacher_kind}-{n_demos}.npz"
    ref_path = cache / f"{name}-{teacher_kind}-refs-{eval_episodes}.json"
    teacher = load_teacher(env, kind=teacher_kind)  # type: ignore[arg-type]
    if not demo_path.exists():
        demos = load_demonstrations(collect_trajectories(teacher, env, n_demos, seed=0))
        demos.save_npz(demo_path)
    if not ref_path.exists():
        rand = random_return(env, n_episodes=eval_episodes)
        teach = evaluate(teacher, env, n_episodes=eval_episodes)
        ref_path.write_text(
            json.dumps(
                {
                    "random": rand.mean_return,
                    "teacher": teach.mean_return,
                    "teacher_std": teach.std_return,
                }
            )
        )
    refs = json.loads(ref_path.read_text())
    return {"demos": str(demo_path), **refs}


def _make_algo(cell: Cell, demos: Any) -> Any:
    import sail_sb3

    cls = getattr(sail_sb3, cell.algo.upper())
    return cls(
        "MlpPolicy",
        resolve_env_id(cell.env),
        demonstrations=demos,
        seed=cell.seed,
        **dict(cell.kwargs),
    )


def run_cell(cell: Cell, prepared: dict[str, Any]) -> dict[str, Any]:
    """Train and evaluate one cell; returns its JSON record."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)
    demos = load_demonstrations(prepared["demos"])
    rand, teach = prepared["random"], prepared["teacher"]
    curve: list[dict[str, float]] = []

    class Curve(BaseCallback):
        """Learning curve on held-out seeds; its own evaluation time is not counted."""

        def __init__(self) -> None:
            super().__init__()
            self.eval_time = 0.0
            self.t0 = time.perf_counter()

        def _on_step(self) -> bool:
            if cell.curve_freq and self.num_timesteps // cell.curve_freq > len(curve):
                start = time.perf_counter()
                wall = start - self.t0 - self.eval_time
                res = evaluate(
                    self.model, cell.env, n_episodes=cell.curve_episodes, seed=CURVE_SEED
                )
                self.eval_time += time.perf_counter() - start
                curve.append(
                    {
                        "timesteps": self.num_timesteps,
                        "wall_s": round(wall, 2),
                        "aer": res.mean_return,
                        "p": performance(res.mean_return, rand, teach),
                    }
                )
            return True

    model = _make_algo(cell, demos)
    cb = Curve()
    start = time.perf_counter()
    model.learn(cell.timesteps, callback=cb)
    train_wall = time.perf_counter() - start - cb.eval_time
    res = evaluate(model, cell.env, n_episodes=cell.eval_episodes)
    stats = getattr(model, "last_train_stats", {})
    return {
        "key": cell.key,
        **{k: v for k, v in dataclasses.asdict(cell).items() if k != "kwargs"},
        "kwargs": dict(cell.kwargs),
        "env_id": res.env_id,
        "aer": res.mean_return,
        "aer_std": res.std_return,
        "p": performance(res.mean_return, rand, teach),
        "random_return": rand,
        "teacher_return": teach,
        "env_steps": int(model.num_timesteps),
        "train_wall_s": round(train_wall, 2),
        "iterations": getattr(model, "_iteration", None),
        "final_stats": stats,
        "curve": curve,
        "versions": versions(),
    }


def finished_keys(path: Path) -> set[str]:
    """Keys of the cells already recorded in ``path``."""
    if not path.exists():
        return set()
    with path.open() as f:
        return {json.loads(line)["key"] for line in f if line.strip()}


def _worker(args: tuple[Cell, dict[str, Any]]) -> dict[str, Any]:
    return run_cell(*args)


def run_cells(
    cells: Iterable[Cell], out: Path, *, workers: int = 1, cache: Path | None = None
) -> list[dict[str, Any]]:
    """Run the cells not yet in ``out`` (JSONL), ``workers`` processes at a time."""
    from concurrent.futures import ProcessPoolExecutor

    out.parent.mkdir(parents=True, exist_ok=True)
    cache = cache or out.parent / "data"
    done = finished_keys(out)
    todo = [c for c in cells if c.key not in done]
    prepared = {
        (c.env, c.n_demos, c.teacher): prepare(c.env, c.n_demos, c.teacher, c.eval_episodes, cache)
        for c in todo
    }
    jobs = [(c, prepared[(c.env, c.n_demos, c.teacher)]) for c in todo]
    records = []
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for record in pool.map(_worker, jobs):
            with out.open("a") as f:
                f.write(json.dumps(record) + "\n")
            print(
                f"{record['key']}: P={record['p']:.3f} AER={record['aer']:.1f} "
                f"steps={record['env_steps']} wall={record['train_wall_s']}s",
                flush=True,
            )
            records.append(record)
    return records


def summarize(
    records: list[dict[str, Any]],
) -> dict[tuple[str, str, str, str], dict[str, float]]:
    """Mean/std of P and AER by (algo, variant, env, teacher kind)."""
    groups: dict[tuple[str, str, str, str], list[dict[str, Any]]] = {}
    for r in records:
        key = (r["algo"], r["variant"], canonical_env_name(r["env"]), r["teacher"])
        groups.setdefault(key, []).append(r)
    return {
        k: {
            "p_mean": float(np.mean([r["p"] for r in v])),
            "p_std": float(np.std([r["p"] for r in v])),
            "aer_mean": float(np.mean([r["aer"] for r in v])),
            "n": len(v),
            "wall_s": float(np.mean([r["train_wall_s"] for r in v])),
        }
        for k, v in groups.items()
    }


def load_records(path: Path) -> list[dict[str, Any]]:
    """All records of a JSONL results file."""
    if not path.exists():
        return []
    with path.open() as f:
        return [json.loads(line) for line in f if line.strip()]
