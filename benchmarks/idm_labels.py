"""How good are M's labels of the teacher's pairs, drawn (``sample_labels=True``) or its mean?

SAIL's inverse model M alone, on one continuous environment: M (the default network and
optimiser) is fitted on the transitions of ``|A| x 5000`` uniform-random steps with SAIL's
schedule (``idm_gradient_steps=500`` per iteration), and after some iterations it labels the
teacher's state pairs (4 trajectories of the scripted teacher) twice: with a draw from its
Gaussian (``sample_labels=True``) and with its mean (``False``). Each label set is compared
with the teacher's *true* actions (correlation, slope of labels on true actions, mean absolute
error in the ``[-1, 1]`` units M works in) and cloned into pi (``LfOPolicy``, 2 x 64,
``ortho_init=True``, standardised on the teacher's states, MSE, 3000 minibatches of 128:
``benchmarks.bc_loss.fit_policy``), whose P is measured on held-out evaluation episodes
(``EVAL_SEED``).
No student data enters M here: it isolates the labels from the rest of the loop.

    python -m benchmarks.idm_labels --env InvertedPendulum --seeds 3

Records go to ``benchmarks/results/idm_labels.jsonl`` (resumable); the summary to
``benchmarks/results/idm_labels.md``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.bc_loss import fit_policy
from benchmarks.harness import RESULTS_DIR, load_records
from benchmarks.probes import run_missing, write_summary
from sail_sb3.common.compat import versions

#: Iterations (of 500 M steps) after which M labels the teacher's pairs.
CHECKPOINTS = (8, 24, 48)
LABELS = ("sample", "mean")


def _lunar_lander_engines(actions: np.ndarray) -> np.ndarray:
    """LunarLanderContinuous's engine settings for env-unit actions, as its ``step`` does it.

    Main engine: off for ``a[0] <= 0``, else power ``(clip(a[0], 0, 1) + 1) / 2`` (0.5-1.0);
    side engines: off for ``|a[1]| <= 0.5``, else ``sign(a[1]) * clip(|a[1]|, 0.5, 1)``. Actions
    inside a dead zone all make the same transition, so no inverse model can tell them apart.
    """
    a = np.clip(actions, -1.0, 1.0)
    main = np.where(a[:, 0] > 0.0, (np.clip(a[:, 0], 0.0, 1.0) + 1.0) / 2.0, 0.0)
    side = np.where(np.abs(a[:, 1]) > 0.5, np.sign(a[:, 1]) * np.abs(a[:, 1]), 0.0)
    return np.stack([main, side], axis=1)


#: Envs whose actions have dead zones: the map from actions to what the env does with them.
#: Labels are also compared with the teacher's actions through it (``effect_*`` fields).
EFFECTS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "LunarLanderContinuous": _lunar_lander_engines,
}


def effect_agreement(env_id: str, labels: np.ndarray, true: np.ndarray) -> dict[str, float]:
    """How often labels and true actions set each actuator alike (on / off and its sign), and
    the mean absolute difference of the settings; empty for an env without an entry in
    :data:`EFFECTS`."""
    effect = EFFECTS.get(env_id.split("-v")[0])
    if effect is None:
        return {}
    y, x = effect(labels), effect(true)
    out: dict[str, float] = {}
    for i in range(x.shape[1]):
        out[f"effect_agree_{i}"] = float((np.sign(y[:, i]) == np.sign(x[:, i])).mean())
        out[f"effect_mae_{i}"] = float(np.abs(y[:, i] - x[:, i]).mean())
        out[f"effect_on_{i}"] = float((x[:, i] != 0).mean())
    return out


def measure(env_id: str, seed: int, n_demos: int, episodes: int) -> list[dict]:
    """One M trained on random data; a record per checkpoint and label kind."""
    import gymnasium as gym
    import torch as th

    from sail_sb3.common.actions import make_action_head
    from sail_sb3.common.compat import resolve_env_id
    from sail_sb3.common.networks import InverseDynamicsModel
    from sail_sb3.common.policies import LfOPolicy
    from sail_sb3.demos import collect_trajectories
    from sail_sb3.evaluation import RandomPolicy, evaluate_performance
    from sail_sb3.teachers import load_teacher

    th.set_num_threads(1)
    env = gym.make(resolve_env_id(env_id))
    if not isinstance(env.action_space, gym.spaces.Box):
        raise SystemExit(f"{env_id} has {env.action_space} actions: this measures Box labels")
    head = make_action_head(env.action_space)
    teacher = load_teacher(env_id, kind="scripted")
    trajs = collect_trajectories(teacher, env_id, n_demos, seed=0)

    def stack(ts: list, part: str) -> th.Tensor:
        if part == "acts":
            return head.to_internal(np.concatenate([t.acts for t in ts]), "cpu")
        obs = [t.obs[:-1] if part == "obs" else t.obs[1:] for t in ts]
        return th.as_tensor(np.concatenate(obs), dtype=th.float32)

    t_obs, t_next, t_acts = stack(trajs, "obs"), stack(trajs, "next"), stack(trajs, "acts")
    n_random = head.size * 5000
    random: list = []
    while sum(len(t.acts) for t in random) < n_random:  # seeded far from the eval seeds
        k = len(random)
        random += collect_trajectories(
            RandomPolicy(env.action_space, seed=seed * 10_000 + k), env_id, 1, seed=100_000 + k
        )
    r_obs, r_next, r_acts = (stack(random, p)[:n_random] for p in ("obs", "next", "acts"))

    th.manual_seed(seed)
    rng = np.random.default_rng(seed)
    idm = InverseDynamicsModel(r_obs.shape[1], head.param_dim)
    idm.fit_normalizers(r_obs.numpy(), r_next.numpy())
    optimizer = th.optim.Adam(idm.parameters(), lr=5e-3)  # SAIL's idm_learning_rate
    records = []
    for iteration in range(1, max(CHECKPOINTS) + 1):
        idm.train()
        for _ in range(500):
            idx = th.as_tensor(rng.integers(n_random, size=128))
            loss = -head.log_prob(idm(r_obs[idx], r_next[idx]), r_acts[idx]).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        if iteration not in CHECKPOINTS:
            continue
        idm.eval()
        with th.no_grad():
            params = idm(t_obs, t_next)
            gen = th.Generator().manual_seed(seed * 1000 + iteration)
            labels = {"sample": head.clip(head.sample(params, gen)), "mean": head.mode(params)}
        true_env = head.to_env(t_acts).numpy()
        for kind in LABELS:
            y, x = labels[kind].numpy().ravel(), t_acts.numpy().ravel()
            effects = effect_agreement(env_id, head.to_env(labels[kind]).numpy(), true_env)
            th.manual_seed(seed)
            pi = LfOPolicy(
                env.observation_space, env.action_space, net_arch=(64, 64), ortho_init=True
            )
            pi.obs_norm.fit(t_obs)
            start = time.perf_counter()
            fit_policy(pi, t_obs, labels[kind], loss="mse", seed=seed)
            res = evaluate_performance(pi, env_id, teacher=teacher, n_episodes=episodes)
            records.append(
                {
                    "key": f"{env_id}|{kind}|{n_demos}|{iteration}|{seed}",
                    "env": env_id,
                    "labels": kind,
                    "iteration": iteration,
                    "seed": seed,
                    "n_demos": n_demos,
                    "corr": float(np.corrcoef(y, x)[0, 1]),
                    "slope": float(np.polyfit(x, y, 1)[0]),
                    "mae": float(np.abs(y - x).mean()),
                    "true_action_std": float(x.std()),
                    "m_std": float(params[:, head.param_dim // 2 :].exp().mean()),
                    "p": res.performance,
                    "aer": res.model.mean_return,
                    "clone_wall_s": round(time.perf_counter() - start, 2),
                    **effects,
                    "versions": versions(),
                }
            )
            print(records[-1]["key"], f"corr={records[-1]['corr']:.3f}", f"P={res.performance:.3f}")
    return records


def _table(records: list[dict]) -> list[str]:
    lines = [
        "| env | labels | after iteration | runs | corr with true actions | slope | MAE "
        "| M's std | true actions' std | P of pi cloned on them (mean, min) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    groups: dict[tuple, list[dict]] = {}
    for r in records:
        groups.setdefault((r["env"], r["labels"], r["iteration"]), []).append(r)
    for (env, kind, it), rs in sorted(groups.items()):

        def m(field: str, rs: list[dict] = rs) -> float:
            return float(np.mean([r[field] for r in rs]))

        lines.append(
            f"| {env} | {kind} | {it} | {len(rs)} | {m('corr'):.3f} | {m('slope'):.3f} | "
            f"{m('mae'):.5f} | {m('m_std'):.5f} | {m('true_action_std'):.5f} | "
            f"{m('p'):.3f}, {min(r['p'] for r in rs):.3f} |"
        )
    effect_groups = {k: rs for k, rs in sorted(groups.items()) if "effect_agree_0" in rs[0]}
    if effect_groups:
        lines += [
            "",
            "Through the env's dead zones (`EFFECTS`): how often the label sets each actuator "
            "as the teacher's action does (on/off and sign), the mean absolute difference of "
            "the settings, and how often the teacher's action has the actuator on.",
            "",
            "| env | labels | after iteration | actuator | agreement | setting MAE "
            "| teacher's on-rate |",
            "|---|---|---|---|---|---|---|",
        ]
        for (env, kind, it), rs in effect_groups.items():
            n_act = sum(1 for f in rs[0] if f.startswith("effect_agree_"))
            for i in range(n_act):
                agree, mae, on = (
                    float(np.mean([r[f"effect_{f}_{i}"] for r in rs]))
                    for f in ("agree", "mae", "on")
                )
                lines.append(
                    f"| {env} | {kind} | {it} | {i} | {agree:.3f} | {mae:.3f} | {on:.3f} |"
                )
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", default="InvertedPendulum", help="a continuous env id")
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..n-1")
    parser.add_argument("--demos", type=int, default=4, help="teacher trajectories")
    parser.add_argument("--episodes", type=int, default=20, help="held-out episodes per P")
    parser.add_argument("--out", type=Path, default=RESULTS_DIR / "idm_labels.jsonl")
    args = parser.parse_args(argv)

    def job(seed: int) -> Callable[[], list[dict[str, Any]]]:
        return lambda: measure(args.env, seed, args.demos, args.episodes)

    last = max(CHECKPOINTS)
    run_missing(
        args.out,
        {f"{args.env}|mean|{args.demos}|{last}|{seed}": job(seed) for seed in range(args.seeds)},
    )
    write_summary(
        args.out,
        _table(load_records(args.out)),
        argv,
        "idm_labels",
        "M fitted on uniform-random transitions only (500 Adam steps per iteration, SAIL's "
        f"defaults), labels of the {args.demos} scripted-teacher trajectories' pairs in M's "
        f"[-1, 1] units, pi cloned on them and evaluated on {args.episodes} held-out episodes.",
    )


if __name__ == "__main__":
    main()
