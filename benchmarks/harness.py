"""Shared pieces of the benchmark scripts: data preparation, one training cell, JSONL results.

A *cell* is (algorithm, variant, env, seed, number of teacher trajectories, budget). Its record
holds AER and P on held-out evaluation seeds, the references they are relative to, env steps
and wall time, the final training statistics, versions and CPU model, and the git commit of
the code that made it (``code``: ``commit``, ``dirty``). Finished cells are found in the JSONL
file and skipped, so every benchmark is resumable after a crash. Where the cells run (this
process, local processes, a Ray cluster) is an executor's job: :mod:`benchmarks.executors`.
"""

from __future__ import annotations

import dataclasses
import json
import os
import resource
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from benchmarks.records import (
    append_record,
    code_version,
    failures_path,
    finished_keys,  # noqa: F401  (re-exported, as load_records)
    load_records,  # noqa: F401  (re-exported: the benchmarks read records through here)
    repair,
)
from sail_sb3.common.compat import canonical_env_name, resolve_env_id, versions
from sail_sb3.demos import collect_trajectories, load_demonstrations, save_demonstrations
from sail_sb3.evaluation import EVAL_SEED, evaluate, performance, random_return
from sail_sb3.teachers import load_teacher

#: First seed of the learning-curve evaluations: held out of training, and disjoint from the
#: final evaluation episodes (which start at ``EVAL_SEED``).
CURVE_SEED = EVAL_SEED + 500_000

if TYPE_CHECKING:
    from benchmarks.executors import Executor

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


def prepare_paths(
    env: str, n_demos: int, teacher_kind: str, eval_episodes: int, cache: Path
) -> dict[str, str]:
    """Where :func:`prepare` caches a key's files: ``demos``, ``full`` and ``refs``."""
    name = canonical_env_name(env)
    return {
        "demos": str(cache / f"{name}-{teacher_kind}-{n_demos}.npz"),
        "full": str(cache / f"{name}-{teacher_kind}-{n_demos}-full.npz"),
        "refs": str(cache / f"{name}-{teacher_kind}-refs-{eval_episodes}.json"),
    }


def prepare(
    env: str, n_demos: int, teacher_kind: str, eval_episodes: int, cache: Path
) -> dict[str, Any]:
    """Teacher demonstrations (seeds 0..n-1) and the random/teacher references, cached.

    Returns ``{"demos": <observation-only npz>, "full": <npz with the teacher's actions and
    rewards>, "random": ..., "teacher": ..., "teacher_std": ...}``. Only BC and GAIL (which
    learn from actions) read ``"full"``; both files hold the same episodes.
    """
    cache.mkdir(parents=True, exist_ok=True)
    paths = prepare_paths(env, n_demos, teacher_kind, eval_episodes, cache)
    demo_path, full_path, ref_path = (Path(paths[k]) for k in ("demos", "full", "refs"))
    teacher = load_teacher(env, kind=teacher_kind)  # type: ignore[arg-type]
    if not demo_path.exists() or not full_path.exists():
        trajectories = collect_trajectories(teacher, env, n_demos, seed=0)
        if not demo_path.exists():
            load_demonstrations(trajectories).save_npz(demo_path)
        if not full_path.exists():
            save_demonstrations(trajectories, full_path, format="npz")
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
    return {"demos": str(demo_path), "full": str(full_path), **refs}


def load_transitions_with_actions(path: str | Path, *, channel_first: bool = False) -> Any:
    """imitation ``Transitions`` with the teacher's actions, read back from a "full" npz.

    Args:
        path: the npz.
        channel_first: transpose image observations ``(H, W, C)`` to ``(C, H, W)``, the
            layout of SB3's CNN policies (``VecTransposeImage``).

    Raises:
        ValueError: if the file holds no ``acts`` (an observation-only file).
    """
    from imitation.data import types

    with np.load(path) as data:
        if "acts" not in data:
            raise ValueError(f"{path} holds no teacher actions ('acts')")
        obs, acts, lengths = data["obs"], data["acts"], data["lengths"]
        terminal = data["terminal"] if "terminal" in data else np.ones(len(lengths), bool)
    if channel_first:
        obs = np.ascontiguousarray(obs.transpose(0, 3, 1, 2))
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    cur = np.concatenate([np.arange(s, s + n - 1) for s, n in zip(starts, lengths, strict=True)])
    dones = np.zeros(len(cur), dtype=bool)
    dones[np.cumsum(lengths - 1) - 1] = terminal
    return types.Transitions(
        obs=obs[cur],
        acts=acts,
        infos=np.array([{}] * len(cur)),
        next_obs=obs[cur + 1],
        dones=dones,
    )


