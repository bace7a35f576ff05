"""Which criterion picks a good iterate? ``policy_selection``'s scores against every iterate's P.

SAIL (the ``--profile``'s arguments for the env, ``continuous`` by default, plus ``--set``)
trains once per seed.
At the end of every rollout phase the probe keeps the iterate that made it (pi's weights), the
states it visited and each state's time step in its episode. After training it measures every
iterate's P on ``--episodes`` held-out episodes (``CURVE_SEED``, deterministic) and scores the
same rollouts with each criterion of :mod:`sail_sb3.common.selection`:

* ``energy``: energy distance of the pooled states to the teacher's (``policy_selection=
  "energy"``);
* ``energy_time``: the same on ``(state, t)`` with time weighted ``sqrt(d)``, states after the
  teacher's longest trajectory left out (``policy_selection="energy_time"``);
* ``energy_time_w1``: time weighted 1 (as one more state dimension);
* with ``--mode-episodes K``: ``energy_time_mode1`` / ``energy_time_modeK``, ``energy_time``
  on 1 / K whole episodes of the iterate's *mode* (deterministic, as it is evaluated) on
  training-side seeds, instead of its sampled rollouts. Those episodes cost env steps the loop
  does not take (``mode_steps`` per row).

One training run thus shows what every criterion would have left in the model, next to the
last iterate (``policy_selection="last"``) and the best iterate P could pick (an oracle no
learner has). The iterates the criteria pick and the last one are then evaluated on 100
episodes at ``EVAL_SEED`` (the held-out seeds of every benchmark record).

    python -m benchmarks.selection_probe --env InvertedPendulum --seeds 3,9

Records (one per run, with the per-iteration rows) go to
``benchmarks/results/selection_probe.jsonl`` (resumable by ``env|variant|seed``); the summary
to ``selection_probe.md``.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import CURVE_SEED, RESULTS_DIR, load_records, prepare
from benchmarks.probes import probe_parser, run_seeds, train_probed, write_summary
from sail_sb3.common.compat import versions

#: The criteria scored: name -> PolicySelector keyword arguments (``None``: states alone).
CRITERIA: dict[str, dict[str, Any] | None] = {
    "energy": None,
    "energy_time": {},
    "energy_time_w1": {"time_weight": 1.0},
}


#: First seed of ``--mode-episodes``' episodes (iterate ``i`` of run ``seed``: ``SELECTION_SEED
#: + 1000 seed + K (i - 1) + j``): on the training side of ``EVAL_SEED``, as episodes a learner
#: ran itself would be, apart from the demonstrations' seeds (``0 .. n - 1``).
SELECTION_SEED = 900_000


def _spearman(a: np.ndarray, b: np.ndarray) -> float:
    ra, rb = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
    if ra.std() == 0 or rb.std() == 0:
        return float("nan")
    return float(np.corrcoef(ra, rb)[0, 1])


def probe(
    env_id: str,
    seed: int,
    variant: str,
    extra: dict[str, Any],
    *,
    timesteps: int,
    episodes: int,
    teacher: str,
    cache: Path,
    final_episodes: int = 100,
    ref_episodes: int = 100,
    mode_episodes: int = 0,
    profile: str = "continuous",
) -> dict[str, Any]:
    """One SAIL run, every rolled-out iterate scored and measured; returns the run's record."""
    import torch as th
    from stable_baselines3.common.callbacks import BaseCallback

    from benchmarks.run import PROFILES
    from sail_sb3 import SAIL
    from sail_sb3.common.hyperparams import parse_hyperparams
    from sail_sb3.common.selection import PolicySelector
    from sail_sb3.evaluation import evaluate, performance

    th.set_num_threads(1)
    kwargs = parse_hyperparams({**PROFILES[profile].kwargs_for("sail", env_id), **extra})
    kwargs["policy_selection"] = "energy"  # records the rollout states; scored below
    prep = prepare(env_id, 4, teacher, ref_episodes, cache)
    rand, teach = prep["random"], prep["teacher"]
    snapshots: list[dict[str, Any]] = []
    selectors: dict[str, PolicySelector] = {}

    class Snapshots(BaseCallback):
        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            model = self.model
            if not selectors:  # as the loop builds its own: teacher + the random phase
                teacher_obs = model._teacher[0].cpu().numpy()
                ref = model.idm_buffer.obs[: min(len(model.idm_buffer), 10_000)]
                for name, opts in CRITERIA.items():
                    times = None if opts is None else model._teacher_times()
                    selectors[name] = PolicySelector(
                        teacher_obs, ref, teacher_times=times, **(opts or {})
                    )
            states = np.concatenate(model._rollout_states)
            times = np.concatenate(model._rollout_times).ravel()
            snapshots.append(
                {
                    "iteration": model._iteration,
                    "timesteps": model.num_timesteps,
                    "weights": copy.deepcopy(model.policy.state_dict()),
                    "scores": {n: s.score(states, times) for n, s in selectors.items()},
                    "mean_t": float(times.mean()),
                }
            )

    class Probed(SAIL):
        def _select_policy(self) -> None:
            self.final_weights = copy.deepcopy(self.policy.state_dict())
            super()._select_policy()

    model = train_probed(
        Probed,
        env_id,
        prep["demos"],
        seed=seed,
        timesteps=timesteps,
        kwargs=kwargs,
        callback=Snapshots(),
    )

    def p_of(weights: dict[str, Any], n: int, first_seed: int) -> float:
        model.policy.load_state_dict(weights)
        res = evaluate(model, env_id, n_episodes=n, seed=first_seed)
        return performance(res.mean_return, rand, teach)

    rows = []
    for snap in snapshots:
        row = {k: snap[k] for k in ("iteration", "timesteps", "scores", "mean_t")}
        row["p"] = p_of(snap["weights"], episodes, CURVE_SEED)
        if mode_episodes:
            model.policy.load_state_dict(snap["weights"])
            first = SELECTION_SEED + 1000 * seed + mode_episodes * (snap["iteration"] - 1)
            runs = [_mode_episode(model, env_id, first + j) for j in range(mode_episodes)]
            timed = selectors["energy_time"]
            for label, part in ((1, runs[:1]), (mode_episodes, runs)):
                row["scores"][f"energy_time_mode{label}"] = timed.score(
                    np.concatenate([s for s, _ in part]), np.concatenate([t for _, t in part])
                )
            row["mode_steps"] = int(sum(len(t) for _, t in runs))
        rows.append(row)
        print(json.dumps(row), flush=True)
    p_curve = np.array([r["p"] for r in rows])
    picks: dict[str, Any] = {}
    for name in rows[0]["scores"]:
        scores = np.array([r["scores"][name] for r in rows])
        best = int(np.argmin(scores))  # a tie keeps the earlier iterate, as the selector does
        picks[name] = {
            "iteration": rows[best]["iteration"],
            "p_curve": float(p_curve[best]),
            "p": p_of(snapshots[best]["weights"], final_episodes, _eval_seed()),
            "spearman": _spearman(-scores, p_curve),
        }
    return {
        "key": f"{env_id}|{variant}|{seed}",
        "env": env_id,
        "variant": variant,
        "seed": seed,
        "profile": profile,
        "kwargs": dict(extra),
        "timesteps": timesteps,
        "episodes": episodes,
        "iterations": model._iteration,
        "final_episodes": final_episodes,
        "mode_episodes": mode_episodes,
        "last_p": p_of(model.final_weights, final_episodes, _eval_seed()),
        "oracle_p_curve": float(p_curve.max()),
        "picks": picks,
        "rows": rows,
        "versions": versions(),
    }


