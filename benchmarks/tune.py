"""Hyper-parameter search for SAIL, IUPE and BCO: Optuna locally, or Ray Tune on a cluster.

    python -m benchmarks.tune --algo sail --env LunarLander --trials 50
    python -m benchmarks.tune --algo sail --env LunarLander --trials 200 --backend ray \\
        [--address auto|HOST:PORT] [--workers N]
    python -m benchmarks.tune --algo iupe --env CartPole-v1 --trials 20 [--timesteps T]
        [--seeds K] [--episodes E] [--report-every STEPS] [--profile paper|smoke|...]
        [--kwargs JSON] [--out FILE.yml] [--jsonl FILE.jsonl]

Each trial draws the parameters of the algorithm's search space
(:mod:`benchmarks.search_spaces`), builds the model with the benchmark harness (the profile's
constructor arguments, ``--kwargs`` on top, the trial's parameters on top of those) and trains
it with seeds ``0 .. K-1`` (``--seeds``, one after the other). Its score is the mean P over the
K models, each evaluated on ``--episodes`` episodes seeded from
:data:`sail_sb3.seeds.TUNE_SEED` (2,000,000) upwards; the random and teacher references of P
are measured on the same episodes. The held-out evaluation episodes (``EVAL_SEED`` = 1,000,000
upwards, and the learning curves' ``CURVE_SEED`` ones) are never used, so a configuration
chosen here is reported on episodes the search never saw (``python -m benchmarks.run``).

Early stopping: every ``--report-every`` env steps the model being trained is evaluated and
the trial reports its running score (the mean P of the seeds finished so far and the current
one) at its cumulative env steps (``seed index x T + steps``). ``--backend local`` runs the
trials one after the other with Optuna alone (``TPESampler`` seeded with ``--seed``,
``SuccessiveHalvingPruner``); ``--backend ray`` runs ``--workers`` trials at a time with Ray
Tune (``OptunaSearch`` seeded with ``--seed``, ``ASHAScheduler``: the asynchronous version of
the same successive halving), one CPU per trial.

Outputs:

* ``--out`` (default ``benchmarks/hyperparams/<algo>.yml``): the best configuration as an
  rl-zoo3-style entry ``<env>: {n_timesteps: T, <constructor kwargs>}`` with a comment
  saying how it was found; other envs' entries in the file are kept. Read it with
  :func:`sail_sb3.common.hyperparams.load_hyperparams`, ``sail-sb3 train --hyperparams FILE``
  or ``python -m benchmarks.run --hyperparams FILE``.
* ``--jsonl`` (default ``benchmarks/results/tune-<algo>-<env>.jsonl``): one record per trial
  (appended): parameters, full constructor kwargs, state (``complete`` / ``pruned`` /
  ``failed``), score, P of each seed, every intermediate report and the evaluation seeds used.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import shlex
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from benchmarks.harness import RESULTS_DIR, Cell, _make_algo, prepare
from benchmarks.search_spaces import (
    SEARCH_SPACES,
    default_point,
    ray_param_space,
    search_space,
    suggest_all,
)
from sail_sb3.common.compat import canonical_env_name, versions
from sail_sb3.common.hyperparams import save_hyperparams
from sail_sb3.seeds import EVAL_SEED, TUNE_SEED

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
BACKENDS = ("local", "ray")
#: The metric both backends maximise: the trial's (running) mean P on TUNE_SEED episodes.
METRIC = "p"
#: Ray Tune's time attribute for ASHA: cumulative env steps of the trial over its seeds.
TIME_ATTR = "env_steps"

#: A trial's report: ``(cumulative env steps, running mean P, the record so far, complete)``.
Reporter = Callable[[int, float, dict[str, Any], bool], None]


@dataclasses.dataclass(frozen=True)
class TrialSetup:
    """Everything a trial needs besides its parameters (sent to Ray workers as it is).

    Attributes:
        algo: ``sail``, ``iupe`` or ``bco``.
        env: environment id.
        teacher: teacher kind of the demonstrations.
        n_demos: number of teacher trajectories.
        timesteps: env steps of each model.
        seeds: models per trial, seeded ``0 .. seeds - 1``.
        episodes: TUNE_SEED episodes per evaluation.
        report_every: env steps between two intermediate reports.
        base_kwargs: constructor arguments under the trial's (profile, ``--kwargs``).
        demos_npz: bytes of the observation-only demonstration file (so a trial on another
            node needs no shared file system).
        random_return, teacher_return: P's references on the same TUNE_SEED episodes.
    """

    algo: str
    env: str
    teacher: str
    n_demos: int
    timesteps: int
    seeds: int
    episodes: int
    report_every: int
    base_kwargs: dict[str, Any]
    demos_npz: bytes
    random_return: float
    teacher_return: float


def default_timesteps(profile: Any, algo: str, env: str) -> int:
    """The env steps ``benchmarks.run`` gives ``algo`` on ``env`` in ``profile``.

    SAIL and IUPE get the profile's ``lfo_budget``; BCO its random phase,
    ``|A| x bco_random_per_action`` (as ``benchmarks.run.build_cells``).
    """
    from benchmarks.run import N_ACTIONS

    name = canonical_env_name(env)
    if algo == "bco":
        if name not in N_ACTIONS:
            raise ValueError(f"no BCO budget known for {env}: pass --timesteps")
        return int(N_ACTIONS[name] * profile.bco_random_per_action)
    if name not in profile.lfo_budget:
        raise ValueError(f"the profile has no budget for {env}: pass --timesteps")
    return int(profile.lfo_budget[name])


def trial_kwargs(setup: TrialSetup, params: dict[str, Any]) -> dict[str, Any]:
    """The constructor arguments of a trial: the base ones, the trial's parameters on top."""
    kwargs = {**setup.base_kwargs, **params}
    if setup.algo == "bco":  # benchmarks.run: BCO's random phase is its whole budget
        kwargs.setdefault("n_random_steps", setup.timesteps)
    return kwargs


