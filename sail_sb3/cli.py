"""The ``sail-sb3`` command line: teachers, demonstrations, training and evaluation.

```text
sail-sb3 teacher  --env ENV [--kind auto|trained|scripted] [--train] [--cache-dir DIR]
                  [--episodes 100] [--seed S] [--timesteps N]
sail-sb3 collect  --env ENV --n N --out PATH [--kind ...] [--format auto|npz|imitation]
                  [--seed 0] [--cache-dir DIR] [--video [--fps 30]]
sail-sb3 train    --env ENV --demos PATH --timesteps N --out MODEL [--algo sail|bco|iupe]
                  [--policy auto|MlpPolicy|CnnPolicy] [--seed 0] [--n-envs 1] [--kwargs JSON]
                  [--hyperparams FILE.yml] [--verbose 0]
sail-sb3 evaluate --env ENV (--model PATH.zip [--algo NAME] | --teacher) [--kind ...]
                  [--cache-dir DIR] [--episodes 100] [--json OUT]
sail-sb3 --version
```

User errors (a missing file, an unknown environment, a bad value) print one line to stderr and
exit with code 2, without a traceback. Heavy modules (torch, the teachers, SB3) are imported
inside the commands, so ``--help`` is fast.

New commands are added in :func:`register_commands`.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

from sail_sb3.common.compat import resolve_env_id

__all__ = ["CLIError", "build_parser", "known_algorithms", "main", "register_commands"]

PROG = "sail-sb3"


class CLIError(Exception):
    """A user error detected by the command line itself (bad option combination, etc.)."""


#: Exceptions reported as user errors (one line on stderr, exit code 2).
USER_ERRORS: tuple[type[Exception], ...] = (
    CLIError,
    FileNotFoundError,
    FileExistsError,  # e.g. collect --video into a directory that already holds videos
    ValueError,  # includes sail_sb3.demos.DemonstrationError
    ImportError,
    gym.error.Error,
)


class _HelpFormatter(argparse.HelpFormatter):
    """Shows an option's default where it has a meaningful one (not None / False)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if (
            "%(default)" in text
            or action.required
            or action.default is None
            or action.default is False
            or action.default is argparse.SUPPRESS
        ):
            return text
        return text + " (default: %(default)s)"


# --------------------------------------------------------------------------------------------
# Shared helpers
# --------------------------------------------------------------------------------------------


def _check_env(env_id: str) -> str:
    """The registered id of ``env_id`` (see :func:`resolve_env_id`), or a :class:`CLIError`."""
    resolved = resolve_env_id(env_id)
    if resolved not in gym.envs.registry:
        raise CLIError(f"unknown environment {env_id!r} (not registered with gymnasium)")
    return resolved


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return value


def _env_parent() -> argparse.ArgumentParser:
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument(
        "--env",
        required=True,
        metavar="ENV",
        help="gymnasium environment id, e.g. CartPole-v1; 'LunarLander' picks the version the "
        "installed gymnasium registers",
    )
    return parent


def _teacher_parent() -> argparse.ArgumentParser:
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument(
        "--kind",
        choices=("auto", "trained", "scripted"),
        default="auto",
        help="teacher kind: 'trained' loads the SB3 zip from the cache directory (then the "
        "teachers shipped with the package), 'scripted' uses the hand-written controller, "
        "'auto' the trained one if found, else the scripted one",
    )
    parent.add_argument(
        "--cache-dir",
        type=Path,
        default=None,
        metavar="DIR",
        help="directory of trained teachers (default: $SAIL_SB3_TEACHER_DIR, else "
        "~/.cache/sail_sb3/teachers)",
    )
    return parent


def _load_teacher(env_id: str, kind: str, cache_dir: Path | None) -> Any:
    from sail_sb3.teachers import load_teacher

    return load_teacher(env_id, kind=kind, cache_dir=cache_dir)  # type: ignore[arg-type]