def _gail_with_actions() -> type[Any]:
    """imitation's GAIL with the teacher's actions: :class:`sail_sb3.gaifo.GAIfO` whose reward
    net also sees actions and whose expert data comes from the "full" npz."""
    from sail_sb3.gaifo import GAIfO

    class GAILWithActions(GAIfO):
        use_action = True

        def _expert_transitions(self, demonstrations: Any, action_space: Any) -> Any:
            from stable_baselines3.common.preprocessing import is_image_space

            # GAIfO transposes an image env (VecTransposeImage); the npz holds it as rendered
            image = is_image_space(self.env.observation_space, check_channels=False)
            return load_transitions_with_actions(demonstrations, channel_first=image)

    return GAILWithActions


class _BC:
    """imitation's BC on the teacher's (observation, action) pairs; no env steps.

    On image observations its policy is SB3's ``ActorCriticCnnPolicy`` (NatureCNN) on the
    channel-first frames, as SB3 builds it for a CNN (``policy="CnnPolicy"``)."""

    num_timesteps = 0

    def __init__(
        self,
        env: str,
        full: str,
        seed: int,
        n_batches: int = 3000,
        net_arch: list[int] | None = None,
        policy: str = "MlpPolicy",
        normalize_obs: bool = False,
        n_epochs: int | None = None,
        **kwargs: Any,
    ):
        import tempfile

        import gymnasium as gym
        import torch
        from imitation.algorithms import bc
        from imitation.util import logger as imit_logger

        torch.manual_seed(seed)
        self._logdir = tempfile.TemporaryDirectory(prefix="sail_sb3_bc_")
        from stable_baselines3.common.vec_env import VecTransposeImage

        e = gym.make(resolve_env_id(env))
        self.n_batches = int(n_batches)
        obs_space = e.observation_space
        image = policy == "CnnPolicy"
        if image:
            from stable_baselines3.common.policies import ActorCriticCnnPolicy

            obs_space = VecTransposeImage.transpose_space(obs_space)  # type: ignore[arg-type]
            kwargs["policy"] = ActorCriticCnnPolicy(
                obs_space,
                e.action_space,
                lr_schedule=lambda _: torch.finfo(torch.float32).max,  # BC's own optimiser
                **({"net_arch": list(net_arch)} if net_arch is not None else {}),
            )
        elif net_arch is not None or normalize_obs:  # imitation's FeedForward32Policy, another
            # width; normalize_obs: observations standardised in the policy, as imitation's
            # MuJoCo BC configurations do (NormalizeFeaturesExtractor with RunningNorm)
            from imitation.policies.base import NormalizeFeaturesExtractor
            from stable_baselines3.common.policies import ActorCriticPolicy

            extractor = {"features_extractor_class": NormalizeFeaturesExtractor}
            kwargs["policy"] = ActorCriticPolicy(
                e.observation_space,
                e.action_space,
                lr_schedule=lambda _: torch.finfo(torch.float32).max,  # BC's own optimiser
                net_arch=list(net_arch) if net_arch is not None else [32, 32],
                **(extractor if normalize_obs else {}),
            )
        self.n_epochs = None if n_epochs is None else int(n_epochs)
        self.trainer = bc.BC(
            observation_space=obs_space,
            action_space=e.action_space,
            demonstrations=load_transitions_with_actions(full, channel_first=image),
            rng=np.random.default_rng(seed),
            custom_logger=imit_logger.configure(self._logdir.name, []),
            **kwargs,
        )
        e.close()
        self.last_train_stats: dict[str, float] = {}

    def learn(self, total_timesteps: int = 0, callback: Any = None) -> _BC:
        if self.n_epochs is not None:  # whole passes over the demonstrations (imitation's)
            self.trainer.train(n_epochs=self.n_epochs, progress_bar=False, log_interval=10**9)
        else:
            self.trainer.train(n_batches=self.n_batches, progress_bar=False, log_interval=10**9)
        return self

    def predict(self, *args: Any, **kwargs: Any) -> Any:
        return self.trainer.policy.predict(*args, **kwargs)


#: Algorithms trained from the teacher's actions (imitation, compat stack): they read the
#: "full" npz instead of the observation-only one.
WITH_ACTIONS = ("bc", "gail")


