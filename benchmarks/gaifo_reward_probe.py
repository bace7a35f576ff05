"""Why does GAIfO end below random on goal-reaching tasks? Its reward's sign, against controls.

``imitation``'s GAIL (and :class:`sail_sb3.gaifo.GAIfO`, which is it with a state-only
discriminator) rewards the generator with ``-log(1 - D(s, s'))`` (``D``: the probability that
a transition is the teacher's), a positive number on every step: each extra step pays, so on a
task whose episode ends when the goal is reached (MovingDot, MiniGrid) the generator can gain
by never reaching it. On the ``images`` profile GAIfO's held-out episodes all run out of time
on MovingDot (P -0.98 on 5 of 5 seeds, at 30k and 150k env steps). This probe trains the
profile's GAIfO cell (the same generator, discriminator, demonstrations and budget) with the
generator's reward replaced, per run, by one function of the discriminator's logit ``L`` or by
a constant. The first two are :class:`~sail_sb3.gaifo.GAIfO`'s ``reward=`` options (the run is
built with it); the others replace the reward imitation's wrapper returns:

* ``gail``: ``-log(1 - D) = softplus(L) > 0`` (imitation's, what the profile runs);
* ``log-d``: ``log D = -softplus(-L) < 0`` (every step costs; the teacher-like ones least);
* ``logit``: ``L = log D - log(1 - D)`` (AIRL's form, either sign);
* ``plus-one``: ``+1`` on every step, no discriminator (a pure survival bonus);
* ``minus-one``: ``-1`` on every step, no discriminator (MovingDot's own reward: PPO on the
  task's reward, an upper reference, not imitation).

If ``gail`` behaves as ``plus-one``, the collapse is the sign of the reward, not the
discriminator or the pixels. Each run is evaluated like a benchmark cell (100 held-out
episodes at ``EVAL_SEED``, P against the profile's random and teacher returns), with the share
of those episodes that reach the goal (end before the time limit).

    python -m benchmarks.gaifo_reward_probe --env MovingDot-v0 --seeds 0 \\
        --rewards gail,plus-one,log-d,logit,minus-one

Records (one per env, reward and seed) go to ``benchmarks/results/gaifo_reward_probe.jsonl``
(resumable), the summary to ``gaifo_reward_probe.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import RESULTS_DIR, _make_algo, load_records, prepare
from benchmarks.probes import run_missing, write_summary
from benchmarks.run import PROFILES, build_cells
from sail_sb3.common.compat import resolve_env_id, versions
from sail_sb3.demos import load_demonstrations
from sail_sb3.evaluation import evaluate, performance
from sail_sb3.gaifo.rewards import REWARDS as GAIFO_REWARDS

OUT = RESULTS_DIR / "gaifo_reward_probe.jsonl"


#: The rewards of :class:`~sail_sb3.gaifo.GAIfO`'s ``reward=`` option, run as the option.
OPTIONS: tuple[str, ...] = GAIFO_REWARDS

#: The controls: reward name -> the generator's reward as a function of the discriminator's
#: logit, or a constant (a float: the logit is not read).
CONTROLS: dict[str, Callable[[np.ndarray], np.ndarray] | float] = {
    "logit": lambda logit: logit,
    "plus-one": 1.0,
    "minus-one": -1.0,
}

#: Every reward name, in the summary's order.
REWARDS: tuple[str, ...] = (*OPTIONS, *CONTROLS)


def make_model(cell: Any, demos: Any, prepared: dict[str, Any], reward: str) -> Any:
    """The cell's GAIfO, its generator rewarded by ``reward`` (one of :data:`REWARDS`): an
    option of the constructor, or a control set by :func:`set_reward`."""
    if reward in OPTIONS:
        cell = dataclasses.replace(cell, kwargs=(*cell.kwargs, ("reward", reward)))
    model = _make_algo(cell, demos, prepared)
    if reward in CONTROLS:
        set_reward(model, reward)
    return model


def set_reward(model: Any, name: str) -> None:
    """Replace the reward the generator's env returns by ``CONTROLS[name]``; the discriminator
    trains as before (on the generator's transitions and the teacher's)."""
    form = CONTROLS[name]
    if isinstance(form, float):
        value = form

        def reward_fn(obs: Any, acts: Any, next_obs: Any, dones: Any) -> np.ndarray:
            return np.full(len(obs), value, dtype=np.float32)

    else:
        transform = form

        def reward_fn(obs: Any, acts: Any, next_obs: Any, dones: Any) -> np.ndarray:
            logit = model.reward_net.predict_processed(obs, acts, next_obs, dones)
            return transform(np.asarray(logit, dtype=np.float64)).astype(np.float32)

    model.trainer.venv_wrapped.reward_fn = reward_fn  # imitation's RewardVecEnvWrapper


def _cell(profile_name: str, env: str, seed: int, budget: str) -> Any:
    profile = PROFILES[profile_name]
    cells = build_cells(
        profile, algos=["gaifo"], envs=[env], seeds=seed + 1, demos=None, teacher="auto"
    )
    for cell in cells:
        if cell.seed == seed and cell.variant == budget:
            return cell
    names = sorted({c.variant for c in cells})
    raise SystemExit(f"the {profile_name} profile has no GAIfO {budget!r} cell on {env}: {names}")


def _key(profile: str, env: str, reward: str, seed: int) -> str:
    """A record's key: ``env|reward|seed``, the env prefixed by a profile other than images."""
    return f"{env if profile == 'images' else f'{profile}:{env}'}|{reward}|{seed}"