def _describe_teacher(teacher: Any, env_id: str, cache_dir: Path | None) -> str:
    """Where a loaded teacher came from: ``scripted (...)`` or the zip path."""
    from sail_sb3.envs.pixels import StateTeacher
    from sail_sb3.teachers import (
        ObsNormalizedTeacher,
        ScriptedTeacher,
        committed_teacher_dir,
        obs_normalization_path,
        teacher_path,
    )

    if isinstance(teacher, StateTeacher):
        return f"privileged state teacher ({teacher.name})"
    if isinstance(teacher, ScriptedTeacher):
        return f"scripted ({teacher.name})"
    candidates = [teacher_path(env_id, cache_dir)]
    committed = committed_teacher_dir()
    if committed is not None:
        candidates.append(committed / candidates[0].name)
    for candidate in candidates:
        if candidate.is_file():
            stats = obs_normalization_path(candidate)
            if isinstance(teacher, ObsNormalizedTeacher) and stats.is_file():
                return f"{candidate} (observations normalised with {stats.name})"
            return str(candidate)
    return type(teacher).__name__


def _format_eval(result: Any) -> str:
    return (
        f"{result.mean_return:.2f} ± {result.std_return:.2f} over {result.n_episodes} episodes "
        f"(seeds {result.seed}..{result.seed + result.n_episodes - 1})"
    )


def _write_json(path: Path, payload: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=2, sort_keys=True) + "\n", encoding="utf-8")


# --------------------------------------------------------------------------------------------
# teacher
# --------------------------------------------------------------------------------------------


def _add_teacher(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "teacher",
        parents=[_env_parent(), _teacher_parent()],
        formatter_class=_HelpFormatter,
        help="train or load a teacher and report its AER",
        description="Train (--train) or load the teacher of ENV, evaluate it with the standard "
        "protocol (held-out seeds from sail_sb3.evaluation.EVAL_SEED) and print its AER ± std "
        "and where it came from.",
    )
    parser.add_argument(
        "--train",
        action="store_true",
        help="train the teacher with its rl-zoo3 recipe (progress bar) and save it to the cache "
        "directory, replacing any saved one; needs --kind trained or auto",
    )
    parser.add_argument(
        "--episodes",
        type=_positive_int,
        default=100,
        metavar="N",
        help="number of evaluation episodes",
    )
    parser.add_argument(
        "--seed",
        type=_non_negative_int,
        default=0,
        metavar="S",
        help="training seed (with --train); evaluation always uses the held-out seeds",
    )
    parser.add_argument(
        "--timesteps",
        type=_positive_int,
        default=None,
        metavar="N",
        help="training steps (with --train; default: the recipe's)",
    )
    parser.set_defaults(func=_cmd_teacher)


def _cmd_teacher(args: argparse.Namespace) -> int:
    from sail_sb3.evaluation import evaluate

    env_id = _check_env(args.env)
    if args.train:
        if args.kind == "scripted":
            raise CLIError("--train trains an SB3 teacher: use --kind trained or auto")
        from sail_sb3.teachers import train_teacher

        teacher = train_teacher(
            env_id,
            seed=args.seed,
            total_timesteps=args.timesteps,
            cache_dir=args.cache_dir,
            progress_bar=True,
        )
        source = _describe_teacher(teacher, env_id, args.cache_dir)
    else:
        if args.timesteps is not None:
            raise CLIError("--timesteps only applies with --train")
        teacher = _load_teacher(env_id, args.kind, args.cache_dir)
        source = _describe_teacher(teacher, env_id, args.cache_dir)
    result = evaluate(teacher, env_id, n_episodes=args.episodes)
    print(f"teacher: {env_id} ({type(teacher).__name__})")
    print(f"path: {source}")
    print(f"AER: {_format_eval(result)}")
    return 0


# --------------------------------------------------------------------------------------------
# collect
# --------------------------------------------------------------------------------------------


