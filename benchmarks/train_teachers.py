"""Train the trained teachers, evaluate them and the scripted ones, and record the results.

Usage::

    OMP_NUM_THREADS=1 python -m benchmarks.train_teachers [--envs CartPole-v1 ...] \
        [--out sail_sb3/data/teachers] [--seed 0] [--episodes 100]

For each environment: trains its :data:`sail_sb3.teachers.TEACHER_CONFIGS` recipe (saving
``<out>/<canonical name>.zip``), evaluates the trained teacher, the scripted teacher (when one
exists) and the uniform-random policy with :func:`sail_sb3.evaluation.evaluate` on held-out
seeds, merges the numbers into ``<out>/results.json`` and prints a table.
"""

from __future__ import annotations

import argparse
import io
import json
import time
import zipfile
from pathlib import Path
from typing import Any

import torch

from sail_sb3.common.compat import canonical_env_name, resolve_env_id, versions
from sail_sb3.evaluation import evaluate, random_return
from sail_sb3.teachers import (
    BELOW_BAND_FLOORS,
    TEACHER_BANDS,
    TEACHER_CONFIGS,
    available_scripted_teachers,
    load_sb3_teacher,
    scripted_teacher,
    ships_below_band,
    train_teacher,
)


def slim_teacher_zip(path: Path) -> None:
    """Drop the optimizers' moment estimates from an SB3 zip (a teacher is only used to act).

    The ``state`` of every optimizer in the zip (``policy.optimizer.pth`` for PPO / DQN;
    ``actor.optimizer.pth``, ``critic.optimizer.pth`` and ``ent_coef_optimizer.pth`` for
    SAC / TD3: Adam's running averages, as large as the networks twice over) is emptied; their
    hyper-parameters are kept, so the zip loads with the usual ``BaseAlgorithm.load`` and
    training can still resume (Adam re-initialises its state).

    Args:
        path: the zip to rewrite in place.
    """
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    optimizers = [name for name in members if name.endswith("optimizer.pth")]
    if not optimizers:
        return
    for name in optimizers:
        state = torch.load(io.BytesIO(members[name]), weights_only=False)
        state["state"] = {}
        buffer = io.BytesIO()
        torch.save(state, buffer)
        members[name] = buffer.getvalue()
    tmp = path.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, content in members.items():
            archive.writestr(name, content)
    tmp.replace(path)


def _entry(result: Any, band: float, wall_s: float) -> dict[str, Any]:
    return {
        "mean_return": result.mean_return,
        "std_return": result.std_return,
        "n_episodes": result.n_episodes,
        "band": band,
        "passed": bool(result.mean_return >= band),
        "eval_wall_s": round(wall_s, 2),
    }