def _time_limit(env: str) -> int:
    """The env's episode step limit (gymnasium's ``TimeLimit`` or MiniGrid's ``max_steps``)."""
    import gymnasium as gym

    made = gym.make(resolve_env_id(env))
    try:
        limit = made.spec.max_episode_steps if made.spec is not None else None
        limit = limit or getattr(made.unwrapped, "max_steps", None)
    finally:
        made.close()
    if not limit:
        raise SystemExit(f"{env} has no step limit: 'reaching the goal' is not defined")
    return int(limit)


def probe(
    env: str, seed: int, reward: str, budget: str, cache: Path, profile: str = "images"
) -> dict[str, Any]:
    """Train ``profile``'s GAIfO cell with ``reward``; its record."""
    import torch

    torch.set_num_threads(1)
    cell = _cell(profile, env, seed, budget)
    prepared = prepare(env, cell.n_demos, cell.teacher, cell.eval_episodes, cache)
    model = make_model(cell, load_demonstrations(prepared["demos"]), prepared, reward)
    start = time.perf_counter()
    model.learn(cell.timesteps)
    train_wall = time.perf_counter() - start
    res = evaluate(model, env, n_episodes=cell.eval_episodes)
    limit = _time_limit(env)
    return {
        "key": _key(profile, env, reward, seed),
        "env": env,
        "reward": reward,
        "seed": seed,
        "profile": profile,
        "budget": budget,
        "timesteps": cell.timesteps,
        "n_demos": cell.n_demos,
        "kwargs": dict(cell.kwargs),
        "aer": res.mean_return,
        "p": performance(res.mean_return, prepared["random"], prepared["teacher"]),
        "random_return": prepared["random"],
        "teacher_return": prepared["teacher"],
        "reached_goal": float(np.mean(np.asarray(res.lengths) < limit)),
        "mean_length": float(np.mean(res.lengths)),
        "time_limit": limit,
        "discriminator_accuracy": model.last_train_stats.get("discriminator_accuracy"),
        "env_steps": int(model.num_timesteps),
        "train_wall_s": round(train_wall, 2),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "versions": versions(),
    }