def _add_collect(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "collect",
        parents=[_env_parent(), _teacher_parent()],
        formatter_class=_HelpFormatter,
        help="save teacher demonstrations",
        description="Roll out N complete teacher episodes on ENV (episode i reset with seed "
        "SEED + i, below the evaluation seeds) and save them (observations, actions, rewards, "
        "terminal flags), or with --video record them as videos. Pixel envs (PixelCartPole-v1, "
        "PixelMountainCar-v0) are run by the state env's teacher acting on the hidden state "
        "(--kind auto picks the scripted one there: the trained ones act every step and lose "
        "at the pixel envs' action repeat).",
    )
    parser.add_argument(
        "--n", type=_positive_int, required=True, metavar="N", help="number of trajectories"
    )
    parser.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="PATH",
        help="output: an .npz file, or a directory in imitation's format; with --video, the "
        "directory of the videos",
    )
    parser.add_argument(
        "--format",
        choices=("auto", "npz", "imitation"),
        default="auto",
        help="'npz' (sail_sb3's file format), 'imitation' (a directory written by "
        "imitation.data.serialize.save; needs imitation), 'auto': npz if PATH ends with .npz, "
        "else imitation",
    )
    parser.add_argument(
        "--seed",
        type=_non_negative_int,
        default=0,
        metavar="S",
        help="seed of the first episode",
    )
    parser.add_argument(
        "--video",
        action="store_true",
        help="record the episodes instead as lossless videos PATH/episode_000.mp4, ... of the "
        "rendered RGB frames (reset frame + one per step; needs the video extra); load them "
        "with load_demonstrations(PATH, observation_space=..., frames=...)",
    )
    parser.add_argument(
        "--fps",
        type=_positive_int,
        default=None,
        metavar="F",
        help="frames per second of the videos (with --video; default: 30)",
    )
    parser.set_defaults(func=_cmd_collect)


def _cmd_collect(args: argparse.Namespace) -> int:
    import numpy as np

    from sail_sb3.demos import collect_trajectories, save_demonstrations

    env_id = _check_env(args.env)
    if args.video:
        return _collect_videos(args, env_id)
    if args.fps is not None:
        raise CLIError("--fps only applies with --video")
    if args.format == "imitation" or (args.format == "auto" and args.out.suffix.lower() != ".npz"):
        from sail_sb3.common.compat import imitation_available

        if not imitation_available():
            raise CLIError(
                f"--out {args.out} is saved in imitation's format, which needs the optional "
                "'imitation' package (pip install sail-sb3[imitation]); use a path ending in .npz"
            )
    teacher = _load_teacher(env_id, args.kind, args.cache_dir)
    source = _describe_teacher(teacher, env_id, args.cache_dir)
    trajectories = collect_trajectories(teacher, env_id, args.n, seed=args.seed, progress_bar=True)
    path = save_demonstrations(trajectories, args.out, format=args.format)
    returns = np.array([float(np.sum(t.rews)) for t in trajectories])
    n_transitions = sum(len(t.obs) - 1 for t in trajectories)
    print(
        f"saved {len(trajectories)} trajectories ({n_transitions} transitions, return "
        f"{returns.mean():.2f} ± {returns.std():.2f}) of teacher {source} to {path}"
    )
    return 0


def _collect_videos(args: argparse.Namespace, env_id: str) -> int:
    import numpy as np

    from sail_sb3.demos import collect_trajectories
    from sail_sb3.demos.video import video_files
    from sail_sb3.envs.pixels import find_pixel_wrapper

    if args.format != "auto":
        raise CLIError("--format does not apply with --video (PATH is a directory of videos)")
    if args.out.suffix.lower() == ".npz":
        raise CLIError(f"with --video, --out is a directory of videos, not a file: {args.out}")
    teacher = _load_teacher(env_id, args.kind, args.cache_dir)
    source = _describe_teacher(teacher, env_id, args.cache_dir)
    env = gym.make(env_id, render_mode="rgb_array")
    try:
        trajectories = collect_trajectories(
            teacher,
            env,
            args.n,
            seed=args.seed,
            progress_bar=True,
            video_dir=args.out,
            video_fps=30 if args.fps is None else args.fps,
        )
        try:
            frames = repr(find_pixel_wrapper(env).frame_processing)
        except ValueError:
            frames = "FrameProcessing(size=(H, W), grayscale=..., n_stack=...)"
    finally:
        env.close()
    returns = np.array([float(np.sum(t.rews)) for t in trajectories])
    n_transitions = sum(len(t.obs) - 1 for t in trajectories)
    names = [f.name for f in video_files(args.out)]
    print(
        f"saved {len(trajectories)} episodes ({n_transitions} transitions, return "
        f"{returns.mean():.2f} ± {returns.std():.2f}) of teacher {source} as videos "
        f"{args.out}/{names[0]} .. {names[-1]}; load with load_demonstrations({str(args.out)!r}, "
        f"observation_space=env.observation_space, frames={frames})"
    )
    return 0


# --------------------------------------------------------------------------------------------
# evaluate
# --------------------------------------------------------------------------------------------