def run_env(
    env_id: str,
    *,
    out: Path,
    seed: int,
    episodes: int,
    train: bool,
    previous: dict[str, Any] | None = None,
    n_timesteps: int | None = None,
) -> dict[str, Any]:
    """Train (optionally) and evaluate every teacher of one environment.

    Args:
        env_id: environment id or bare name.
        out: directory of the zips and ``results.json``.
        seed: training seed.
        episodes: evaluation episodes.
        train: train the teacher; otherwise evaluate the zip already in ``out`` (if any).
        previous: the environment's earlier ``results.json`` entry; without training, its
            training seed, steps and wall time are kept.
        n_timesteps: training steps instead of the recipe's.

    Returns:
        The environment's entry of ``results.json``.
    """
    name = canonical_env_name(resolve_env_id(env_id))
    band = TEACHER_BANDS[name]
    entry: dict[str, Any] = {"env_id": resolve_env_id(env_id), "band": band}

    start = time.perf_counter()
    rand = random_return(env_id, n_episodes=episodes)
    entry["random"] = _entry(rand, band, time.perf_counter() - start)
    entry["random"].pop("passed")

    if name in TEACHER_CONFIGS and (train or (out / f"{name}.zip").is_file()):
        config = TEACHER_CONFIGS[name]
        train_s = None
        old = (previous or {}).get("trained", {})
        if not train:
            train_s = old.get("train_wall_s")
            seed = old.get("seed", seed)
            n_timesteps = old.get("n_timesteps", n_timesteps)
        if train:
            start = time.perf_counter()
            train_teacher(env_id, seed=seed, total_timesteps=n_timesteps, cache_dir=out)
            slim_teacher_zip(out / f"{name}.zip")
            train_s = time.perf_counter() - start
        model = load_sb3_teacher(out / f"{name}.zip", env_id, algo=config.algo)
        start = time.perf_counter()
        result = evaluate(model, env_id, n_episodes=episodes)
        trained = _entry(result, band, time.perf_counter() - start)
        trained.update(
            algo=config.algo,
            n_timesteps=config.n_timesteps if n_timesteps is None else n_timesteps,
            n_envs=config.n_envs,
            seed=seed,
            source=config.source,
            train_wall_s=None if train_s is None else round(train_s, 1),
            zip=f"{name}.zip",
        )
        below_band = ships_below_band(name, result.mean_return)
        trained["shipped"] = bool(trained["passed"] or below_band)
        if below_band:
            trained.update(below_band=True, floor=BELOW_BAND_FLOORS[name])
        entry["trained"] = trained

    if name in available_scripted_teachers():
        teacher = scripted_teacher(env_id)
        start = time.perf_counter()
        result = evaluate(teacher, env_id, n_episodes=episodes)
        entry["scripted"] = _entry(result, band, time.perf_counter() - start)
        entry["scripted"]["controller"] = teacher.name
    return entry


def _table(results: dict[str, Any]) -> str:
    lines = [
        f"{'env':<24} {'teacher':<9} {'algo':<5} {'mean':>9} {'std':>8} {'band':>7} "
        f"{'pass':>5} {'train s':>8}"
    ]
    for name, entry in results.items():
        for kind in ("trained", "scripted", "random"):
            if kind not in entry:
                continue
            e = entry[kind]
            algo = e.get("algo", "-")
            passed = "-" if "passed" not in e else ("yes" if e["passed"] else "NO")
            train_s = e.get("train_wall_s")
            lines.append(
                f"{name:<24} {kind:<9} {algo:<5} {e['mean_return']:>9.2f} "
                f"{e['std_return']:>8.2f} {entry['band']:>7.1f} {passed:>5} "
                f"{'-' if train_s is None else f'{train_s:.0f}':>8}"
            )
    return "\n".join(lines)


#: Environments that need the ``mujoco`` extra.
MUJOCO_ENVS = ("InvertedPendulum", "Hopper", "HalfCheetah")


def _default_envs() -> list[str]:
    from sail_sb3.common.compat import mujoco_available

    return [e for e in TEACHER_BANDS if mujoco_available() or e not in MUJOCO_ENVS]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point.

    Args:
        argv: command-line arguments (``sys.argv[1:]`` when omitted).

    Returns:
        The full content written to ``results.json``.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--envs",
        nargs="+",
        default=_default_envs(),
        help="environments (default: every env with a band, MuJoCo's where mujoco is installed)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("sail_sb3/data/teachers"),
        help="where the zips and results.json go (default: the package's shipped teachers)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument(
        "--n-timesteps", type=int, default=None, help="training steps instead of the recipe's"
    )
    parser.add_argument(
        "--no-train", action="store_true", help="evaluate the zips already in --out"
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(1)

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    results_path = out / "results.json"
    data: dict[str, Any] = {}
    if results_path.is_file():
        data = json.loads(results_path.read_text(encoding="utf-8"))
    envs_data: dict[str, Any] = data.get("envs", {})
    for env_id in args.envs:
        name = canonical_env_name(resolve_env_id(env_id))
        envs_data[name] = run_env(
            env_id,
            out=out,
            seed=args.seed,
            episodes=args.episodes,
            train=not args.no_train,
            previous=envs_data.get(name),
            n_timesteps=args.n_timesteps,
        )
        data = {
            **data,
            "versions": versions(),
            "eval_episodes": args.episodes,
            "envs": envs_data,
        }
        results_path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        print(_table({name: envs_data[name]}), flush=True)
    print(_table(envs_data), flush=True)
    return data


if __name__ == "__main__":
    main()