def table(records: list[dict[str, Any]]) -> list[str]:
    rows = [
        "| env | generator's reward | seeds | P (per seed) | held-out episodes reaching the "
        "goal | mean length (limit) | D accuracy at the end | train s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    order = {name: i for i, name in enumerate(REWARDS)}
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in records:
        profile = r.get("profile", "images")
        env = r["env"] if profile == "images" else f"{r['env']} ({profile} profile)"
        groups.setdefault((env, r["reward"]), []).append(r)
    for (env, reward), runs in sorted(groups.items(), key=lambda kv: (kv[0][0], order[kv[0][1]])):
        runs.sort(key=lambda r: r["seed"])
        acc = [r["discriminator_accuracy"] for r in runs if r["discriminator_accuracy"] is not None]
        rows.append(
            f"| {env} | `{reward}` | {len(runs)} | "
            + ", ".join(f"{r['p']:.3f}" for r in runs)
            + " | "
            + ", ".join(f"{r['reached_goal']:.2f}" for r in runs)
            + f" | {np.mean([r['mean_length'] for r in runs]):.1f} ({runs[0]['time_limit']}) | "
            + (", ".join(f"{a:.2f}" for a in acc) if acc else "-")
            + " | "
            + ", ".join(f"{r['train_wall_s']:.0f}" for r in runs)
            + " |"
        )
    return rows + ["", *paired_table(groups)]


def paired_table(groups: dict[tuple[str, str], list[dict[str, Any]]]) -> list[str]:
    """Each reward against ``gail`` on the seeds both ran (at least 2): the mean paired
    difference of P with its 95% bootstrap CI (``benchmarks.stats``, rliable)."""
    from benchmarks.stats import summarize

    rows = [
        "| env | reward against `gail` | seeds | mean P difference [95% CI] |",
        "|---|---|---|---|",
    ]
    for (env, reward), runs in sorted(groups.items()):
        base = {r["seed"]: r["p"] for r in groups.get((env, "gail"), [])}
        seeds = sorted(set(base) & {r["seed"] for r in runs})
        if reward == "gail" or len(seeds) < 2:
            continue
        p = {r["seed"]: r["p"] for r in runs}
        s = summarize([p[k] - base[k] for k in seeds])
        rows.append(
            f"| {env} | `{reward}` | {len(seeds)} | "
            f"{s.mean:+.3f} [{s.mean_ci[0]:+.3f}, {s.mean_ci[1]:+.3f}] |"
        )
    return rows if len(rows) > 2 else []


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", default="MovingDot-v0", help="an env of --profile")
    parser.add_argument("--profile", default="images", help="whose GAIfO cell (benchmarks.run)")
    parser.add_argument("--seeds", default="0", help="comma-separated seeds")
    parser.add_argument("--rewards", default=",".join(REWARDS), help="comma-separated names")
    parser.add_argument(
        "--budget",
        default="equal-budget",
        help="the profile's GAIfO cell: equal-budget, or its adversarial label (5x-budget)",
    )
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--cache", type=Path, default=RESULTS_DIR / "data")
    args = parser.parse_args(argv)
    rewards = [r.strip() for r in args.rewards.split(",")]
    unknown = [r for r in rewards if r not in REWARDS]
    if unknown:
        parser.error(f"unknown --rewards {unknown}; known: {', '.join(REWARDS)}")
    seeds = [int(s) for s in args.seeds.split(",")]
    jobs = {
        _key(args.profile, args.env, reward, seed): (
            lambda reward=reward, seed=seed: [
                probe(args.env, seed, reward, args.budget, args.cache, args.profile)
            ]
        )
        for seed in seeds
        for reward in rewards
    }
    run_missing(args.out, jobs)
    write_summary(
        args.out,
        table(load_records(args.out)),
        argv,
        "gaifo_reward_probe",
        "a profile's GAIfO cell (its generator, discriminator, teacher trajectories and "
        "budget; the images profile unless a record names another) with the generator's "
        "reward replaced; P and the share of 100 held-out "
        "episodes (EVAL_SEED) that reach the goal before the time limit.",
    )


if __name__ == "__main__":
    main()