def known_algorithms() -> dict[str, type[Any]]:
    """Algorithm classes ``evaluate --algo`` can load, by lower-case name.

    Returns:
        The classes by lower-case name: ``ppo``, ``dqn``, ``a2c``, ``sac`` and ``td3`` from
            Stable-Baselines3, ``sail``, ``bco`` and ``iupe`` from ``sail_sb3``.
    """
    from stable_baselines3 import A2C, DQN, PPO, SAC, TD3

    import sail_sb3

    algos: dict[str, type[Any]] = {"ppo": PPO, "dqn": DQN, "a2c": A2C, "sac": SAC, "td3": TD3}
    for name in ("sail", "bco", "iupe"):
        cls = getattr(sail_sb3, name.upper(), None)
        if isinstance(cls, type):
            algos[name] = cls
    return algos


def _infer_algo(path: Path) -> str | None:
    """The algorithm of a zip, told from its ``data``: the ``algorithm`` that ``sail_sb3``'s
    models record, else SB3's policy class module and parameters."""
    from sail_sb3.common.checkpoints import saved_data

    data = saved_data(path)
    if isinstance(data.get("algorithm"), str):
        return str(data["algorithm"]).lower()  # written by LfOAlgorithm.save
    module = str(data.get("policy_class", {}).get("__module__", ""))
    parts = module.split(".")
    if len(parts) < 2 or parts[0] != "stable_baselines3":
        return None  # sail_sb3's algorithms share their policy classes: --algo is needed
    if parts[1] != "common":
        return parts[1]  # e.g. stable_baselines3.dqn.policies
    # PPO and A2C share ActorCriticPolicy; of the two, only PPO has epochs.
    if "n_epochs" in data:
        return "ppo"
    return "a2c" if "n_steps" in data else None


def _model_path(text: Path) -> Path:
    for candidate in (text, text.with_name(text.name + ".zip")):
        if candidate.is_file():
            return candidate
    raise CLIError(f"model file not found: {text}")


def _add_evaluate(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "evaluate",
        parents=[_env_parent(), _teacher_parent()],
        formatter_class=_HelpFormatter,
        help="AER and P of a saved model or of the teacher",
        description="Evaluate a saved model (--model) or the teacher itself (--teacher) on ENV "
        "and print its AER and P = (AER - random) / (teacher - random), where the uniform-random "
        "policy's and the teacher's (--kind) returns are measured with the same protocol.",
    )
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument(
        "--model", type=Path, metavar="PATH.zip", help="a model saved with SB3's model.save()"
    )
    what.add_argument(
        "--teacher",
        action="store_true",
        help="evaluate the teacher (chosen by --kind) instead of a model",
    )
    parser.add_argument(
        "--algo",
        metavar="NAME",
        default=None,
        help="algorithm of --model: ppo, dqn, a2c, sac, td3, sail, bco or iupe (default: told "
        "from the zip)",
    )
    parser.add_argument(
        "--episodes",
        type=_positive_int,
        default=100,
        metavar="N",
        help="evaluation episodes for each of the model, the random policy and the teacher",
    )
    parser.add_argument(
        "--json",
        type=Path,
        default=None,
        metavar="OUT",
        help="also write the full result (returns, lengths, versions) as JSON to OUT",
    )
    parser.set_defaults(func=_cmd_evaluate)


def _load_model(path: Path, algo: str | None) -> tuple[Any, str]:
    algos = known_algorithms()
    name = (algo or _infer_algo(path) or "").lower()
    if not name:
        raise CLIError(
            f"cannot tell the algorithm of {path}: pass --algo (known: {', '.join(algos)})"
        )
    if name not in algos:
        raise CLIError(f"unknown algorithm {name!r}; known: {', '.join(algos)}")
    return algos[name].load(path, device="cpu"), name


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from sail_sb3.evaluation import PerformanceResult, evaluate, performance, random_return

    env_id = _check_env(args.env)
    if args.teacher and args.algo is not None:
        raise CLIError("--algo only applies with --model")
    model_path = _model_path(args.model) if args.model is not None else None
    teacher = _load_teacher(env_id, args.kind, args.cache_dir)
    teacher_source = _describe_teacher(teacher, env_id, args.cache_dir)
    rand = random_return(env_id, n_episodes=args.episodes)
    teach = evaluate(teacher, env_id, n_episodes=args.episodes)
    if model_path is not None:
        model, algo = _load_model(model_path, args.algo)
        evaluated = evaluate(model, env_id, n_episodes=args.episodes)
        label = f"{model_path} ({algo})"
    else:
        evaluated, algo, label = teach, None, f"teacher {teacher_source}"
    p = performance(evaluated.mean_return, rand.mean_return, teach.mean_return)
    result = PerformanceResult(model=evaluated, random=rand, teacher=teach, performance=p)
    print(f"model: {label}")
    print(f"AER: {_format_eval(evaluated)}")
    print(f"random: {_format_eval(rand)}")
    print(f"teacher: {_format_eval(teach)} [{teacher_source}]")
    print(f"P: {p:.3f}")
    if args.json is not None:
        payload = result.to_dict()
        payload.update(
            env_id=env_id,
            model_path=None if model_path is None else str(model_path),
            algo=algo,
            teacher_source=teacher_source,
        )
        _write_json(args.json, payload)
        print(f"json: {args.json}")
    return 0