def _make_algo(cell: Cell, demos: Any, prepared: dict[str, Any] | None = None) -> Any:
    import sail_sb3
    from sail_sb3.common.hyperparams import parse_hyperparams

    # records hold kwargs in YAML form (a schedule as "lin_5e-4"); constructors get objects
    kwargs = parse_hyperparams(dict(cell.kwargs))
    if cell.algo == "bc":
        # BC takes policy= itself
        assert prepared is not None
        return _BC(cell.env, prepared["full"], cell.seed, **kwargs)
    if cell.algo in ("gaifo", "gail"):
        kwargs.setdefault("allow_variable_horizon", True)
    if cell.algo == "gail":
        assert prepared is not None
        cls = _gail_with_actions()
        demos = prepared["full"]
    else:
        cls = getattr(sail_sb3, cell.algo.upper())
    policy = kwargs.pop("policy", "MlpPolicy")  # "CnnPolicy" on image envs
    return cls(
        policy,
        resolve_env_id(cell.env),
        demonstrations=demos,
        seed=cell.seed,
        **kwargs,
    )


def _stat(stats: dict[str, Any], name: str) -> float | None:
    value = stats.get(name)
    return None if value is None else float(value)


def run_cell(cell: Cell, prepared: dict[str, Any]) -> dict[str, Any]:
    """Train and evaluate one cell; returns its JSON record."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)
    demos = load_demonstrations(prepared["demos"])  # observations only
    rand, teach = prepared["random"], prepared["teacher"]
    curve: list[dict[str, float]] = []

    class Curve(BaseCallback):
        """Learning curve on held-out seeds; its own evaluation time is not counted.

        Each point also holds the algorithm's latest D accuracy and G loss, when it has them.
        """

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
                point: dict[str, Any] = {
                    "timesteps": self.num_timesteps,
                    "wall_s": round(wall, 2),
                    "aer": res.mean_return,
                    "p": performance(res.mean_return, rand, teach),
                }
                latest = getattr(model, "last_train_stats", {}) or {}
                for name in ("discriminator_accuracy", "generator_loss"):
                    if _stat(latest, name) is not None:
                        point[name] = _stat(latest, name)
                curve.append(point)
            return True

    cell_start = time.perf_counter()
    model = _make_algo(cell, demos, prepared)
    cb = Curve()
    start = time.perf_counter()
    model.learn(cell.timesteps, callback=cb)
    train_wall = time.perf_counter() - start - cb.eval_time
    res = evaluate(model, cell.env, n_episodes=cell.eval_episodes)
    stats = getattr(model, "last_train_stats", {})
    history = getattr(model, "train_history", None)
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
        "cell_wall_s": round(time.perf_counter() - cell_start, 2),
        "iterations": getattr(model, "_iteration", None),
        "final_stats": stats,
        "d_accuracy": _stat(stats, "discriminator_accuracy"),
        "g_loss": _stat(stats, "generator_loss"),
        "teacher_std": prepared.get("teacher_std"),
        # the worker's peak resident memory (one cell per worker process, see run_cells)
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "curve": curve,
        "train_history": _thin(history) if history else None,
        "versions": versions(),
    }


def _thin(history: list[dict[str, float]], n: int = 100) -> list[dict[str, float]]:
    """At most ``n`` evenly spaced entries of a per-round history (the last one included)."""
    if len(history) <= n:
        return list(history)
    idx = np.unique(np.linspace(0, len(history) - 1, n).round().astype(int))
    return [history[i] for i in idx]


def _same_kwargs(cell: Cell, recorded: Any) -> bool:
    """Whether a record's ``kwargs`` are the cell's (compared as JSON)."""
    return json.dumps(dict(cell.kwargs), sort_keys=True) == json.dumps(recorded, sort_keys=True)


def run_cells(
    cells: Iterable[Cell],
    out: Path,
    *,
    executor: Executor | None = None,
    workers: int = 1,
    cache: Path | None = None,
) -> list[dict[str, Any]]:
    """Run the cells not yet in ``out`` (JSONL) on ``executor``; returns the new records.

    Args:
        cells: the grid.
        out: the results file; cells whose key it holds are skipped (an interrupted grid
            resumes without running or writing a cell twice).
        executor: where the cells run (:mod:`benchmarks.executors`); default
            ``LocalExecutor(workers=workers)``.
        workers: cells at a time of the default executor.
        cache: where teacher data is cached (default ``<out's folder>/data``).

    This process alone writes ``out``: one line per finished cell, appended whole (see
    :mod:`benchmarks.records`), with the git commit of the code that made it. Cells that fail
    (their code raised, or their worker died more than ``max_retries`` times) go to
    ``<out>.failures.jsonl`` with the reason; the rest of the grid goes on, and a
    ``RuntimeError`` naming them is raised at the end.
    """
    from benchmarks.executors import Finished, LocalExecutor

    out.parent.mkdir(parents=True, exist_ok=True)
    cache = cache or out.parent / "data"
    executor = executor or LocalExecutor(workers=workers)
    repair(out)
    recorded = {r["key"]: r.get("kwargs") for r in load_records(out)} if out.exists() else {}
    done = set(recorded)
    todo: list[Cell] = []
    stale: list[str] = []
    for c in cells:  # each key once, in grid order (``cells`` may be a one-pass iterable)
        if c.key in recorded and not _same_kwargs(c, recorded[c.key]):
            stale.append(c.key)
        if c.key not in done:
            done.add(c.key)
            todo.append(c)
    if stale:
        print(
            f"{len(stale)} finished cell(s) in {out} were made with other constructor arguments "
            f"than this grid's (e.g. {stale[0]}): their records are kept, not re-run; write "
            "to another --out to run them with this grid's arguments",
            file=sys.stderr,
        )
    code = code_version()
    records: list[dict[str, Any]] = []
    failures: list[str] = []
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    progress = _Progress(len(todo), executor.name)
    for event in executor.run(todo, cache):
        if not isinstance(event, Finished):
            progress.started()
            continue
        cell = event.cell
        if event.record is None:
            failures.append(cell.key)
            append_record(
                failures_path(out),
                {
                    "key": cell.key,
                    "error": event.error,
                    "attempts": event.attempts,
                    "code": code,
                    "executor": executor.name,
                    "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                },
            )
            last = (event.error or "").strip().splitlines()[-1:] or ["?"]
            progress.finished(f"{cell.key}: FAILED after {event.attempts} attempt(s): {last[0]}")
            continue
        record = {
            **event.record,
            "code": code,
            "executor": executor.name,
            "attempts": event.attempts,
        }
        append_record(out, record)
        records.append(record)
        progress.finished(
            f"{record['key']}: P={record['p']:.3f} AER={record['aer']:.1f} "
            f"steps={record['env_steps']} wall={record['train_wall_s']}s",
            ok=True,
        )
    progress.close()
    if failures:
        raise RuntimeError(
            f"{len(failures)} cell(s) failed (the others were recorded; reasons in "
            f"{failures_path(out)}): {', '.join(failures)}"
        )
    return records


class _Progress:
    """Cells done / running / failed with an ETA: a live bar on a terminal, a line per cell."""

    def __init__(self, total: int, backend: str) -> None:
        from tqdm import tqdm

        self.total, self.done, self.failed, self.running = total, 0, 0, 0
        self.t0 = time.perf_counter()
        self.label = "in flight" if backend == "ray" else "running"
        self.bar = tqdm(total=total, unit="cell", disable=not sys.stderr.isatty() or total == 0)

    def _status(self) -> str:
        n = self.done + self.failed
        eta = ""
        if n:
            left = (time.perf_counter() - self.t0) / n * (self.total - n)
            eta = f", ETA {left / 60:.1f} min"
        counts = f"{n}/{self.total} finished, {self.failed} failed"
        return f"[{counts}, {self.running} {self.label}{eta}]"

    def started(self) -> None:
        self.running += 1
        self.bar.set_postfix_str(f"{self.running} {self.label}, {self.failed} failed")

    def finished(self, line: str, ok: bool = False) -> None:
        self.running -= 1
        if ok:
            self.done += 1
        else:
            self.failed += 1
        self.bar.update(1)
        self.bar.set_postfix_str(f"{self.running} {self.label}, {self.failed} failed")
        self.bar.write(f"{line} {self._status()}")

    def close(self) -> None:
        self.bar.close()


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


def first_reaching(record: dict[str, Any], level: float) -> dict[str, Any] | None:
    """The first learning-curve point of ``record`` with P >= ``level`` (``timesteps``,
    ``wall_s``, ``p``, ...), or ``None`` if the curve never gets there."""
    for point in record.get("curve") or []:
        if point["p"] >= level:
            return point
    return None