def _mode_episode(model: Any, env_id: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """One episode of pi's mode on a training-side seed: its states and their time steps."""
    import gymnasium as gym

    from sail_sb3.common.compat import resolve_env_id

    env = gym.make(resolve_env_id(env_id))
    obs, _ = env.reset(seed=seed)
    states, done = [], False
    while not done:
        states.append(np.asarray(obs, dtype=np.float64))
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        done = terminated or truncated
    env.close()
    return np.stack(states), np.arange(len(states))


def _eval_seed() -> int:
    from sail_sb3.evaluation import EVAL_SEED

    return EVAL_SEED


def _criteria(records: list[dict[str, Any]]) -> list[str]:
    """The criteria of :data:`CRITERIA` and those of ``--mode-episodes`` some record has."""
    names = list(CRITERIA)
    for r in records:
        names += [n for n in r["picks"] if n not in names]
    return names


def _pick_cell(record: dict[str, Any], name: str) -> str:
    pick = record["picks"].get(name)
    if pick is None:
        return "-"
    return f"{pick['iteration']}, **{pick['p']:.3f}**, {pick['spearman']:.2f}"


def _table(records: list[dict[str, Any]]) -> list[str]:
    names = _criteria(records)
    head = " | ".join(f"{n}: iteration, P, rank corr." for n in names)
    lines = [
        f"| env | variant | seed | env steps | iterates | last P | best iterate's P (curve) "
        f"| {head} |",
        "|---|---|---|---|---|---|---|" + "---|" * len(names),
    ]
    for r in sorted(records, key=lambda r: (r["env"], r["variant"], r["seed"])):
        cells = " | ".join(_pick_cell(r, n) for n in names)
        lines.append(
            f"| {r['env']} | {r['variant']} | {r['seed']} | {r['timesteps']:,} | {len(r['rows'])} "
            f"| {r['last_p']:.3f} | {r['oracle_p_curve']:.3f} | {cells} |"
        )
    lines += ["", *_comparisons(records)]
    return lines


def _comparisons(records: list[dict[str, Any]]) -> list[str]:
    """Each criterion's P against the last iterate's and pooled energy's, over the seeds."""
    from benchmarks import stats
    from benchmarks.compare_quality import _mean_ci

    rng = np.random.default_rng(0)
    lines = [
        "| env | variant | seeds | P: last | criterion | P: criterion | criterion - baseline "
        "(mean [95% CI]) | P(criterion > baseline) [95% CI] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for env in sorted({r["env"] for r in records}):
        for variant in sorted({r["variant"] for r in records if r["env"] == env}):
            group = sorted(
                (r for r in records if r["env"] == env and r["variant"] == variant),
                key=lambda r: r["seed"],
            )
            for name in _criteria(group):
                scored = [r for r in group if name in r["picks"]]
                last = np.array([r["last_p"] for r in scored])
                picked = np.array([r["picks"][name]["p"] for r in scored])
                baselines = [("last", last)]
                if name != "energy":
                    baselines.append(
                        ("energy", np.array([r["picks"]["energy"]["p"] for r in scored]))
                    )
                for label, base in baselines:
                    diff = picked - base
                    lo, hi = _mean_ci(diff, rng, 10_000)
                    imp = stats.improvement(picked, base)
                    lines.append(
                        f"| {env} | {variant} | {len(scored)} "
                        f"| {last.mean():.3f} ± {last.std():.3f} "
                        f"| {name} (vs {label}) | {picked.mean():.3f} ± {picked.std():.3f} "
                        f"| {diff.mean():+.3f} [{lo:+.3f}, {hi:+.3f}] "
                        f"| {imp.p:.2f} [{imp.ci[0]:.2f}, {imp.ci[1]:.2f}] |"
                    )
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = probe_parser(__doc__, seeds="3,9", out=RESULTS_DIR / "selection_probe.jsonl")
    parser.add_argument(
        "--profile",
        default="continuous",
        choices=("continuous", "mujoco"),
        help="the benchmark profile whose SAIL arguments for the env are used",
    )
    parser.add_argument("--teacher", default="scripted", help="teacher kind of the demos")
    parser.add_argument("--episodes", type=int, default=10, help="held-out episodes per iterate")
    parser.add_argument(
        "--final-episodes", type=int, default=100, help="held-out episodes of the picks"
    )
    parser.add_argument(
        "--mode-episodes",
        type=int,
        default=0,
        help="K > 0: also score every iterate on K episodes of its mode (training-side seeds), "
        "criteria energy_time_mode1 (the first) and energy_time_modeK (all K)",
    )
    args = parser.parse_args(argv)
    run_seeds(
        args,
        probe,
        timesteps=args.timesteps,
        episodes=args.episodes,
        teacher=args.teacher,
        cache=args.cache,
        final_episodes=args.final_episodes,
        ref_episodes=args.ref_episodes,
        mode_episodes=args.mode_episodes,
        profile=args.profile,
    )
    write_summary(
        args.out,
        _table(load_records(args.out)),
        argv,
        "selection_probe",
        "SAIL with the profile's arguments for the env (`continuous`, or the record's "
        "`profile`) plus the variant's, 4 "
        "teacher trajectories, the env steps of the table; every rolled-out iterate's P on "
        "the record's `episodes` held-out episodes (`CURVE_SEED`; 10 unless a command in "
        "`benchmarks/README.md` says otherwise), the iterate each criterion scores "
        f"lowest and the last iterate evaluated on {args.final_episodes} held-out episodes "
        "(`EVAL_SEED`, bold for the criteria); rank corr.: Spearman's correlation of minus "
        "the score with the iterates' P.",
    )


if __name__ == "__main__":
    main()