# --------------------------------------------------------------------------------------------
# train
# --------------------------------------------------------------------------------------------

LFO_ALGOS = ("sail", "bco", "iupe")


def _add_train(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "train",
        parents=[_env_parent()],
        formatter_class=_HelpFormatter,
        help="train an LfO algorithm (SAIL by default) on saved demonstrations",
        description="Train SAIL (or BCO / IUPE) on ENV from the observations of saved "
        "demonstrations (any form sail_sb3.demos.load_demonstrations accepts: an .npz file or "
        "a directory in imitation's format) and save the model as an SB3 zip. With "
        "--hyperparams, the constructor arguments and budget come from an rl-zoo3-style YAML "
        "file (benchmarks/tune.py writes one per algorithm), under the command line's.",
    )
    parser.add_argument(
        "--demos",
        type=Path,
        required=True,
        metavar="PATH",
        help="demonstrations: .npz file, imitation dataset directory, or a video file / "
        "directory of videos (pixel envs: read with the env's own frame processing)",
    )
    parser.add_argument(
        "--timesteps",
        type=_positive_int,
        default=None,
        metavar="N",
        help="environment steps to train for (random phase included); required unless "
        "--hyperparams gives an n_timesteps",
    )
    parser.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="MODEL",
        help="where to save the trained model (SB3 zip)",
    )
    parser.add_argument("--algo", choices=LFO_ALGOS, default="sail", help="algorithm to train")
    parser.add_argument(
        "--policy",
        choices=("auto", "MlpPolicy", "CnnPolicy"),
        default=None,
        help="policy: auto (default, unless --hyperparams has a policy) is CnnPolicy on image "
        "observations, else MlpPolicy",
    )
    parser.add_argument(
        "--seed",
        type=_non_negative_int,
        default=0,
        metavar="S",
        help="training seed (every random source)",
    )
    parser.add_argument(
        "--n-envs",
        type=_positive_int,
        default=None,
        metavar="K",
        help="parallel environments for the rollouts (DummyVecEnv; default: 1, or the "
        "--hyperparams file's n_envs)",
    )
    parser.add_argument(
        "--kwargs",
        default="{}",
        metavar="JSON",
        help="extra constructor arguments as JSON, e.g. '{\"n_steps\": 1024}'; they win over "
        "--hyperparams",
    )
    parser.add_argument(
        "--hyperparams",
        type=Path,
        default=None,
        metavar="FILE.yml",
        help="rl-zoo3-style YAML file of hyper-parameters (as benchmarks/tune.py writes "
        "them): the entry of ENV gives constructor arguments, its n_timesteps the default "
        "--timesteps, its policy / n_envs the defaults of --policy / --n-envs; options given "
        "on the command line (and --kwargs) win",
    )
    parser.add_argument(
        "--verbose",
        type=_non_negative_int,
        default=0,
        metavar="V",
        help="SB3 verbosity: 0 silent, 1 training logs",
    )
    parser.set_defaults(func=_cmd_train)