def _eval_seeds(result: Any) -> list[int]:
    return list(range(int(result.seed), int(result.seed) + int(result.n_episodes)))


def run_trial(setup: TrialSetup, params: dict[str, Any], report: Reporter) -> dict[str, Any]:
    """Train ``setup.seeds`` models with ``params`` and score them on TUNE_SEED episodes.

    Args:
        setup: the study's fixed part.
        params: the trial's parameters (constructor arguments).
        report: called every ``setup.report_every`` env steps and once at the end of each
            seed; it may raise to stop the trial (Optuna's ``TrialPruned``).

    Returns:
        The trial's record: ``score`` (mean P over the seeds), ``p`` and ``aer`` per seed,
        ``reports`` and ``eval_seeds`` (every episode seed evaluated on).
    """
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    from sail_sb3.demos import load_demonstrations
    from sail_sb3.evaluation import evaluate, performance

    torch.set_num_threads(1)
    kwargs = trial_kwargs(setup, params)
    seeds_used: set[int] = set()
    record: dict[str, Any] = {
        "params": params,
        "kwargs": kwargs,
        "p_per_seed": [],
        "aer_per_seed": [],
        "reports": [],
        "eval_seeds": [],
    }

    def score(p_now: float | None) -> float:
        done = list(record["p_per_seed"])
        values = done + ([p_now] if p_now is not None else [])
        return float(sum(values) / len(values))

    def evaluation(model: Any) -> tuple[float, float]:
        res = evaluate(model, setup.env, n_episodes=setup.episodes, seed=TUNE_SEED)
        seeds_used.update(_eval_seeds(res))
        record["eval_seeds"] = sorted(seeds_used)
        p = performance(res.mean_return, setup.random_return, setup.teacher_return)
        return res.mean_return, p

    def send(step: int, value: float, complete: bool) -> None:
        record["reports"].append({TIME_ATTR: step, METRIC: value})
        report(step, value, record, complete)

    class Report(BaseCallback):
        """Evaluates the model every ``report_every`` env steps (before the end) and reports."""

        def __init__(self, offset: int) -> None:
            super().__init__()
            self.offset = offset
            self.reported = 0

        def _on_step(self) -> bool:
            n = self.num_timesteps // setup.report_every
            if n > self.reported and self.num_timesteps < setup.timesteps:
                self.reported = n
                _, p = evaluation(self.model)
                send(self.offset + self.num_timesteps, score(p), False)
            return True

    with tempfile.TemporaryDirectory(prefix="sail_sb3_tune_") as tmp:
        demos_path = Path(tmp) / "demos.npz"
        demos_path.write_bytes(setup.demos_npz)
        demos = load_demonstrations(demos_path)
        start = time.perf_counter()
        for seed in range(setup.seeds):
            cell = Cell(
                algo=setup.algo,
                env=setup.env,
                seed=seed,
                n_demos=setup.n_demos,
                timesteps=setup.timesteps,
                teacher=setup.teacher,
                kwargs=tuple(sorted(kwargs.items())),
            )
            model = _make_algo(cell, demos)
            model.learn(setup.timesteps, callback=Report(seed * setup.timesteps))
            aer, p = evaluation(model)
            record["p_per_seed"].append(p)
            record["aer_per_seed"].append(aer)
            last = seed == setup.seeds - 1
            if last:
                record["score"] = score(None)
                record["wall_s"] = round(time.perf_counter() - start, 2)
            send((seed + 1) * setup.timesteps, score(None), last)
    return record


