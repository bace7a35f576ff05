"""Where SAIL's loop loses a continuous task: its labels, or the policy that clones them?

SAIL (the ``continuous`` profile's arguments for the env, plus ``--set``) trains on a
continuous environment whose teacher's true actions are known (the prepared demonstrations'
``-full.npz``; SAIL itself never reads them). After every iteration's behavioural cloning
(Algorithm 1, line 9) the probe records, in M's ``[-1, 1]`` units on the teacher's state pairs:

* M's labels against the true actions: correlation, mean error (a constant offset) and RMSE;
* pi's mean action against the true actions, the same three;
* every ``--every`` iterations, P of the loop's pi on ``--episodes`` held-out episodes
  (``CURVE_SEED``, deterministic), and with ``--fresh`` P of a *fresh* pi (``LfOPolicy``
  2 x 64, ``ortho_init=True``, standardised on the teacher's states) cloned on the same
  labels by ``benchmarks.bc_loss.fit_policy`` (3000 minibatches, MSE), the protocol of
  ``benchmarks.idm_labels``.

If the fresh pi succeeds where the loop's fails, the labels were good enough and the loop's
policy update is what loses them.

    python -m benchmarks.loop_probe --env InvertedPendulum --seeds 3,5 --fresh

Records (one per run, with the per-iteration rows) go to ``benchmarks/results/loop_probe.jsonl``
(resumable by ``env|variant|seed``); the summary to ``loop_probe.md``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import CURVE_SEED, RESULTS_DIR, load_records, prepare
from benchmarks.probes import probe_parser, run_seeds, train_probed, write_summary
from sail_sb3.common.compat import versions


def _agreement(pred: Any, true: Any, prefix: str) -> dict[str, float]:
    err = pred - true
    return {
        f"{prefix}_corr": float(np.corrcoef(pred, true)[0, 1]),
        f"{prefix}_bias": float(err.mean()),
        f"{prefix}_rmse": float(np.sqrt((err**2).mean())),
    }


def probe(
    env_id: str,
    seed: int,
    variant: str,
    extra: dict[str, Any],
    *,
    timesteps: int,
    every: int,
    episodes: int,
    fresh: bool,
    cache: Path,
    ref_episodes: int = 100,
) -> dict[str, Any]:
    """One SAIL run with its per-iteration rows; returns the run's record."""
    import gymnasium as gym
    import torch as th

    from benchmarks.bc_loss import fit_policy
    from benchmarks.run import PROFILES
    from sail_sb3 import SAIL
    from sail_sb3.common.compat import resolve_env_id
    from sail_sb3.common.hyperparams import parse_hyperparams
    from sail_sb3.common.policies import LfOPolicy
    from sail_sb3.evaluation import evaluate, performance

    th.set_num_threads(1)
    space = gym.make(resolve_env_id(env_id)).action_space
    if not isinstance(space, gym.spaces.Box):
        raise SystemExit(f"{env_id} has {space} actions: this probes a Box env's labels")
    kwargs = parse_hyperparams({**PROFILES["continuous"].kwargs_for("sail", env_id), **extra})
    prep = prepare(env_id, 4, "scripted", ref_episodes, cache)
    rand, teach = prep["random"], prep["teacher"]
    true_env = np.load(prep["full"])["acts"]
    rows: list[dict[str, Any]] = []

    def p_of(model: Any) -> float:
        res = evaluate(model, env_id, n_episodes=episodes, seed=CURVE_SEED)
        return performance(res.mean_return, rand, teach)

    class Probed(SAIL):
        def _behavioural_cloning(self, labels: th.Tensor) -> dict[str, float]:
            out = super()._behavioural_cloning(labels)
            obs, _ = self._teacher
            true = self.idm_head.to_internal(true_env, self.device)
            with th.no_grad():
                mean = self.action_head.mode(self.policy.action_params(obs))
            row: dict[str, Any] = {"iteration": self._iteration, "timesteps": self.num_timesteps}
            row.update(_agreement(labels.numpy().ravel(), true.numpy().ravel(), "label"))
            row.update(_agreement(mean.numpy().ravel(), true.numpy().ravel(), "pi"))
            if self._iteration % every == 0:
                row["p"] = p_of(self)
                if fresh:
                    th.manual_seed(seed)
                    pi = LfOPolicy(
                        self.observation_space,
                        self.action_space,
                        net_arch=(64, 64),
                        ortho_init=True,
                    )
                    pi.fit_input_normalizer(obs)
                    fit_policy(pi, obs, labels, loss="mse", seed=seed)
                    row["p_fresh"] = p_of(pi)
            rows.append(row)
            print(json.dumps(row), flush=True)
            return out

    model = train_probed(
        Probed,
        env_id,
        prep["demos"],
        seed=seed,
        timesteps=timesteps,
        kwargs=kwargs,
        n_true=len(true_env),
    )
    final = evaluate(model, env_id, n_episodes=100)
    return {
        "key": f"{env_id}|{variant}|{seed}",
        "env": env_id,
        "variant": variant,
        "seed": seed,
        "kwargs": dict(extra),
        "timesteps": timesteps,
        "final_p": performance(final.mean_return, rand, teach),
        "rows": rows,
        "versions": versions(),
    }


def _table(records: list[dict[str, Any]]) -> list[str]:
    lines = [
        "| env | variant | seed | final P (100 ep.) | checkpoints | loop's pi P >= 0.95 "
        "| fresh pi P >= 0.95 | label corr (median) | abs label bias (median) "
        "| pi corr (median) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(records, key=lambda r: (r["env"], r["variant"], r["seed"])):
        rows = r["rows"][3:] or r["rows"]  # past the first iterations, where M has seen little
        checks = [x for x in r["rows"] if "p" in x]
        fresh = [x for x in checks if "p_fresh" in x]
        fresh_ok = f"{sum(x['p_fresh'] >= 0.95 for x in fresh)} / {len(fresh)}" if fresh else "-"
        lines.append(
            f"| {r['env']} | {r['variant']} | {r['seed']} | {r['final_p']:.3f} | {len(checks)} "
            f"| {sum(x['p'] >= 0.95 for x in checks)} / {len(checks)} | {fresh_ok} "
            f"| {np.median([x['label_corr'] for x in rows]):.3f} "
            f"| {np.median([abs(x['label_bias']) for x in rows]):.5f} "
            f"| {np.median([x['pi_corr'] for x in rows]):.3f} |"
        )
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = probe_parser(__doc__, seeds="3,5", out=RESULTS_DIR / "loop_probe.jsonl")
    parser.add_argument("--every", type=int, default=3, help="iterations between P checks")
    parser.add_argument("--episodes", type=int, default=5, help="held-out episodes per check")
    parser.add_argument("--fresh", action="store_true", help="also clone a fresh pi")
    args = parser.parse_args(argv)
    run_seeds(
        args,
        probe,
        timesteps=args.timesteps,
        every=args.every,
        episodes=args.episodes,
        fresh=args.fresh,
        cache=args.cache,
        ref_episodes=args.ref_episodes,
    )
    write_summary(
        args.out,
        _table(load_records(args.out)),
        argv,
        "loop_probe",
        "SAIL with the `continuous` profile's arguments for the env plus the variant's, the "
        "labels and pi's mean compared with the teacher's true actions on its state pairs "
        "after each iteration's cloning (from the 4th iteration on), P of the loop's pi (and, "
        f"with `--fresh`, of a fresh pi cloned on the same labels) on {args.episodes} held-out "
        f"episodes every {args.every} iterations; the per-iteration rows are in the records.",
    )


if __name__ == "__main__":
    main()