def _file_int(path: Path, name: str, value: Any) -> int:
    """A positive integer of a --hyperparams file (YAML may give ``1e5`` as a float)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
        raise CLIError(f"--hyperparams: {name} in {path} must be a positive integer, got {value!r}")
    if value <= 0:
        raise CLIError(f"--hyperparams: {name} in {path} must be a positive integer, got {value!r}")
    return int(value)


def _cmd_train(args: argparse.Namespace) -> int:
    from stable_baselines3.common.env_util import make_vec_env

    from sail_sb3.common.compat import resolve_env_id

    env_id = _check_env(args.env)
    try:
        kwargs = json.loads(args.kwargs)
    except json.JSONDecodeError as exc:
        raise CLIError(f"--kwargs is not valid JSON: {exc}") from None
    if not isinstance(kwargs, dict):
        raise CLIError("--kwargs must be a JSON object")
    timesteps, policy, n_envs = args.timesteps, args.policy, args.n_envs
    if args.hyperparams is not None:
        from sail_sb3.common.hyperparams import load_hyperparams

        try:
            loaded = load_hyperparams(args.hyperparams, env=args.env, algo=args.algo)
        except ValueError as exc:
            raise CLIError(f"--hyperparams: {exc}") from None
        file_timesteps = loaded.pop("n_timesteps", None)
        file_policy = loaded.pop("policy", None)
        file_n_envs = loaded.pop("n_envs", None)
        if timesteps is None and file_timesteps is not None:
            timesteps = _file_int(args.hyperparams, "n_timesteps", file_timesteps)
        if policy is None and file_policy is not None:
            policy = str(file_policy)
        if n_envs is None and file_n_envs is not None:
            n_envs = _file_int(args.hyperparams, "n_envs", file_n_envs)
        kwargs = {**loaded, **kwargs}  # the command line wins
    if timesteps is None:
        raise CLIError(
            "--timesteps is required (or an n_timesteps entry in the --hyperparams file)"
        )
    if not args.demos.exists():
        raise FileNotFoundError(f"demonstrations not found: {args.demos}")
    from stable_baselines3.common.preprocessing import is_image_space

    cls = known_algorithms()[args.algo]
    env = make_vec_env(resolve_env_id(env_id), n_envs=n_envs or 1, seed=args.seed)
    policy = policy or "auto"
    if policy == "auto":
        image = is_image_space(env.observation_space, check_channels=False)
        policy = "CnnPolicy" if image else "MlpPolicy"
    try:
        model = cls(
            policy,
            env,
            demonstrations=args.demos,
            seed=args.seed,
            verbose=args.verbose,
            **kwargs,
        )
    except TypeError as exc:
        if "unexpected keyword argument" not in str(exc):
            raise
        where = "--kwargs / --hyperparams" if args.hyperparams is not None else "--kwargs"
        raise CLIError(f"{where}: {exc}") from None
    model.learn(timesteps, progress_bar=True)
    model.save(args.out)
    print(f"saved {args.algo} model trained for {model.num_timesteps} env steps to {args.out}")
    return 0


# --------------------------------------------------------------------------------------------
# Parser and entry point
# --------------------------------------------------------------------------------------------

#: Functions adding one subcommand each to the ``sail-sb3`` parser. Each calls
#: ``subparsers.add_parser(...)``, adds its options and ``set_defaults(func=...)`` with a
#: function ``(argparse.Namespace) -> int`` (the exit code).
COMMANDS: list[Callable[[Any], None]] = [_add_teacher, _add_collect, _add_evaluate, _add_train]


def register_commands(subparsers: Any) -> None:
    """Add every subcommand to ``subparsers`` (from ``ArgumentParser.add_subparsers``).

    This is the one place where commands are registered: a new command is a function like
    :func:`_add_collect` appended to :data:`COMMANDS`.

    Args:
        subparsers: the action returned by ``ArgumentParser.add_subparsers``.
    """
    for add_command in COMMANDS:
        add_command(subparsers)


def build_parser() -> argparse.ArgumentParser:
    """The ``sail-sb3`` argument parser with all subcommands.

    Returns:
        The parser.
    """
    from sail_sb3.version import __version__

    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Learning from observation for Gymnasium and Stable-Baselines3: teachers, "
        "demonstrations and evaluation.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    register_commands(subparsers)
    return parser


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``sail-sb3`` with ``argv`` (default: ``sys.argv[1:]``).

    Args:
        argv: the command-line arguments, without the program name.

    Returns:
        The exit code: 0 on success, 2 on a usage or user error (one line on stderr).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:  # --help, --version, or a usage error (argparse printed it)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    try:
        return int(args.func(args))
    except USER_ERRORS as exc:
        print(f"{PROG} {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG} {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