# --------------------------------------------------------------------------------------------
# backends
# --------------------------------------------------------------------------------------------


def run_local(
    setup: TrialSetup,
    *,
    trials: int,
    seed: int,
    fixed: set[str],
    reduction_factor: int,
    start: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Optuna alone, in this process: TPE sampler, successive-halving pruner.

    Args:
        start: a configuration to run as trial 0 (``enqueue_trial``), e.g. the defaults;
            ``None``: every trial is drawn.

    Returns:
        One record per trial (with ``trial``, ``state`` and, unless it failed, its reports).
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        direction="maximize",
        sampler=optuna.samplers.TPESampler(seed=seed),
        pruner=optuna.pruners.SuccessiveHalvingPruner(
            min_resource=setup.report_every, reduction_factor=reduction_factor
        ),
    )
    if start is not None:
        study.enqueue_trial(start)
    records: list[dict[str, Any]] = []

    def objective(trial: optuna.Trial) -> float:
        params = suggest_all(trial, setup.algo, fixed)
        latest: dict[str, Any] = {"params": params, "kwargs": trial_kwargs(setup, params)}

        def report(step: int, value: float, record: dict[str, Any], complete: bool) -> None:
            latest.update(record)
            if complete:
                return
            trial.report(value, step)
            if trial.should_prune():
                raise optuna.TrialPruned(f"pruned at {step} env steps (P {value:.3f})")

        base = {"trial": trial.number, "default": start is not None and params == start}
        try:
            record = run_trial(setup, params, report)
        except optuna.TrialPruned:
            records.append({**base, "state": "pruned", **latest, "score": None})
            _print_trial(records[-1])
            raise
        except Exception as exc:
            records.append({**base, "state": "failed", **latest, "error": repr(exc)})
            _print_trial(records[-1])
            raise
        records.append({**base, "state": "complete", **record})
        _print_trial(records[-1])
        return float(record["score"])

    study.optimize(objective, n_trials=trials, catch=(Exception,))
    return records


def _ray_trainable(config: dict[str, Any], setup: TrialSetup) -> None:
    """A Ray Tune function trainable: one trial, reporting through ``ray.tune.report``."""
    from ray import tune

    def report(step: int, value: float, record: dict[str, Any], complete: bool) -> None:
        tune.report(
            {METRIC: value, TIME_ATTR: step, "complete": complete, "record": json.dumps(record)}
        )

    run_trial(setup, _plain(config), report)


def _plain(params: dict[str, Any]) -> dict[str, Any]:
    """``params`` with numpy scalars (which Ray's domains may draw) as Python numbers."""
    return {k: v.item() if hasattr(v, "item") else v for k, v in params.items()}


def run_ray(
    setup: TrialSetup,
    *,
    trials: int,
    seed: int,
    fixed: set[str],
    reduction_factor: int,
    address: str | None,
    workers: int,
    storage: Path,
    name: str,
    start: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Ray Tune: ``OptunaSearch`` (seeded) and ``ASHAScheduler``, one CPU per trial.

    ``start``: a configuration ``OptunaSearch`` evaluates first (``points_to_evaluate``).

    Joins the cluster at ``address`` if one is given (``benchmarks`` travels with the job as a
    ``py_modules`` entry; the nodes need ``sail-sb3`` installed), else starts Ray on this
    machine with ``workers`` CPUs; shuts it down at the end if it started it.

    Returns:
        One record per trial.
    """
    import ray
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    started = False
    if not ray.is_initialized():
        package = str(Path(__file__).resolve().parent)
        runtime_env = {"py_modules": [package], "excludes": ["results", "__pycache__"]}
        options: dict[str, Any] = {
            "include_dashboard": False,
            "log_to_driver": False,
            "runtime_env": runtime_env,
        }
        if address:
            ray.init(address=address, **options)
        else:
            # "local": a new instance, never one that another process started on this machine
            ray.init(address="local", num_cpus=workers, **options)
        started = True
    try:
        max_t = setup.seeds * setup.timesteps
        tuner = tune.Tuner(
            tune.with_resources(tune.with_parameters(_ray_trainable, setup=setup), {"cpu": 1}),
            param_space=ray_param_space(setup.algo, fixed),
            tune_config=tune.TuneConfig(
                metric=METRIC,
                mode="max",
                search_alg=OptunaSearch(
                    seed=seed, points_to_evaluate=[start] if start is not None else None
                ),
                scheduler=ASHAScheduler(
                    time_attr=TIME_ATTR,
                    max_t=max_t,
                    grace_period=min(setup.report_every, max_t),
                    reduction_factor=reduction_factor,
                ),
                num_samples=trials,
            ),
            run_config=tune.RunConfig(name=name, storage_path=str(storage.resolve()), verbose=0),
        )
        grid = tuner.fit()
        records = []
        for i in range(len(grid)):
            result = grid[i]
            metrics = result.metrics or {}
            record = json.loads(metrics["record"]) if "record" in metrics else {}
            params = _plain(result.config or {})
            base = {
                "trial": i,
                "ray_trial_id": metrics.get("trial_id"),
                "default": start is not None and params == start,
            }
            if result.error is not None:
                state = "failed"
                record.setdefault("params", params)
                record["error"] = repr(result.error)
            elif metrics.get("complete"):
                state = "complete"
            else:
                state = "pruned"
                record["score"] = None
            record.setdefault("params", params)
            record.setdefault("kwargs", trial_kwargs(setup, params))
            records.append({**base, "state": state, **record})
            _print_trial(records[-1])
        return records
    finally:
        if started:
            ray.shutdown()


# --------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------


def _print_trial(record: dict[str, Any]) -> None:
    params = ", ".join(f"{k}={_short(v)}" for k, v in record.get("params", {}).items())
    if record["state"] == "complete":
        what = f"score {record['score']:.3f} (P per seed {_short(record['p_per_seed'])})"
    elif record["state"] == "pruned":
        last = record.get("reports") or [{}]
        what = f"pruned at {last[-1].get(TIME_ATTR, 0)} env steps"
    else:
        what = f"failed: {record.get('error')}"
    tag = " (the default configuration)" if record.get("default") else ""
    print(f"trial {record['trial']}{tag}: {what}; {params}", flush=True)


def _default_line(records: list[dict[str, Any]]) -> str:
    """What the enqueued default configuration scored, for the YAML comment."""
    default = next((r for r in records if r.get("default")), None)
    if default is None:
        return "the default configuration did not run"
    if default["state"] == "complete":
        return (
            f"the default configuration (trial {default['trial']}): mean P "
            f"{default['score']:.3f} (P per seed {_short(default['p_per_seed'])})"
        )
    if default["state"] == "pruned":
        last = (default.get("reports") or [{}])[-1]
        return (
            f"the default configuration (trial {default['trial']}): pruned at "
            f"{last.get(TIME_ATTR, 0)} env steps (running P {last.get(METRIC, float('nan')):.3f})"
        )
    return f"the default configuration (trial {default['trial']}): failed"


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return "[" + ", ".join(_short(v) for v in value) + "]"
    return str(value)


def _tune_refs(env: str, teacher_kind: str, episodes: int, cache: Path) -> dict[str, Any]:
    """Random and teacher returns on the TUNE_SEED episodes, cached."""
    from sail_sb3.evaluation import evaluate, random_return
    from sail_sb3.teachers import load_teacher

    path = cache / f"{canonical_env_name(env)}-{teacher_kind}-tune-refs-{episodes}.json"
    if not path.exists():
        teacher = load_teacher(env, kind=teacher_kind)  # type: ignore[arg-type]
        rand = random_return(env, n_episodes=episodes, seed=TUNE_SEED)
        teach = evaluate(teacher, env, n_episodes=episodes, seed=TUNE_SEED)
        seeds = sorted(set(_eval_seeds(rand)) | set(_eval_seeds(teach)))
        cache.mkdir(parents=True, exist_ok=True)
        path.write_text(
            json.dumps(
                {
                    "random": rand.mean_return,
                    "teacher": teach.mean_return,
                    "seeds": [seeds[0], seeds[-1]],
                }
            )
        )
    refs: dict[str, Any] = json.loads(path.read_text())
    return refs


def _stack_versions() -> str:
    from importlib import metadata

    info = versions()
    for dist in ("optuna", "ray"):
        try:
            info[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    keys = (
        "sail-sb3",
        "gymnasium",
        "stable-baselines3",
        "torch",
        "numpy",
        "imitation",
        "optuna",
        "ray",
    )
    parts = [f"{k} {info[k]}" for k in keys if k in info]
    return ", ".join(parts) + f"; python {info['python']}"


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m benchmarks.tune``."""
    from benchmarks.run import PROFILES

    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.tune",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--algo", required=True, choices=sorted(SEARCH_SPACES), help="algorithm to tune"
    )
    parser.add_argument(
        "--env", required=True, help="environment id, e.g. LunarLander or CartPole-v1"
    )
    parser.add_argument("--trials", type=int, default=20, help="number of trials (default 20)")
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local (default): Optuna in this process, one trial at a time; ray: Ray Tune "
        "(needs the ray extra), --workers trials at a time",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="Ray cluster to join (auto or HOST:PORT; --backend ray); default: start Ray here",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="CPUs of the local Ray instance = trials at a time (--backend ray without "
        "--address; default: all cores)",
    )
    parser.add_argument(
        "--profile",
        default="paper",
        choices=sorted(PROFILES),
        help="benchmark profile whose constructor arguments and budget the trials start from "
        "(default paper)",
    )
    parser.add_argument(
        "--timesteps",
        type=int,
        default=None,
        help="env steps per model (default: the profile's budget of the algorithm on the env)",
    )
    parser.add_argument(
        "--seeds",
        type=int,
        default=None,
        help="models per trial, training seeds 0..K-1; score = their mean P "
        "(default: the profile's number of seeds)",
    )
    parser.add_argument(
        "--demos",
        type=int,
        default=None,
        help="teacher trajectories (seeds 0..n-1; default: the profile's first count for "
        "the baselines, 25 in the paper profile)",
    )
    parser.add_argument(
        "--teacher",
        default="auto",
        choices=["auto", "trained", "scripted"],
        help="teacher of the demonstrations; auto: the committed trained one where there is "
        "one, else the scripted one",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=10,
        help=f"evaluation episodes per evaluation, seeded from TUNE_SEED={TUNE_SEED} (default 10)",
    )
    parser.add_argument(
        "--report-every",
        type=int,
        default=None,
        help="env steps between intermediate evaluations for early stopping "
        "(default: the profile's learning-curve interval)",
    )
    parser.add_argument(
        "--reduction-factor",
        type=int,
        default=3,
        help="successive halving's reduction factor (ASHA / Optuna's pruner; default 3)",
    )
    parser.add_argument(
        "--kwargs",
        default="{}",
        help="JSON constructor arguments fixed for every trial, on top of the profile's; a "
        "searched argument given here is no longer searched",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the sampler (TPE / OptunaSearch)"
    )
    parser.add_argument(
        "--enqueue-default",
        action="store_true",
        help="run the configuration the benchmark uses without a search (the profile's "
        "arguments, else the constructors' defaults) as the first trial, so the search's "
        "best is compared with it under the same protocol",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="YAML file of the best configuration (default benchmarks/hyperparams/<algo>.yml; "
        "the entry of the env is replaced, others kept)",
    )
    parser.add_argument(
        "--jsonl",
        type=Path,
        default=None,
        help="JSONL file the trials are appended to "
        "(default benchmarks/results/tune-<algo>-<env>.jsonl)",
    )
    parser.add_argument(
        "--cache",
        type=Path,
        default=RESULTS_DIR / "data",
        help="cache of demonstrations and references (default benchmarks/results/data, "
        "shared with benchmarks.run)",
    )
    parser.add_argument(
        "--storage",
        type=Path,
        default=RESULTS_DIR / "data" / "ray",
        help="Ray Tune's storage_path (--backend ray; default benchmarks/results/data/ray)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run a search; returns the exit code (1 if no trial completed)."""
    from benchmarks.run import PROFILES
    from sail_sb3.teachers import auto_teacher_kind

    parser = build_parser()
    args = parser.parse_args(argv)
    profile = PROFILES[args.profile]
    for option in ("trials", "workers", "timesteps", "seeds", "demos", "episodes"):
        value = getattr(args, option)
        if value is not None and value < 1:
            parser.error(f"--{option} must be at least 1, got {value}")
    if args.backend == "local" and args.address:
        parser.error("--address needs --backend ray")
    if args.backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            parser.error("--backend ray needs Ray: pip install 'sail-sb3[ray]'")
    try:
        fixed_kwargs = json.loads(args.kwargs)
    except json.JSONDecodeError as exc:
        parser.error(f"--kwargs is not valid JSON: {exc}")
    if not isinstance(fixed_kwargs, dict):
        parser.error("--kwargs must be a JSON object")
    space = search_space(args.algo)
    fixed = set(fixed_kwargs) & set(space)
    if fixed == set(space):
        parser.error("--kwargs fixes every searched argument: nothing left to search")

    base_kwargs = {**profile.kwargs_for(args.algo, args.env), **fixed_kwargs}
    try:
        first = default_point(args.algo, base_kwargs, fixed) if args.enqueue_default else None
    except ValueError as exc:
        parser.error(f"--enqueue-default: {exc}")

    timesteps = args.timesteps or default_timesteps(profile, args.algo, args.env)
    report_every = args.report_every or profile.curve_freq or timesteps
    seeds = args.seeds or profile.seeds
    n_demos = args.demos or profile.baseline_demos[0]
    teacher = auto_teacher_kind(args.env) if args.teacher == "auto" else args.teacher
    # harness.prepare also measures its references on EVAL_SEED episodes (for benchmarks.run);
    # the search uses only its demonstrations and measures its own references below.
    prepared = prepare(args.env, n_demos, teacher, args.episodes, args.cache)
    refs = _tune_refs(args.env, teacher, args.episodes, args.cache)
    setup = TrialSetup(
        algo=args.algo,
        env=args.env,
        teacher=teacher,
        n_demos=n_demos,
        timesteps=timesteps,
        seeds=seeds,
        episodes=args.episodes,
        report_every=report_every,
        base_kwargs=base_kwargs,
        demos_npz=Path(prepared["demos"]).read_bytes(),
        random_return=float(refs["random"]),
        teacher_return=float(refs["teacher"]),
    )
    name = canonical_env_name(args.env)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    study = f"tune-{args.algo}-{name}-{stamp.replace(':', '')}"
    print(
        f"{study}: {args.trials} trials ({args.backend}), {seeds} seed(s) x {timesteps} env "
        f"steps, scored on {args.episodes} episodes from TUNE_SEED={TUNE_SEED}; searching "
        f"{sorted(set(space) - fixed)}",
        flush=True,
    )
    start = time.perf_counter()
    if args.backend == "local":
        records = run_local(
            setup,
            trials=args.trials,
            seed=args.seed,
            fixed=fixed,
            reduction_factor=args.reduction_factor,
            start=first,
        )
    else:
        records = run_ray(
            setup,
            trials=args.trials,
            seed=args.seed,
            fixed=fixed,
            reduction_factor=args.reduction_factor,
            address=args.address,
            workers=args.workers,
            storage=args.storage,
            name=study,
            start=first,
        )
    wall = time.perf_counter() - start

    command = "python -m benchmarks.tune " + shlex.join(sys.argv[1:] if argv is None else argv)
    jsonl = args.jsonl or RESULTS_DIR / f"tune-{args.algo}-{name}.jsonl"
    jsonl.parent.mkdir(parents=True, exist_ok=True)
    common = {
        "study": study,
        "command": command,
        "backend": args.backend,
        "algo": args.algo,
        "env": args.env,
        "profile": args.profile,
        "teacher": teacher,
        "n_demos": n_demos,
        "timesteps": timesteps,
        "seeds": list(range(seeds)),
        "episodes": args.episodes,
        "tune_seed": TUNE_SEED,
        "eval_seed": EVAL_SEED,
        "random_return": setup.random_return,
        "teacher_return": setup.teacher_return,
        "reference_seeds": refs.get("seeds"),
        "versions": versions(),
    }
    with jsonl.open("a") as f:
        for record in records:
            f.write(json.dumps({**common, **record}) + "\n")

    complete = [r for r in records if r["state"] == "complete"]
    counts = {s: sum(r["state"] == s for r in records) for s in ("complete", "pruned", "failed")}
    summary = ", ".join(f"{n} {s}" for s, n in counts.items())
    if not complete:
        print(f"no trial completed ({summary}); nothing written but {jsonl}", file=sys.stderr)
        return 1
    best = max(complete, key=lambda r: r["score"])
    default_line = _default_line(records) if first is not None else None
    entry = {"n_timesteps": timesteps, **best["kwargs"]}
    out = args.out or HYPERPARAMS_DIR / f"{args.algo}.yml"
    last_seed = TUNE_SEED + args.episodes - 1
    comment = "\n".join(
        [
            f"{command}",
            f"{len(records)} trials ({summary}; {args.backend} backend, {wall / 60:.1f} min); "
            f"best: trial {best['trial']}",
            f"best score: mean P {best['score']:.3f} over training seeds 0..{seeds - 1} "
            f"(P per seed {_short(best['p_per_seed'])}), each on episodes "
            f"{TUNE_SEED}..{last_seed} (TUNE_SEED; never the held-out EVAL_SEED ones)",
            *([default_line] if default_line else []),
            f"profile {args.profile}, {n_demos} {teacher} teacher trajectories, {stamp}",
            _stack_versions(),
        ]
    )
    header = (
        f"Hyper-parameters of {args.algo}, rl-zoo3 style: env -> constructor arguments + "
        "n_timesteps.\nWritten by benchmarks/tune.py; read with "
        "sail_sb3.common.hyperparams.load_hyperparams or sail-sb3 train --hyperparams FILE."
    )
    save_hyperparams(out, args.env, entry, comment=comment, header=header)
    print(
        f"best: trial {best['trial']}, mean P {best['score']:.3f} on training seeds "
        f"({summary}) -> {out}; trials in {jsonl}",
        flush=True,
    )
    if default_line:
        print(default_line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
